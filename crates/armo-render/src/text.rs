//! Labels in pictures (ids under contact-sheet panels, numbers on charts) from a public-domain
//! 8×8 bitmap font compiled into armo (font8x8), so a picture is the same on every machine.

use tiny_skia::{Paint, Pixmap, Rect, Transform};

/// Pixels per glyph side at `scale` 1.
pub const GLYPH: u32 = 8;

/// Width of `text` in pixels at `scale`.
pub fn width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * GLYPH * scale.max(1)
}

/// `text` cut to at most `pixels` wide at `scale` (0 counts as 1, as in [`draw`]), its start replaced by `..` when cut (the end of
/// an id, a file's name, is what tells models apart).
pub fn fit(text: &str, pixels: u32, scale: u32) -> String {
    let room = (pixels / (GLYPH * scale.max(1))) as usize;
    let n = text.chars().count();
    if n <= room {
        return text.to_string();
    }
    let keep = room.saturating_sub(2);
    let tail: String = text.chars().skip(n - keep).collect();
    format!("{}{tail}", &".."[..room.min(2)])
}

/// Draws `text` with its top-left corner at `(x, y)`, each font pixel a `scale`-pixel square.
/// Characters outside ASCII are drawn as `?`.
pub fn draw(pixmap: &mut Pixmap, x: f32, y: f32, text: &str, scale: u32, rgb: [u8; 3]) {
    let mut paint = Paint::default();
    paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    paint.anti_alias = false;
    let s = scale.max(1) as f32;
    for (k, c) in text.chars().enumerate() {
        let code = if c.is_ascii() { c as usize } else { '?' as usize };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let left = x + k as f32 * GLYPH as f32 * s;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                // Bit 0 is the glyph's leftmost pixel.
                if bits >> col & 1 == 1 {
                    let r = Rect::from_xywh(left + col as f32 * s, y + row as f32 * s, s, s);
                    if let Some(r) = r {
                        pixmap.fill_rect(r, &paint, Transform::identity(), None);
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
    fn draws_glyphs_where_asked_and_fits_long_text() {
        let mut pixmap = Pixmap::new(64, 16).unwrap();
        draw(&mut pixmap, 0.0, 0.0, "I1", 1, [0, 0, 0]);
        let inked = |x0: u32, x1: u32| {
            (0..16).any(|y| (x0..x1).any(|x| pixmap.pixels()[(y * 64 + x) as usize].alpha() > 0))
        };
        assert!(inked(0, 8) && inked(8, 16), "both glyphs drawn");
        assert!(!inked(16, 64), "nothing past the text");
        // A space draws nothing.
        let mut blank = Pixmap::new(8, 8).unwrap();
        draw(&mut blank, 0.0, 0.0, " ", 1, [0, 0, 0]);
        assert!(blank.pixels().iter().all(|p| p.alpha() == 0));
        assert_eq!(width("abc", 2), 48);
        assert_eq!(fit("short", 80, 1), "short");
        let cut = fit("luanti_mobs_mc/mobs_mc_horse", 80, 1);
        assert_eq!(cut, "..mc_horse");
        assert_eq!(width(&cut, 1), 80);
    }
}
