//! A direct rasteriser for the one thing resvg is slow at here: hundreds of thousands of
//! short, equal-width segments of one colour (a large tree's edges).
//!
//! Each segment is a capsule (round caps, as the SVG draws it) whose anti-aliased coverage is
//! the distance of each pixel's centre from the segment: 1 within `width / 2 - 0.5`, falling to
//! 0 at `width / 2 + 0.5`. Coverage is summed (saturating) into one mask per batch and the
//! batch's colour is composited through it once, as resvg fills a path of many segments: a
//! pixel covered by two segments is painted once, and partial coverages of neighbouring
//! segments add up (a dense tree leaves no lighter speckles between its edges). Only the pixels near each segment are visited (a walk along its major axis), so
//! the cost is its length times its width, not its bounding box.

use resvg::tiny_skia::Pixmap;

/// Strokes `segments` (pixel coordinates `[ax, ay, bx, by]`) of `width` pixels in `colour`
/// (straight RGBA in 0..1) onto `pixmap`.
pub fn stroke_segments(pixmap: &mut Pixmap, segments: &[[f32; 4]], colour: [f64; 4], width: f64) {
    let (w, h) = (pixmap.width() as usize, pixmap.height() as usize);
    if w == 0 || h == 0 || segments.is_empty() {
        return;
    }
    let mut mask = vec![0u8; w * h];
    let r = (width as f32 / 2.0).max(0.5);
    for &s in segments {
        if s.iter().all(|v| v.is_finite()) {
            cover(&mut mask, w, h, s, r);
        }
    }
    composite(pixmap, &mask, colour);
}

/// A batch's coverage mask kept from one frame to the next ([`SegmentMasks`]).
#[derive(Debug, Default)]
struct KeptMask {
    size: (usize, usize),
    width: f64,
    segments: Vec<[f32; 4]>,
    mask: Vec<u8>,
}

/// The coverage masks of a sequence of frames' segment batches (an animation's tree), kept
/// so that a batch holding the previous frame's segments and more is covered only for the
/// new ones. Coverage adds (saturating), so the mask and the picture are the same as covering
/// every segment again; a batch that is not such an extension (a rewired or pruned tree) is
/// covered whole. Memory: the last frame's segments and one mask per batch.
#[derive(Debug, Default)]
pub(crate) struct SegmentMasks {
    kept: Vec<KeptMask>,
}

impl SegmentMasks {
    /// As [`stroke_segments`] for batch number `index` of a frame.
    pub(crate) fn stroke(
        &mut self,
        index: usize,
        pixmap: &mut Pixmap,
        segments: &[[f32; 4]],
        colour: [f64; 4],
        width: f64,
    ) {
        let (w, h) = (pixmap.width() as usize, pixmap.height() as usize);
        if w == 0 || h == 0 || segments.is_empty() {
            return;
        }
        if self.kept.len() <= index {
            self.kept.resize_with(index + 1, KeptMask::default);
        }
        let kept = &mut self.kept[index];
        let extends = kept.size == (w, h)
            && kept.width.to_bits() == width.to_bits()
            && segments.len() >= kept.segments.len()
            && segments[..kept.segments.len()] == kept.segments[..];
        let from = if extends {
            kept.segments.len()
        } else {
            kept.mask.clear();
            kept.mask.resize(w * h, 0);
            kept.segments.clear();
            kept.size = (w, h);
            kept.width = width;
            0
        };
        let r = (width as f32 / 2.0).max(0.5);
        for &s in &segments[from..] {
            if s.iter().all(|v| v.is_finite()) {
                cover(&mut kept.mask, w, h, s, r);
            }
        }
        kept.segments.extend_from_slice(&segments[from..]);
        composite(pixmap, &kept.mask, colour);
    }
}

