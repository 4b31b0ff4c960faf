//! Animated GIFs: SVG frames rasterised with resvg, quantised and encoded with the `gif` crate.

use super::{Rasteriser, RenderError};
use std::io::BufWriter;
use std::path::Path;

/// Writes frames to an animated GIF as they come (one frame in memory at a time).
pub struct GifWriter {
    path: String,
    encoder: Option<gif::Encoder<BufWriter<std::fs::File>>>,
    raster: Rasteriser,
    size: (u16, u16),
    delay_cs: u16,
    frames: u32,
}

impl std::fmt::Debug for GifWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifWriter").field("path", &self.path).field("frames", &self.frames).finish_non_exhaustive()
    }
}

impl GifWriter {
    /// Creates `path` for frames of the given pixel size, played at `fps` frames per second,
    /// looping forever.
    pub fn create(path: &Path, width: u32, height: u32, fps: f64) -> Result<Self, RenderError> {
        let p = path.display().to_string();
        let gif_err = |e: gif::EncodingError| RenderError::Gif { path: p.clone(), message: e.to_string() };
        let (w, h) = (u16::try_from(width), u16::try_from(height));
        let (Ok(w), Ok(h)) = (w, h) else {
            return Err(RenderError::Gif { path: p, message: format!("{width}x{height} is too large for GIF") });
        };
        let file = std::fs::File::create(path).map_err(|error| RenderError::Io { path: p.clone(), error })?;
        let mut encoder = gif::Encoder::new(BufWriter::new(file), w, h, &[]).map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        let delay_cs = (100.0 / fps.max(0.1)).round().clamp(2.0, 6000.0) as u16;
        Ok(GifWriter { path: p, encoder: Some(encoder), raster: Rasteriser::new(), size: (w, h), delay_cs, frames: 0 })
    }

    /// Appends one frame (an SVG of the writer's size); `hold` multiplies its display time.
    pub fn push(&mut self, svg: &str, hold: u16) -> Result<(), RenderError> {
        let p = self.path.clone();
        let mut pixmap = self.raster.pixmap(svg).map_err(|message| RenderError::Raster { path: p.clone(), message })?;
        if (pixmap.width(), pixmap.height()) != (u32::from(self.size.0), u32::from(self.size.1)) {
            return Err(RenderError::Gif { path: p, message: "frame size changed".into() });
        }
        // The background is opaque white, so premultiplied RGBA equals straight RGBA.
        let mut frame = gif::Frame::from_rgba_speed(self.size.0, self.size.1, pixmap.data_mut(), 10);
        frame.delay = self.delay_cs.saturating_mul(hold.max(1));
        let Some(enc) = self.encoder.as_mut() else {
            return Err(RenderError::Gif { path: p, message: "already finished".into() });
        };
        enc.write_frame(&frame).map_err(|e| RenderError::Gif { path: p, message: e.to_string() })?;
        self.frames += 1;
        Ok(())
    }

    /// Frames written.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// Writes the trailer and flushes the file.
    pub fn finish(mut self) -> Result<(), RenderError> {
        let p = self.path.clone();
        if let Some(enc) = self.encoder.take() {
            let w = enc.into_inner().map_err(|e| RenderError::Gif { path: p.clone(), message: e.to_string() })?;
            w.into_inner().map_err(|e| RenderError::Io { path: p, error: e.into_error() })?;
        }
        Ok(())
    }
}
