//! An RGB pixel buffer that draws with embedded-graphics and saves as PNG.
//!
//! embedded-graphics brings lines, rectangles and bitmap fonts compiled into
//! the crate, so maps and plots get labels on a bare machine without
//! fontconfig, freetype or a font file of ours. The flood maps and the
//! `flip inspect --plot` chart both draw here.

use crate::cache::atomic::write_atomic_with;
use crate::error::CacheError;
use embedded_graphics::mono_font::{ascii, MonoFont, MonoTextStyle};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::*;
use embedded_graphics::primitives::{Line, PrimitiveStyle, Rectangle};
use embedded_graphics::text::{Alignment, Baseline, Text, TextStyleBuilder};
use std::path::Path;

pub type Rgb = [u8; 3];

pub const WHITE: Rgb = [255, 255, 255];
pub const BLACK: Rgb = [0, 0, 0];
pub const GREY: Rgb = [128, 128, 128];

/// Size of the text drawn by [`Canvas::text`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextSize {
    Small,
    Normal,
    Title,
}

impl TextSize {
    fn font(self) -> &'static MonoFont<'static> {
        match self {
            TextSize::Small => &ascii::FONT_6X10,
            TextSize::Normal => &ascii::FONT_7X13,
            TextSize::Title => &ascii::FONT_9X15_BOLD,
        }
    }
}

/// Horizontal anchoring of a text at its position; text is centred vertically.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    Left,
    Center,
    Right,
}

pub struct Canvas {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl Canvas {
    pub fn new(width: u32, height: u32, background: Rgb) -> Canvas {
        let mut data = Vec::with_capacity(width as usize * height as usize * 3);
        for _ in 0..width as usize * height as usize {
            data.extend_from_slice(&background);
        }
        Canvas {
            width,
            height,
            data,
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Sets one pixel; positions outside the canvas are ignored.
    pub fn set(&mut self, x: i32, y: i32, c: Rgb) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let at = 3 * (y as usize * self.width as usize + x as usize);
            self.data[at..at + 3].copy_from_slice(&c);
        }
    }

    pub fn get(&self, x: u32, y: u32) -> Rgb {
        let at = 3 * (y as usize * self.width as usize + x as usize);
        [self.data[at], self.data[at + 1], self.data[at + 2]]
    }

    pub fn fill_rect(&mut self, x: i32, y: i32, w: u32, h: u32, c: Rgb) {
        for yy in y..y + h as i32 {
            for xx in x..x + w as i32 {
                self.set(xx, yy, c);
            }
        }
    }

    pub fn stroke_rect(&mut self, x: i32, y: i32, w: u32, h: u32, c: Rgb) {
        let style = PrimitiveStyle::with_stroke(rgb(c), 1);
        let Ok(()) = Rectangle::new(Point::new(x, y), Size::new(w, h))
            .into_styled(style)
            .draw(self);
    }

    pub fn line(&mut self, from: (i32, i32), to: (i32, i32), c: Rgb, width: u32) {
        let style = PrimitiveStyle::with_stroke(rgb(c), width);
        let Ok(()) = Line::new(Point::new(from.0, from.1), Point::new(to.0, to.1))
            .into_styled(style)
            .draw(self);
    }

    /// Draws `s` with its vertical middle at `y`.
    pub fn text(&mut self, s: &str, x: i32, y: i32, anchor: Anchor, size: TextSize, c: Rgb) {
        let style = MonoTextStyle::new(size.font(), rgb(c));
        let alignment = match anchor {
            Anchor::Left => Alignment::Left,
            Anchor::Center => Alignment::Center,
            Anchor::Right => Alignment::Right,
        };
        let layout = TextStyleBuilder::new()
            .alignment(alignment)
            .baseline(Baseline::Middle)
            .build();
        let _ = Text::with_text_style(s, Point::new(x, y), style, layout).draw(self);
    }

    /// Width in pixels of `s` drawn at `size`.
    pub fn text_width(s: &str, size: TextSize) -> u32 {
        let f = size.font();
        s.chars().count() as u32 * (f.character_size.width + f.character_spacing)
    }

    /// Encodes as an 8-bit RGB PNG.
    pub fn write_png(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&self.data)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }

    /// Saves atomically (a reader never sees half an image).
    pub fn save_png(&self, path: &Path) -> Result<(), CacheError> {
        write_atomic_with(path, |w| self.write_png(w))
    }
}

fn rgb(c: Rgb) -> Rgb888 {
    Rgb888::new(c[0], c[1], c[2])
}

impl OriginDimensions for Canvas {
    fn size(&self) -> Size {
        Size::new(self.width, self.height)
    }
}

impl DrawTarget for Canvas {
    type Color = Rgb888;
    type Error = std::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<Self::Color>>,
    {
        for Pixel(p, c) in pixels {
            self.set(p.x, p.y, [c.r(), c.g(), c.b()]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_and_encodes() {
        let mut c = Canvas::new(40, 20, WHITE);
        c.fill_rect(0, 0, 5, 5, BLACK);
        c.line((0, 19), (39, 19), [255, 0, 0], 1);
        c.text("42", 20, 10, Anchor::Center, TextSize::Normal, BLACK);
        assert_eq!(c.get(2, 2), BLACK);
        assert_eq!(c.get(30, 19), [255, 0, 0]);
        let inked = (14..26)
            .flat_map(|x| (4..16).map(move |y| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == BLACK)
            .count();
        assert!(inked > 5, "the text left {inked} dark pixels");
        let mut b = Vec::new();
        c.write_png(&mut b).unwrap();
        assert_eq!(&b[1..4], b"PNG");
    }
}
