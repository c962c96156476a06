//! Charts: line charts for training curves (loss, validation metrics) and labelled bar charts
//! for data-set statistics, drawn with tiny-skia. Curves carry no text (the numbers are in the
//! CSV next to the chart); bars are labelled with armo's built-in bitmap font ([`crate::text`]),
//! so the images are the same on every machine. Faint grid lines mark each decade of a log y-axis.

use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

use crate::text;

/// One curve: points (x, y) and an RGB colour.
pub struct Series {
    pub points: Vec<(f64, f64)>,
    pub color: [u8; 3],
}

/// Draws the series on a shared x range and a log₁₀ y-axis (points with y ≤ 0 are skipped).
pub fn log_chart(series: &[Series], width: u32, height: u32) -> Pixmap {
    let mut pixmap = Pixmap::new(width.max(16), height.max(16)).expect("non-zero size");
    pixmap.fill(Color::WHITE);
    let points = series.iter().flat_map(|s| s.points.iter()).filter(|p| p.1 > 0.0 && p.0.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in points {
        let ly = y.log10();
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(ly), y1.max(ly));
    }
    if x0 > x1 {
        return pixmap;
    }
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let margin = 8.0;
    let (w, h) = (width as f64 - 2.0 * margin, height as f64 - 2.0 * margin);
    let to_px = |x: f64, ly: f64| {
        ((margin + (x - x0) / (x1 - x0) * w) as f32, (margin + (y1 - ly) / (y1 - y0) * h) as f32)
    };
    let mut grid = Paint::default();
    grid.set_color_rgba8(200, 200, 200, 255);
    let thin = Stroke { width: 1.0, ..Stroke::default() };
    let mut decade = y0;
    while decade <= y1 {
        let mut pb = PathBuilder::new();
        let (a, y) = to_px(x0, decade);
        let (b, _) = to_px(x1, decade);
        pb.move_to(a, y);
        pb.line_to(b, y);
        if let Some(path) = pb.finish() {
            pixmap.stroke_path(&path, &grid, &thin, Transform::identity(), None);
        }
        decade += 1.0;
    }
    for s in series {
        let mut pb = PathBuilder::new();
        let mut started = false;
        for &(x, y) in s.points.iter().filter(|p| p.1 > 0.0) {
            let (px, py) = to_px(x, y.log10());
            if started {
                pb.line_to(px, py);
            } else {
                pb.move_to(px, py);
                started = true;
            }
        }
        let mut paint = Paint::default();
        paint.set_color_rgba8(s.color[0], s.color[1], s.color[2], 255);
        paint.anti_alias = true;
        if let Some(path) = pb.finish() {
            pixmap.stroke_path(
                &path,
                &paint,
                &Stroke { width: 1.5, ..Stroke::default() },
                Transform::identity(),
                None,
            );
        }
    }
    pixmap
}

/// A bar chart titled `title`: one bar per `(label, value)`, its value above it and its label
/// below (cut to fit), on a linear axis from 0 to the largest value.
pub fn bar_chart(title: &str, bars: &[(String, f64)], width: u32, height: u32) -> Pixmap {
    let (width, height) = (width.max(64), height.max(64));
    let mut pixmap = Pixmap::new(width, height).expect("non-zero size");
    pixmap.fill(Color::WHITE);
    let glyph = text::GLYPH as f32;
    text::draw(&mut pixmap, 6.0, 6.0, &text::fit(title, width - 12, 1), 1, [20, 20, 20]);
    if bars.is_empty() {
        return pixmap;
    }
    let top = 6.0 + glyph * 3.5;
    let bottom = height as f32 - glyph * 2.5;
    let max = bars.iter().map(|b| b.1).fold(0.0f64, f64::max).max(1e-12);
    let slot = (width as f32 - 12.0) / bars.len() as f32;
    let mut fill = Paint::default();
    fill.set_color_rgba8(70, 120, 190, 255);
    for (i, (label, value)) in bars.iter().enumerate() {
        let x = 6.0 + i as f32 * slot;
        let h = ((value.max(0.0) / max) as f32 * (bottom - top)).max(if *value > 0.0 { 1.0 } else { 0.0 });
        if let Some(r) = Rect::from_xywh(x + slot * 0.15, bottom - h, slot * 0.7, h) {
            pixmap.fill_rect(r, &fill, Transform::identity(), None);
        }
        let centred = |pixmap: &mut Pixmap, s: &str, y: f32| {
            let s = text::fit(s, slot as u32, 1);
            text::draw(pixmap, x + (slot - text::width(&s, 1) as f32) * 0.5, y, &s, 1, [20, 20, 20]);
        };
        let shown = if value.fract() == 0.0 { format!("{value}") } else { format!("{value:.2}") };
        centred(&mut pixmap, &shown, bottom - h - glyph - 3.0);
        centred(&mut pixmap, label, bottom + 5.0);
    }
    pixmap
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_are_as_tall_as_their_values() {
        let bars = vec![("a".to_string(), 10.0), ("b".to_string(), 5.0), ("c".to_string(), 0.0)];
        let chart = bar_chart("counts", &bars, 300, 200);
        // Rows of the bar colour in each bar's middle column.
        let bar_rows = |i: usize| {
            let x = 6 + (i as f32 * 96.0 + 48.0) as u32;
            (0..200u32)
                .filter(|&y| {
                    let p = chart.pixels()[(y * 300 + x) as usize];
                    (p.red(), p.green(), p.blue()) == (70, 120, 190)
                })
                .count() as i64
        };
        let (a, b, c) = (bar_rows(0), bar_rows(1), bar_rows(2));
        assert!(a > 100, "{a}");
        assert!((a - 2 * b).abs() <= 2, "{a} vs {b}");
        assert_eq!(c, 0);
    }
}
