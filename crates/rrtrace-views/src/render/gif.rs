//! Animated GIFs: SVG frames rasterised with resvg, quantised and encoded with the `gif` crate.

use super::{Rasteriser, RenderError, Svg};
use std::io::BufWriter;
use std::path::Path;

/// Writes frames to an animated GIF as they come (one frame in memory at a time).
pub struct GifWriter {
    path: String,
    encoder: Option<gif::Encoder<BufWriter<std::fs::File>>>,
    raster: Rasteriser,
    /// The tree's coverage, kept from frame to frame (a growing tree is covered once).
    masks: super::raster::SegmentMasks,
    size: (u16, u16),
    delay_cs: u16,
    frames: u32,
    /// The previous frame's pixels (RGBA), to encode only what changed.
    previous: Option<Vec<u8>>,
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
        Ok(GifWriter {
            path: p,
            encoder: Some(encoder),
            raster: Rasteriser::new(),
            masks: super::raster::SegmentMasks::default(),
            size: (w, h),
            delay_cs,
            frames: 0,
            previous: None,
        })
    }

    /// Appends one frame (an SVG of the writer's size); `hold` multiplies its display time.
    pub fn push(&mut self, svg: &Svg, hold: u16) -> Result<(), RenderError> {
        let p = self.path.clone();
        let mut pixmap = self
            .raster
            .render_frame(svg, &mut self.masks)
            .map_err(|message| RenderError::Raster { path: p.clone(), message })?;
        if (pixmap.width(), pixmap.height()) != (u32::from(self.size.0), u32::from(self.size.1)) {
            return Err(RenderError::Gif { path: p, message: "frame size changed".into() });
        }
        // The background is opaque white, so premultiplied RGBA equals straight RGBA.
        let pixels = pixmap.data_mut();
        let (w, h) = (usize::from(self.size.0), usize::from(self.size.1));
        // Encode only the rectangle that changed since the previous frame, kept on screen
        // underneath (most of a growing tree's picture stays the same).
        let (x0, y0, x1, y1) = match &self.previous {
            None => (0, 0, w, h),
            Some(prev) => changed_rect(prev, pixels, w, h).unwrap_or((0, 0, 1, 1)),
        };
        let mut crop = Vec::with_capacity((x1 - x0) * (y1 - y0) * 4);
        for y in y0..y1 {
            crop.extend_from_slice(&pixels[(y * w + x0) * 4..(y * w + x1) * 4]);
        }
        let mut frame = gif::Frame::from_rgba_speed((x1 - x0) as u16, (y1 - y0) as u16, &mut crop, 10);
        frame.left = x0 as u16;
        frame.top = y0 as u16;
        frame.dispose = gif::DisposalMethod::Keep;
        frame.delay = self.delay_cs.saturating_mul(hold.max(1));
        self.previous = Some(pixels.to_vec());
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

/// The bounding box `(x0, y0, x1, y1)` (exclusive ends) of the pixels that differ, if any.
fn changed_rect(a: &[u8], b: &[u8], w: usize, h: usize) -> Option<(usize, usize, usize, usize)> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let row = y * w * 4..(y + 1) * w * 4;
        let (ra, rb) = (&a[row.clone()], &b[row]);
        if ra == rb {
            continue;
        }
        let first = (0..w).find(|&x| ra[x * 4..x * 4 + 4] != rb[x * 4..x * 4 + 4]).unwrap_or(0);
        let last = (0..w).rev().find(|&x| ra[x * 4..x * 4 + 4] != rb[x * 4..x * 4 + 4]).unwrap_or(w - 1);
        x0 = x0.min(first);
        x1 = x1.max(last + 1);
        y0 = y0.min(y);
        y1 = y1.max(y + 1);
    }
    (x1 > x0).then_some((x0, y0, x1, y1))
}

#[cfg(test)]
mod tests {
    #[test]
    fn changed_rect_bounds_the_differences() {
        let (w, h) = (5, 4);
        let a = vec![0u8; w * h * 4];
        let mut b = a.clone();
        assert_eq!(super::changed_rect(&a, &b, w, h), None);
        b[(w + 3) * 4] = 9; // pixel (3, 1)
        b[(2 * w + 1) * 4 + 2] = 9; // pixel (1, 2)
        assert_eq!(super::changed_rect(&a, &b, w, h), Some((1, 1, 4, 3)));
    }
}
