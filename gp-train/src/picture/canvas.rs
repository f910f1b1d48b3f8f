//! An 8-bit RGB image composed from tiles (sphere renders) and text labels: the latent map and
//! the path strip are drawn on one. Everything clips at the edges, so callers place tiles and
//! labels freely.
//!
//! Labels use a built-in 5 × 7 pixel font (upper-case letters, digits and `-_.,:+=/()`; lower
//! case is drawn upper case, anything else as `?`), so no font file or system library is needed.

use std::path::Path;

use crate::error::Result;

/// An RGB image, 3 bytes per pixel, rows top to bottom.
#[derive(Clone, Debug)]
pub struct Canvas {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width × height × 3` bytes.
    pub rgb: Vec<u8>,
}

/// Width of one character cell of a label at scale 1 (5 pixels of glyph, 1 of spacing).
pub const CHAR_WIDTH: usize = 6;
/// Height of one line of labels at scale 1 (7 pixels of glyph, 2 of spacing).
pub const LINE_HEIGHT: usize = 9;

impl Canvas {
    /// A canvas filled with one colour.
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Self {
        Canvas {
            width,
            height,
            rgb: background.repeat(width * height),
        }
    }

    /// Sets one pixel (ignored outside the canvas).
    pub fn put(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let at = (y as usize * self.width + x as usize) * 3;
        self.rgb[at..at + 3].copy_from_slice(&colour);
    }

    /// Copies a `w × h` RGB tile with its top-left corner at (x, y).
    pub fn blit(&mut self, x: i64, y: i64, w: usize, h: usize, tile: &[u8]) {
        for ty in 0..h {
            for tx in 0..w {
                let at = (ty * w + tx) * 3;
                let Some(p) = tile.get(at..at + 3) else {
                    return;
                };
                self.put(x + tx as i64, y + ty as i64, [p[0], p[1], p[2]]);
            }
        }
    }

    /// Copies the disc inscribed in a square `size × size` tile (a sphere render) with its
    /// top-left corner at (x, y): pixels whose centre lies outside the disc are left as they
    /// were, so spheres can sit over other pictures.
    pub fn blit_disc(&mut self, x: i64, y: i64, size: usize, tile: &[u8]) {
        let r = size as f64 / 2.0;
        for ty in 0..size {
            for tx in 0..size {
                let (dx, dy) = (tx as f64 + 0.5 - r, ty as f64 + 0.5 - r);
                let at = (ty * size + tx) * 3;
                if dx * dx + dy * dy >= r * r {
                    continue;
                }
                let Some(p) = tile.get(at..at + 3) else {
                    return;
                };
                self.put(x + tx as i64, y + ty as i64, [p[0], p[1], p[2]]);
            }
        }
    }

    /// A one-pixel circle outline of radius `r` around (cx, cy).
    pub fn ring(&mut self, cx: f64, cy: f64, r: f64, colour: [u8; 3]) {
        let steps = (8.0 * r).ceil().max(16.0) as usize;
        for s in 0..steps {
            let a = s as f64 / steps as f64 * std::f64::consts::TAU;
            self.put(
                (cx + r * a.cos()).round() as i64,
                (cy + r * a.sin()).round() as i64,
                colour,
            );
        }
    }

    /// Draws `text` with its top-left corner at (x, y), each font pixel `scale × scale`.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: usize, colour: [u8; 3]) {
        let scale = scale.max(1);
        for (n, ch) in text.chars().enumerate() {
            let glyph = glyph(ch);
            let left = x + (n * CHAR_WIDTH * scale) as i64;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0b10000 >> col) == 0 {
                        continue;
                    }
                    for dy in 0..scale {
                        for dx in 0..scale {
                            self.put(
                                left + (col * scale + dx) as i64,
                                y + (row * scale + dy) as i64,
                                colour,
                            );
                        }
                    }
                }
            }
        }
    }

    /// Writes the canvas as a PNG, atomically.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        crate::picture::render::write_png(path, self.width, self.height, &self.rgb)
    }
}

/// The 5 × 7 glyph of a character: 7 rows, the top bit of 5 is the left column.
fn glyph(ch: char) -> [u8; 7] {
    match ch.to_ascii_uppercase() {
        ' ' => [0; 7],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        _ => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lit(c: &Canvas, x: usize, y: usize) -> bool {
        c.rgb[(y * c.width + x) * 3] != 0
    }

    #[test]
    fn text_draws_the_glyph_bits_at_the_position() {
        let mut c = Canvas::new(20, 10, [0; 3]);
        c.text(2, 1, "L1", 1, [255; 3]);
        // 'L': the left column of rows 0..7, and the whole bottom row.
        for row in 0..7 {
            assert!(lit(&c, 2, 1 + row));
            assert_eq!(lit(&c, 3, 1 + row), row == 6);
        }
        // '1' starts one character cell later; its top row is 0x04, the middle column.
        assert!(lit(&c, 2 + CHAR_WIDTH + 2, 1));
        assert!(!lit(&c, 2 + CHAR_WIDTH, 1));
        // Nothing outside the two cells.
        assert!((0..20).all(|x| !lit(&c, x, 0) && !lit(&c, x, 9)));
    }

    #[test]
    fn drawing_off_the_edges_clips_instead_of_panicking() {
        let mut c = Canvas::new(4, 4, [0; 3]);
        c.text(-3, -3, "WW", 2, [255; 3]);
        c.ring(2.0, 2.0, 10.0, [255; 3]);
        c.blit(3, 3, 2, 2, &[9; 12]);
        assert!(lit(&c, 3, 3));
        assert_eq!(c.rgb.len(), 48);
    }

    #[test]
    fn blit_disc_copies_only_the_inscribed_disc() {
        let mut c = Canvas::new(4, 4, [7; 3]);
        c.blit_disc(0, 0, 4, &[0; 48]);
        // Corners stay, the centre (even black) is copied.
        assert!(lit(&c, 0, 0) && lit(&c, 3, 3));
        assert!(!lit(&c, 1, 1) && !lit(&c, 2, 2) && !lit(&c, 1, 0));
    }
}
