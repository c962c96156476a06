//! Line charts for training curves (loss, validation metrics), drawn with tiny-skia. No text:
//! fonts differ between machines and would make the images non-reproducible; the numbers are in
//! the CSV next to the chart. Faint grid lines mark each decade of a log y-axis.

use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, Transform};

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
