//! Text in an 8×8 bitmap font, written straight into a pixmap.

use font8x8::{BASIC_FONTS, UnicodeFonts};
use tiny_skia::{Pixmap, PremultipliedColorU8};

/// Side of one glyph cell at scale 1, pixels.
pub(crate) const GLYPH: u32 = 8;

/// Width of `text` at `scale`, pixels.
pub(crate) fn width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * GLYPH * scale
}

/// Writes `text` with its top-left corner at `(x, y)`, each font pixel `scale × scale` pixels,
/// in an opaque `color`; characters the font lacks are drawn as `?`, pixels outside the pixmap
/// are skipped.
pub(crate) fn draw(pixmap: &mut Pixmap, text: &str, x: i32, y: i32, scale: u32, color: [u8; 3]) {
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let Some(ink) = PremultipliedColorU8::from_rgba(color[0], color[1], color[2], 255) else {
        return;
    };
    let pixels = pixmap.pixels_mut();
    let s = scale.max(1) as i32;
    for (k, c) in text.chars().enumerate() {
        let glyph = BASIC_FONTS
            .get(c)
            .or_else(|| BASIC_FONTS.get('?'))
            .unwrap_or([0; 8]);
        let left = x + k as i32 * GLYPH as i32 * s;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..GLYPH as i32 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..s {
                    for dx in 0..s {
                        let px = left + col * s + dx;
                        let py = y + row as i32 * s + dy;
                        if (0..w).contains(&px) && (0..h).contains(&py) {
                            pixels[(py * w + px) as usize] = ink;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_sets_pixels_inside_its_box_only() {
        let mut pixmap = Pixmap::new(40, 20).expect("non-zero size");
        draw(&mut pixmap, "17", 2, 3, 2, [255, 0, 0]);
        let inked: Vec<(u32, u32)> = (0..20)
            .flat_map(|y| (0..40).map(move |x| (x, y)))
            .filter(|&(x, y)| pixmap.pixels()[(y * 40 + x) as usize].alpha() == 255)
            .collect();
        assert!(inked.len() > 20);
        let right = 2 + width("17", 2);
        assert!(
            inked
                .iter()
                .all(|&(x, y)| (2..right).contains(&x) && (3..3 + 16).contains(&y))
        );
        // Off the edge: no panic.
        draw(&mut pixmap, "x", -5, 15, 3, [0, 0, 0]);
    }
}
