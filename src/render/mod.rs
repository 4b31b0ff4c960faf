//! Pictures, headless: a small SVG builder, PNG output through resvg, and the plots.

mod boxplot;
pub mod svg;

pub use boxplot::{box_plot, BoxSeries};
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
        Some("png") => {
            svg_to_png(&svg.to_string()).map_err(|message| RenderError::Raster { path: p.clone(), message })?
        }
        _ => return Err(RenderError::Format { path: p }),
    };
    std::fs::write(path, bytes).map_err(|error| RenderError::Io { path: p, error })
}

/// Rasterises SVG text to PNG bytes. Text uses the system's fonts (DejaVu / Liberation /
/// any sans-serif); where none are installed, labels are left out and shapes still render.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    let mut options = resvg::usvg::Options::default();
    options.fontdb_mut().load_system_fonts();
    let tree = resvg::usvg::Tree::from_str(svg, &options).map_err(|e| e.to_string())?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("empty picture")?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| e.to_string())
}
