//! Plane geometry shared by analyses and sinks: Voronoi cells clipped to the world bounds
//! (by half-plane clipping) and polygon areas.

use crate::map::Bounds;

/// A convex polygon, counter-clockwise.
pub type Polygon = Vec<[f64; 2]>;

/// Area of a simple polygon (positive when counter-clockwise).
pub fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n).map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1]).sum::<f64>() / 2.0
}

/// Clips a convex polygon to the half-plane `{x : (x - m) . d <= 0}`.
fn clip(poly: &[[f64; 2]], m: [f64; 2], d: [f64; 2]) -> Polygon {
    let side = |p: [f64; 2]| (p[0] - m[0]) * d[0] + (p[1] - m[1]) * d[1];
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (sa, sb) = (side(a), side(b));
        if sa <= 0.0 {
            out.push(a);
        }
        if (sa <= 0.0) != (sb <= 0.0) {
            let t = sa / (sa - sb);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

/// The cell of `sites[i]` within `bounds`. Sites at the same position as `sites[i]` with a
/// smaller index take the cell (ties go to the older node, as the nearest-neighbour search does).
pub fn cell(sites: &[[f64; 2]], i: usize, bounds: &Bounds) -> Polygon {
    let (lo, hi) = (bounds.min, bounds.max);
    let mut poly: Polygon = vec![lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]];
    let p = sites[i];
    let d2 = |q: [f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
    let mut others: Vec<(f64, usize)> = (0..sites.len()).filter(|&j| j != i).map(|j| (d2(sites[j]), j)).collect();
    others.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (dist2, j) in others {
        // Once a site is farther than twice the cell's farthest vertex, no bisector can cut it.
        let reach = poly.iter().map(|&v| d2(v)).fold(0.0, f64::max);
        if dist2 > 4.0 * reach {
            break;
        }
        let q = sites[j];
        if dist2 == 0.0 {
            if j < i {
                return Vec::new();
            }
            continue;
        }
        let m = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
        poly = clip(&poly, m, [q[0] - p[0], q[1] - p[1]]);
        if poly.is_empty() {
            break;
        }
    }
    poly
}

/// Every site's cell within `bounds`.
pub fn cells(sites: &[[f64; 2]], bounds: &Bounds) -> Vec<Polygon> {
    (0..sites.len()).map(|i| cell(sites, i, bounds)).collect()
}
