//! Pictures, headless: a small SVG builder, PNG output through resvg, and the plots.

mod boxplot;
pub mod colour;
pub mod compare;
pub mod cspace;
mod gif;
mod lineplot;
mod raster;
pub mod scene;
pub mod svg;

pub use self::gif::GifWriter;
pub use boxplot::{box_plot, BoxSeries};
pub use lineplot::{line_plot, LineSeries};
pub use svg::Svg;

use std::path::Path;

/// A picture could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The output file's extension is neither `.svg` nor `.png`.
    #[error("{path}: unsupported picture format (use .svg or .png)")]
    Format {
        /// The file.
        path: String,
    },
    /// Writing failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        error: std::io::Error,
    },
    /// GIF encoding failed.
    #[error("{path}: cannot encode GIF: {message}")]
    Gif {
        /// The file.
        path: String,
        /// What the encoder said.
        message: String,
    },
    /// Rasterising failed.
    #[error("{path}: cannot rasterise: {message}")]
    Raster {
        /// The file.
        path: String,
        /// What resvg said.
        message: String,
    },
}

/// Writes `svg` to `path` as SVG or PNG (chosen by extension; PNG at the SVG's size).
pub fn write_picture(svg: &Svg, path: &Path) -> Result<(), RenderError> {
    let p = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    let bytes = match ext.as_deref() {
        Some("svg") => svg.to_string().into_bytes(),
        Some("png") => Rasteriser::new()
            .render(svg)
            .and_then(|pixmap| pixmap.encode_png().map_err(|e| e.to_string()))
            .map_err(|message| RenderError::Raster { path: p.clone(), message })?,
        _ => return Err(RenderError::Format { path: p }),
    };
    std::fs::write(path, bytes).map_err(|error| RenderError::Io { path: p, error })
}

/// Rasterises SVG text to PNG bytes. Text uses the system's fonts (DejaVu / Liberation /
/// any sans-serif); where none are installed, labels are left out and shapes still render.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    Rasteriser::new().pixmap(svg)?.encode_png().map_err(|e| e.to_string())
}

/// Rasterises SVG text, loading the system fonts once.
pub struct Rasteriser {
    options: resvg::usvg::Options<'static>,
}

impl std::fmt::Debug for Rasteriser {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rasteriser").finish_non_exhaustive()
    }
}

impl Default for Rasteriser {
    fn default() -> Self {
        Self::new()
    }
}

impl Rasteriser {
    /// A rasteriser with the system's fonts.
    pub fn new() -> Self {
        let mut options = resvg::usvg::Options::default();
        options.fontdb_mut().load_system_fonts();
        Rasteriser { options }
    }

    /// Draws `svg` on a white background at its size: its markup through resvg, its
    /// segment batches directly (the same picture, without parsing and stroking 10^6
    /// segments as SVG paths).
    pub fn render(&self, svg: &Svg) -> Result<resvg::tiny_skia::Pixmap, String> {
        self.render_with(svg, None)
    }

    /// As [`Rasteriser::render`], for one frame of a sequence: the segment batches' coverage
    /// is kept in `masks` and only what the previous frame did not hold is covered (the same
    /// pixels as [`Rasteriser::render`]).
    pub(crate) fn render_frame(
        &self,
        svg: &Svg,
        masks: &mut raster::SegmentMasks,
    ) -> Result<resvg::tiny_skia::Pixmap, String> {
        self.render_with(svg, Some(masks))
    }

    fn render_with(
        &self,
        svg: &Svg,
        mut masks: Option<&mut raster::SegmentMasks>,
    ) -> Result<resvg::tiny_skia::Pixmap, String> {
        let mut pixmap = resvg::tiny_skia::Pixmap::new(svg.width(), svg.height()).ok_or("empty picture")?;
        pixmap.fill(resvg::tiny_skia::Color::WHITE);
        let mut batch_index = 0;
        for (k, (markup, batch)) in svg.parts().enumerate() {
            if k == 0 || !markup.trim().is_empty() {
                let doc = svg.document(markup, k == 0);
                let tree = resvg::usvg::Tree::from_str(&doc, &self.options).map_err(|e| e.to_string())?;
                resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
            }
            if let Some(b) = batch {
                match masks.as_deref_mut() {
                    Some(m) => m.stroke(batch_index, &mut pixmap, &b.segments, b.colour, b.width),
                    None => raster::stroke_segments(&mut pixmap, &b.segments, b.colour, b.width),
                }
                batch_index += 1;
            }
        }
        Ok(pixmap)
    }

    /// SVG text on a white background, at the SVG's size.
    pub fn pixmap(&self, svg: &str) -> Result<resvg::tiny_skia::Pixmap, String> {
        let tree = resvg::usvg::Tree::from_str(svg, &self.options).map_err(|e| e.to_string())?;
        let size = tree.size().to_int_size();
        let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("empty picture")?;
        pixmap.fill(resvg::tiny_skia::Color::WHITE);
        resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
        Ok(pixmap)
    }
}