/// Merges one capsule's coverage into `mask` (`w` x `h`).
fn cover(mask: &mut [u8], w: usize, h: usize, [ax, ay, bx, by]: [f32; 4], r: f32) {
    let reach = r + 0.5;
    let (inner2, outer2) = ((r - 0.5).max(0.0).powi(2), reach * reach);
    let (dx, dy) = (bx - ax, by - ay);
    let len2 = dx * dx + dy * dy;
    let coverage = |px: usize, py: usize| -> u8 {
        let (qx, qy) = (px as f32 + 0.5 - ax, py as f32 + 0.5 - ay);
        let t = if len2 > 0.0 { ((qx * dx + qy * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let (ex, ey) = (qx - t * dx, qy - t * dy);
        let d2 = ex * ex + ey * ey;
        if d2 >= outer2 {
            0
        } else if d2 <= inner2 {
            255
        } else {
            ((reach - d2.sqrt()).clamp(0.0, 1.0) * 255.0).round() as u8
        }
    };
    // Walk the major axis one pixel at a time; across it, visit the pixels within reach of
    // the segment's point there (clamped to the segment, so the caps are covered too).
    let x_major = dx.abs() >= dy.abs();
    let (a_major, a_minor, d_major, d_minor, n_major, n_minor) =
        if x_major { (ax, ay, dx, dy, w, h) } else { (ay, ax, dy, dx, h, w) };
    let slope = if d_major != 0.0 { d_minor / d_major } else { 0.0 };
    let half = reach * (1.0 + slope * slope).sqrt() + 1.0;
    let (lo, hi) = (a_major.min(a_major + d_major), a_major.max(a_major + d_major));
    let first = (lo - reach).floor().max(0.0) as usize;
    let last = ((hi + reach).ceil().max(0.0) as usize).min(n_major - 1);
    if (hi + reach) < 0.0 || first > last {
        return;
    }
    for major in first..=last {
        let along = (major as f32 + 0.5).clamp(lo, hi);
        let centre = a_minor + (along - a_major) * slope;
        let (m0, m1) = ((centre - half).floor(), (centre + half).ceil());
        if m1 < 0.0 || m0 > (n_minor - 1) as f32 {
            continue;
        }
        for minor in (m0.max(0.0) as usize)..=(m1 as usize).min(n_minor - 1) {
            let (px, py) = if x_major { (major, minor) } else { (minor, major) };
            let c = coverage(px, py);
            let slot = &mut mask[py * w + px];
            *slot = slot.saturating_add(c);
        }
    }
}

/// Composites `colour` through `mask` (source over, onto premultiplied RGBA).
fn composite(pixmap: &mut Pixmap, mask: &[u8], colour: [f64; 4]) {
    let c = colour.map(|v| v.clamp(0.0, 1.0) as f32);
    for (px, &m) in pixmap.data_mut().chunks_exact_mut(4).zip(mask) {
        if m == 0 {
            continue;
        }
        let a = c[3] * f32::from(m) / 255.0;
        let keep = 1.0 - a;
        for k in 0..3 {
            px[k] = (c[k] * a * 255.0 + f32::from(px[k]) * keep).round().clamp(0.0, 255.0) as u8;
        }
        px[3] = (a * 255.0 + f32::from(px[3]) * keep).round().clamp(0.0, 255.0) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alpha_at(p: &Pixmap, x: u32, y: u32) -> u8 {
        p.pixel(x, y).map(|c| c.alpha()).unwrap_or(0)
    }

    #[test]
    fn a_segment_covers_its_capsule_and_nothing_else() {
        let mut p = Pixmap::new(40, 20).expect("pixmap");
        stroke_segments(&mut p, &[[5.0, 10.5, 35.0, 10.5]], [0.0, 0.0, 1.0, 1.0], 4.0);
        // On the line and within the caps: opaque; the row whose centre is 2 px off the line is
        // its edge (half covered); beyond the width and the caps: empty.
        assert_eq!(alpha_at(&p, 20, 9), 255);
        assert_eq!(alpha_at(&p, 4, 9), 255, "round cap");
        assert!((100..=160).contains(&alpha_at(&p, 20, 12)), "{}", alpha_at(&p, 20, 12));
        assert_eq!(alpha_at(&p, 20, 14), 0);
        assert_eq!(alpha_at(&p, 38, 10), 0);
        assert_eq!(p.pixel(20, 9).map(|c| (c.red(), c.blue())), Some((0, 255)));
    }

    #[test]
    fn steep_and_off_canvas_segments_are_drawn_where_they_are_on_it() {
        let mut p = Pixmap::new(20, 40).expect("pixmap");
        // Steep (y-major), and one reaching far outside the canvas on both ends.
        stroke_segments(&mut p, &[[10.0, 2.0, 12.0, 38.0], [-1e4, 5.0, 1e4, 5.0]], [1.0, 0.0, 0.0, 1.0], 2.0);
        assert_eq!(alpha_at(&p, 11, 20), 255);
        assert_eq!(alpha_at(&p, 3, 20), 0);
        assert_eq!(alpha_at(&p, 0, 4), 255);
        assert_eq!(alpha_at(&p, 19, 5), 255);
        // Non-finite coordinates are skipped, not drawn or panicked on.
        stroke_segments(&mut p, &[[f32::NAN, 0.0, 5.0, 5.0], [f32::INFINITY, 1.0, 2.0, 3.0]], [0.0; 4], 2.0);
    }

    #[test]
    fn kept_masks_give_the_pictures_stroking_every_segment_gives() {
        let mut seed = 3u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32 * 60.0 - 5.0
        };
        let mut all: Vec<[f32; 4]> = Vec::new();
        let mut masks = SegmentMasks::default();
        let c = [0.1, 0.3, 0.8, 0.6];
        for frame in 0..12 {
            // Frames grow the batch, but frame 7 changes a segment in the middle (a rewire).
            all.extend((0..40).map(|_| [next(), next(), next(), next()]));
            if frame == 7 {
                all[5] = [1.0, 1.0, 40.0, 30.0];
            }
            let (mut once, mut kept) = (Pixmap::new(50, 40).expect("pixmap"), Pixmap::new(50, 40).expect("pixmap"));
            stroke_segments(&mut once, &all, c, 2.5);
            masks.stroke(0, &mut kept, &all, c, 2.5);
            assert_eq!(once.data(), kept.data(), "frame {frame}");
        }
    }

    #[test]
    fn overlapping_segments_of_a_batch_are_painted_once() {
        let mut one = Pixmap::new(20, 20).expect("pixmap");
        let mut two = one.clone();
        let c = [0.0, 0.0, 1.0, 0.5];
        stroke_segments(&mut one, &[[2.0, 10.0, 18.0, 10.0]], c, 3.0);
        stroke_segments(&mut two, &[[2.0, 10.0, 18.0, 10.0], [10.0, 2.0, 10.0, 18.0]], c, 3.0);
        // Where the two cross, the colour is at its own alpha (not 0.75, as two layers would be).
        assert_eq!(alpha_at(&one, 10, 10), 128);
        assert_eq!(alpha_at(&two, 10, 10), 128);
        // Partial coverages add: a pixel at the edge of both gets more than at the edge of one.
        let mut edge_one = Pixmap::new(20, 20).expect("pixmap");
        let mut edge_two = edge_one.clone();
        stroke_segments(&mut edge_one, &[[2.0, 8.5, 18.0, 8.5]], [0.0, 0.0, 1.0, 1.0], 2.0);
        stroke_segments(&mut edge_two, &[[2.0, 8.5, 18.0, 8.5], [2.0, 10.5, 18.0, 10.5]], [0.0, 0.0, 1.0, 1.0], 2.0);
        assert!(alpha_at(&edge_two, 10, 9) > alpha_at(&edge_one, 10, 9));
    }
}
