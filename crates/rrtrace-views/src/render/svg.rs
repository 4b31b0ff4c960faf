//! A minimal SVG writer: shapes in world coordinates mapped onto a pixel canvas.

use std::fmt::Write as _;

/// An SVG document being built.
///
/// Large batches of segments ([`Svg::segments`]) are kept as numbers, not markup, at their
/// place among the other shapes: written out as `<path>` elements for an SVG file, and
/// stroked directly (`render::raster`) when the picture is rasterised.
#[derive(Debug, Clone)]
pub struct Svg {
    width: u32,
    height: u32,
    body: String,
    batches: Vec<SegmentBatch>,
}

/// Segments of one colour and width, drawn after the first `at` bytes of the markup.
#[derive(Debug, Clone)]
pub(crate) struct SegmentBatch {
    pub(crate) at: usize,
    pub(crate) segments: Vec<[f32; 4]>,
    pub(crate) colour: [f64; 4],
    pub(crate) width: f64,
}

/// CSS colour from RGBA in 0..1.
pub fn css(c: [f64; 4]) -> String {
    let b = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("rgba({},{},{},{:.3})", b(c[0]), b(c[1]), b(c[2]), c[3].clamp(0.0, 1.0))
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

impl Svg {
    /// An empty canvas of `width` x `height` pixels.
    pub fn new(width: u32, height: u32) -> Self {
        Svg { width, height, body: String::new(), batches: Vec::new() }
    }

    /// Canvas width.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Canvas height.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// A rectangle from `min` to `max` (pixel coordinates).
    pub fn rect(&mut self, min: [f64; 2], max: [f64; 2], fill: &str, stroke: &str, stroke_width: f64) {
        let (x, y, w, h) = (min[0], min[1], max[0] - min[0], max[1] - min[1]);
        let _ = writeln!(
            self.body,
            r#"<rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{h:.2}" fill="{fill}" stroke="{stroke}" stroke-width="{stroke_width:.2}"/>"#
        );
    }

    /// A line segment.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], stroke: &str, width: f64) {
        let _ = writeln!(
            self.body,
            r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{stroke}" stroke-width="{width:.2}" stroke-linecap="round"/>"#,
            a[0], a[1], b[0], b[1]
        );
    }

    /// Many segments of one colour (RGBA in 0..1), for large trees: in an SVG file, `<path>`
    /// elements of at most 4,096 segments each (a picture of a 10^6-node tree stays within
    /// the SVG parser's element limit); rasterised directly.
    pub fn segments(&mut self, segs: impl IntoIterator<Item = ([f64; 2], [f64; 2])>, colour: [f64; 4], width: f64) {
        let segments = segs.into_iter().map(|(a, b)| [a[0] as f32, a[1] as f32, b[0] as f32, b[1] as f32]).collect();
        self.batches.push(SegmentBatch { at: self.body.len(), segments, colour, width });
    }

    /// Draws `other` (another picture, its background left out) with its top-left corner at
    /// `at`: for pictures made of panels.
    pub fn embed(&mut self, other: &Svg, at: [f64; 2]) {
        let _ = writeln!(self.body, r#"<g transform="translate({:.2},{:.2})">"#, at[0], at[1]);
        for (markup, batch) in other.parts() {
            self.body.push_str(markup);
            if let Some(b) = batch {
                let _ = write_batch(&mut self.body, b);
            }
        }
        let _ = writeln!(self.body, "</g>");
    }

    /// The markup and the segment batches, in drawing order.
    pub(crate) fn parts(&self) -> impl Iterator<Item = (&str, Option<&SegmentBatch>)> {
        let mut from = 0;
        let batches = self.batches.iter().map(Some).chain(std::iter::once(None));
        batches.map(move |b| {
            let to = b.map_or(self.body.len(), |b| b.at);
            let markup = &self.body[from..to];
            from = to;
            (markup, b)
        })
    }

    /// A standalone document of this canvas holding `body` (with the white background or not).
    pub(crate) fn document(&self, body: &str, background: bool) -> String {
        let mut out = String::with_capacity(body.len() + 200);
        let (w, h) = (self.width, self.height);
        let _ =
            writeln!(out, r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#);
        if background {
            let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
        }
        out.push_str(body);
        out.push_str("</svg>\n");
        out
    }

    /// A circle.
    pub fn circle(&mut self, c: [f64; 2], r: f64, fill: &str, stroke: &str, stroke_width: f64) {
        let _ = writeln!(
            self.body,
            r#"<circle cx="{:.2}" cy="{:.2}" r="{r:.2}" fill="{fill}" stroke="{stroke}" stroke-width="{stroke_width:.2}"/>"#,
            c[0], c[1]
        );
    }

    /// A polyline (open) or polygon (closed).
    pub fn poly(&mut self, pts: &[[f64; 2]], closed: bool, fill: &str, stroke: &str, width: f64) {
        let mut d = String::new();
        for p in pts {
            let _ = write!(d, "{:.2},{:.2} ", p[0], p[1]);
        }
        let tag = if closed { "polygon" } else { "polyline" };
        let _ = writeln!(
            self.body,
            r#"<{tag} points="{}" fill="{fill}" stroke="{stroke}" stroke-width="{width:.2}" stroke-linejoin="round" stroke-linecap="round"/>"#,
            d.trim_end()
        );
    }

    /// Text; `anchor` is `start`, `middle` or `end`.
    pub fn text(&mut self, p: [f64; 2], size: f64, anchor: &str, fill: &str, text: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{:.2}" y="{:.2}" font-family="DejaVu Sans, Liberation Sans, Arial, sans-serif" font-size="{size:.1}" text-anchor="{anchor}" fill="{fill}">{}</text>"#,
            p[0],
            p[1],
            esc(text)
        );
    }
}

/// Writes a batch as `<path>` elements.
fn write_batch(out: &mut impl std::fmt::Write, b: &SegmentBatch) -> std::fmt::Result {
    let stroke = css(b.colour);
    for group in b.segments.chunks(4096) {
        write!(out, r#"<path d=""#)?;
        for s in group {
            write!(out, "M{:.2} {:.2}L{:.2} {:.2}", s[0], s[1], s[2], s[3])?;
        }
        writeln!(out, r#"" fill="none" stroke="{stroke}" stroke-width="{:.2}" stroke-linecap="round"/>"#, b.width)?;
    }
    Ok(())
}

impl std::fmt::Display for Svg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
            w = self.width,
            h = self.height
        )?;
        writeln!(f, r#"<rect width="100%" height="100%" fill="white"/>"#)?;
        for (markup, batch) in self.parts() {
            f.write_str(markup)?;
            if let Some(b) = batch {
                write_batch(f, b)?;
            }
        }
        writeln!(f, "</svg>")
    }
}
