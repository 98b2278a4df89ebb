//! Animated GIFs of behavior sequences, from the RGB frames the server draws
//! during each behavior (`StepRequest.frames`).

use std::io::Write;

use affordance_proto::v1;

/// Smallest and largest side of a video frame (pixels): the renderer's.
pub use affordance_world::render::SIZE_RANGE;

/// Parses a size typed as `WIDTHxHEIGHT` (`320x240`).
pub fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!(
            "{text:?} is not a size: give WIDTHxHEIGHT such as 320x240, each within {}..={}",
            SIZE_RANGE.start(),
            SIZE_RANGE.end()
        )
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if SIZE_RANGE.contains(&w) && SIZE_RANGE.contains(&h) {
        Ok((w, h))
    } else {
        Err(bad())
    }
}

/// Writes frames of one size into an animated GIF that loops.
pub struct GifWriter<W: Write> {
    encoder: gif::Encoder<W>,
    width: u16,
    height: u16,
    frames: usize,
}

impl<W: Write> GifWriter<W> {
    /// A GIF of `width × height` frames into `out`.
    pub fn new(out: W, width: u32, height: u32) -> Result<Self, String> {
        let (w, h) = (
            u16::try_from(width).map_err(|_| "the GIF is too wide")?,
            u16::try_from(height).map_err(|_| "the GIF is too tall")?,
        );
        let mut encoder = gif::Encoder::new(out, w, h, &[]).map_err(|e| e.to_string())?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        Ok(GifWriter {
            encoder,
            width: w,
            height: h,
            frames: 0,
        })
    }

    /// Adds an RGB frame shown for `delay_cs` hundredths of a second.
    pub fn frame(&mut self, rgb: &[u8], delay_cs: u16) -> Result<(), String> {
        let expected = usize::from(self.width) * usize::from(self.height) * 3;
        if rgb.len() != expected {
            return Err(format!(
                "a frame has {} bytes, a {}x{} RGB frame has {expected}",
                rgb.len(),
                self.width,
                self.height
            ));
        }
        // Speed 10 of 1..=30: a good palette at a few ms per frame.
        let mut frame = gif::Frame::from_rgb_speed(self.width, self.height, rgb, 10);
        frame.delay = delay_cs;
        self.encoder
            .write_frame(&frame)
            .map_err(|e| e.to_string())?;
        self.frames += 1;
        Ok(())
    }

    /// Adds the raw RGB frames of one behavior (as a Step returns them),
    /// each shown for the simulated time until the next, so the GIF plays at
    /// simulated speed; the last is shown 0.2 s. After the first behavior,
    /// `continues` skips the first frame: it shows the state the behavior
    /// before it ended in, already shown.
    pub fn behavior(&mut self, frames: &[v1::Image], continues: bool) -> Result<(), String> {
        for (k, f) in frames.iter().enumerate().skip(usize::from(continues)) {
            let next = frames
                .get(k + 1)
                .map(|n| n.sim_time)
                .unwrap_or(f.sim_time + 0.2);
            // Hundredths of a second, the GIF's unit; under 2 players slow down.
            let delay = ((next - f.sim_time) * 100.0).round().clamp(2.0, 100.0) as u16;
            self.frame(&f.data, delay)?;
        }
        Ok(())
    }

    /// Ends the GIF (its trailer) and returns the writer, flushed.
    pub fn finish(self) -> Result<W, String> {
        let mut out = self.encoder.into_inner().map_err(|e| e.to_string())?;
        out.flush().map_err(|e| e.to_string())?;
        Ok(out)
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_say_how_to_write_them() {
        assert_eq!(parse_size("320x240"), Ok((320, 240)));
        assert_eq!(parse_size("64X48"), Ok((64, 48)));
        for bad in ["320", "x240", "8x8", "320x4000", "ax b"] {
            assert!(
                parse_size(bad).unwrap_err().contains("WIDTHxHEIGHT"),
                "{bad}"
            );
        }
    }

    #[test]
    fn a_gif_decodes_with_its_frames() {
        let mut out = Vec::new();
        {
            let mut g = GifWriter::new(&mut out, 16, 16).unwrap();
            for shade in [0u8, 128, 255] {
                g.frame(&vec![shade; 16 * 16 * 3], 10).unwrap();
            }
            assert!(g.frame(&[0; 5], 10).is_err());
            assert_eq!(g.frames(), 3);
            g.finish().unwrap();
        }
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut d = options.read_info(out.as_slice()).unwrap();
        let mut n = 0;
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!((f.width, f.height, f.delay), (16, 16, 10));
            n += 1;
        }
        assert_eq!(n, 3);
    }

    #[test]
    fn a_behavior_plays_at_simulated_speed_and_a_continuation_skips_its_first_frame() {
        let image = |t: f64| v1::Image {
            width: 16,
            height: 16,
            format: v1::ImageFormat::Rgb as i32,
            data: vec![(t * 100.0) as u8; 16 * 16 * 3].into(),
            sim_time: t,
        };
        let frames = [image(1.0), image(1.05), image(1.15)];
        let mut out = Vec::new();
        {
            let mut g = GifWriter::new(&mut out, 16, 16).unwrap();
            g.behavior(&frames, false).unwrap();
            g.behavior(&frames, true).unwrap();
            assert_eq!(g.frames(), 5);
            g.finish().unwrap();
        }
        let mut d = gif::DecodeOptions::new().read_info(out.as_slice()).unwrap();
        let mut delays = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            delays.push(f.delay);
        }
        assert_eq!(delays, [5, 10, 20, 10, 20]);
    }
}
