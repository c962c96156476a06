//! armo-render owns armo's pictures: a headless, pure-Rust (tiny-skia) orthographic renderer of
//! a model — the mesh shaded and semi-transparent, bones and joints on top (root marked in red),
//! optionally one joint's weights as a heat map — in one or more views side by side, contact
//! sheets of many models (with ids under them), and film strips of a clip's frames. Used by `armo render`, `armo
//! animate`, dataset review sheets and the docs figures. [`plot`] draws training curves.

pub mod plot;
pub mod text;

use armo_core::{Mesh, Model, Skeleton, Vec3};
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// A camera direction (orthographic).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Looking along −z: x to the right, y up.
    Front,
    /// Looking along +x (from the model's left... the viewer's right): −z to the right, y up.
    Side,
    /// Looking down −y: x to the right, −z up.
    Top,
    /// From the front-right and a little above (40° round, 20° up): shows a creature's depth,
    /// the default for contact sheets.
    ThreeQuarter,
}

impl View {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "front" => Some(Self::Front),
            "side" => Some(Self::Side),
            "top" => Some(Self::Top),
            "three-quarter" | "3q" => Some(Self::ThreeQuarter),
            _ => None,
        }
    }

    /// Screen right, screen up, and towards the viewer.
    fn axes(self) -> (Vec3, Vec3, Vec3) {
        match self {
            View::Front => (Vec3::X, Vec3::Y, Vec3::Z),
            View::Side => (-Vec3::Z, Vec3::Y, Vec3::X),
            View::Top => (Vec3::X, -Vec3::Z, Vec3::Y),
            View::ThreeQuarter => {
                let (azimuth, elevation) = (40f32.to_radians(), 20f32.to_radians());
                let toward = Vec3::new(
                    azimuth.sin() * elevation.cos(),
                    elevation.sin(),
                    azimuth.cos() * elevation.cos(),
                );
                let right = Vec3::Y.cross(toward).normalize();
                (right, toward.cross(right), toward)
            }
        }
    }
}

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub views: Vec<View>,
    /// Width and height of one view, pixels.
    pub size: u32,
    /// Colour the mesh by this joint's weights (blue 0 → red 1) instead of plain shading.
    pub weights_of: Option<usize>,
    pub mesh_opacity: f32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self { views: vec![View::Front, View::Side], size: 512, weights_of: None, mesh_opacity: 0.55 }
    }
}

/// Renders `model` into one image with the views side by side.
pub fn render(model: &Model, options: &RenderOptions) -> Pixmap {
    let n = options.views.len().max(1) as u32;
    let mut pixmap = Pixmap::new(options.size * n, options.size).expect("non-zero size");
    pixmap.fill(Color::from_rgba8(250, 250, 250, 255));
    for (i, &view) in options.views.iter().enumerate() {
        draw_view(&mut pixmap, model, view, (i as f32 * options.size as f32, 0.0), options);
    }
    pixmap
}

/// Height of a contact-sheet panel's caption strip, pixels.
const CAPTION: u32 = 14;

/// A grid of `columns` panels, one per model, each showing `views` side by side at `size` pixels
/// and, when `captions` has one for it, a caption below (cut at the start to fit: see
/// [`text::fit`]).
pub fn contact_sheet(
    models: &[Model],
    captions: &[String],
    columns: usize,
    views: &[View],
    size: u32,
) -> Pixmap {
    let columns = columns.max(1);
    let rows = models.len().div_ceil(columns).max(1);
    let views = if views.is_empty() { &[View::Front][..] } else { views };
    let caption = if captions.is_empty() { 0 } else { CAPTION };
    let (panel_w, panel_h) = (size * views.len() as u32, size + caption);
    let mut pixmap = Pixmap::new(panel_w * columns as u32, panel_h * rows as u32).expect("non-zero size");
    pixmap.fill(Color::from_rgba8(250, 250, 250, 255));
    let options = RenderOptions { views: views.to_vec(), size, ..Default::default() };
    for (i, model) in models.iter().enumerate() {
        let origin = ((i % columns) as f32 * panel_w as f32, (i / columns) as f32 * panel_h as f32);
        for (v, &view) in views.iter().enumerate() {
            draw_view(&mut pixmap, model, view, (origin.0 + (v as u32 * size) as f32, origin.1), &options);
        }
        if let Some(label) = captions.get(i) {
            let label = text::fit(label, panel_w.saturating_sub(4), 1);
            let x = origin.0 + panel_w.saturating_sub(text::width(&label, 1)) as f32 * 0.5;
            text::draw(&mut pixmap, x, origin.1 + size as f32 + 3.0, &label, 1, [30, 30, 30]);
        }
        // Thin frame between panels.
        let frame = PathBuilder::from_rect(
            tiny_skia::Rect::from_xywh(
                origin.0 + 0.5,
                origin.1 + 0.5,
                panel_w as f32 - 1.0,
                panel_h as f32 - 1.0,
            )
            .expect("positive"),
        );
        pixmap.stroke_path(
            &frame,
            &paint(200, 200, 200, 255),
            &Stroke::default(),
            Transform::identity(),
            None,
        );
    }
    pixmap
}

fn paint(r: u8, g: u8, b: u8, a: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(r, g, b, a);
    p.anti_alias = true;
    p
}

/// Blue → white → red.
fn heat(w: f32) -> (u8, u8, u8) {
    let w = w.clamp(0.0, 1.0);
    let lerp = |a: f32, b: f32, t: f32| (a + (b - a) * t) as u8;
    if w < 0.5 {
        let t = w * 2.0;
        (lerp(40.0, 240.0, t), lerp(80.0, 240.0, t), lerp(220.0, 240.0, t))
    } else {
        let t = (w - 0.5) * 2.0;
        (lerp(240.0, 220.0, t), lerp(240.0, 40.0, t), lerp(240.0, 30.0, t))
    }
}

fn draw_view(pixmap: &mut Pixmap, model: &Model, view: View, origin: (f32, f32), options: &RenderOptions) {
    if let Some(frame) = framing(std::slice::from_ref(model)) {
        draw_framed(pixmap, model, view, origin, options, frame);
    }
}

/// The centre and longest side of the box around the models' meshes and joints.
fn framing(models: &[Model]) -> Option<(Vec3, f32)> {
    let mut points: Vec<Vec3> = Vec::new();
    for model in models {
        points.extend_from_slice(&model.mesh.positions);
        if let Some(s) = model.skeleton() {
            points.extend_from_slice(&s.positions);
        }
    }
    let (lo, hi) = armo_core::bounds_of(&points)?;
    Some(((lo + hi) * 0.5, (hi - lo).max_element().max(1e-9)))
}

/// Draws `model` in the panel at `origin`, the box `(centre, extent)` fitting the panel.
fn draw_framed(
    pixmap: &mut Pixmap,
    model: &Model,
    view: View,
    origin: (f32, f32),
    options: &RenderOptions,
    (centre, extent): (Vec3, f32),
) {
    let (right, up, toward) = view.axes();
    let mesh = &model.mesh;
    let size = options.size as f32;
    // A margin round the box.
    let scale = 0.88 * size / extent;
    let project = |p: Vec3| {
        let q = p - centre;
        (
            origin.0 + size * 0.5 + q.dot(right) * scale,
            origin.1 + size * 0.5 - q.dot(up) * scale,
            q.dot(toward),
        )
    };
    draw_mesh(pixmap, model, mesh, &project, toward, options);
    if let Some(s) = model.skeleton() {
        draw_skeleton(pixmap, s, &project, size);
    }
}

/// Rows of panels, each row framed as one (so motion across a row shows: frames of a clip, a
/// source above its transfer), every panel `size` pixels in `view`.
pub fn film_strip(rows: &[Vec<Model>], view: View, size: u32) -> Pixmap {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0).max(1);
    let mut pixmap =
        Pixmap::new(size * columns as u32, size * rows.len().max(1) as u32).expect("non-zero size");
    pixmap.fill(Color::from_rgba8(250, 250, 250, 255));
    let options = RenderOptions { views: vec![view], size, ..Default::default() };
    for (r, row) in rows.iter().enumerate() {
        let Some(frame) = framing(row) else { continue };
        for (c, model) in row.iter().enumerate() {
            let origin = (c as f32 * size as f32, r as f32 * size as f32);
            draw_framed(&mut pixmap, model, view, origin, &options, frame);
        }
    }
    pixmap
}

fn draw_mesh(
    pixmap: &mut Pixmap,
    model: &Model,
    mesh: &Mesh,
    project: &dyn Fn(Vec3) -> (f32, f32, f32),
    toward: Vec3,
    options: &RenderOptions,
) {
    let projected: Vec<(f32, f32, f32)> = mesh.positions.iter().map(|&p| project(p)).collect();
    // Painter's algorithm: far triangles first.
    let mut order: Vec<usize> = (0..mesh.triangles.len()).collect();
    let depth = |t: usize| mesh.triangles[t].iter().map(|&i| projected[i as usize].2).sum::<f32>();
    order.sort_by(|&a, &b| depth(a).total_cmp(&depth(b)));
    let alpha = (options.mesh_opacity.clamp(0.0, 1.0) * 255.0) as u8;
    let weights = options.weights_of.and_then(|j| model.rig.as_ref().map(|r| (j as u32, &r.skin)));
    for t in order {
        let [a, b, c] = mesh.triangles[t].map(|i| i as usize);
        let normal = (mesh.positions[b] - mesh.positions[a]).cross(mesh.positions[c] - mesh.positions[a]);
        let Some(normal) = normal.try_normalize() else { continue };
        let light = 0.35 + 0.65 * normal.dot(toward).abs();
        let (r, g, bl) = match weights {
            Some((joint, skin)) => {
                heat((skin.weight(a, joint) + skin.weight(b, joint) + skin.weight(c, joint)) / 3.0)
            }
            None => (150, 170, 200),
        };
        let shade = |x: u8| (x as f32 * light) as u8;
        // Edge-on triangles cover no pixel (and tiny-skia refuses them).
        let (pa, pb, pc) = (projected[a], projected[b], projected[c]);
        if ((pb.0 - pa.0) * (pc.1 - pa.1) - (pc.0 - pa.0) * (pb.1 - pa.1)).abs() < 0.05 {
            continue;
        }
        let mut path = PathBuilder::new();
        path.move_to(projected[a].0, projected[a].1);
        path.line_to(projected[b].0, projected[b].1);
        path.line_to(projected[c].0, projected[c].1);
        path.close();
        if let Some(path) = path.finish() {
            pixmap.fill_path(
                &path,
                &paint(shade(r), shade(g), shade(bl), alpha),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
}

fn draw_skeleton(pixmap: &mut Pixmap, s: &Skeleton, project: &dyn Fn(Vec3) -> (f32, f32, f32), size: f32) {
    let stroke = Stroke { width: (size / 220.0).max(1.5), ..Stroke::default() };
    for (p, c) in s.bones() {
        let (a, b) = (project(s.positions[p]), project(s.positions[c]));
        if (a.0 - b.0).abs() + (a.1 - b.1).abs() < 0.1 {
            continue;
        }
        let mut path = PathBuilder::new();
        path.move_to(a.0, a.1);
        path.line_to(b.0, b.1);
        if let Some(path) = path.finish() {
            pixmap.stroke_path(&path, &paint(230, 120, 20, 255), &stroke, Transform::identity(), None);
        }
    }
    let radius = (size / 140.0).max(2.0);
    for j in 0..s.len() {
        let (x, y, _) = project(s.positions[j]);
        let (r, col) = if s.parents[j].is_none() {
            (radius * 1.7, paint(220, 30, 30, 255))
        } else {
            (radius, paint(40, 40, 40, 255))
        };
        if let Some(circle) = PathBuilder::from_circle(x, y, r) {
            pixmap.fill_path(&circle, &col, FillRule::Winding, Transform::identity(), None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_mesh_bones_and_a_red_root() {
        let model = armo_testkit::rigged_tube(1.0, 6, 3);
        let png = render(
            &model,
            &RenderOptions {
                views: vec![View::Front, View::Side, View::Top],
                size: 128,
                ..Default::default()
            },
        );
        assert_eq!((png.width(), png.height()), (384, 128));
        let pixels = png.pixels();
        let background = pixels.iter().filter(|p| (p.red(), p.green(), p.blue()) == (250, 250, 250)).count();
        assert!(background < pixels.len() * 95 / 100, "something was drawn");
        assert!(pixels.iter().any(|p| p.red() > 200 && p.green() < 60 && p.blue() < 60), "a red root");
        // The front view of a vertical tube is taller than wide: drawn pixels span more rows.
        let drawn = |x: usize, y: usize| {
            let p = pixels[y * 384 + x];
            (p.red(), p.green(), p.blue()) != (250, 250, 250)
        };
        let rows = (0..128).filter(|&y| (0..128).any(|x| drawn(x, y))).count();
        let cols = (0..128).filter(|&x| (0..128).any(|y| drawn(x, y))).count();
        assert!(rows > 2 * cols, "rows {rows} cols {cols}");
    }

    #[test]
    fn contact_sheet_panels_have_every_view_and_a_caption_below() {
        let models = vec![armo_testkit::rigged_tube(1.0, 6, 3); 3];
        let captions: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let sheet = contact_sheet(&models, &captions, 2, &[View::Front, View::Side], 64);
        assert_eq!((sheet.width(), sheet.height()), (2 * 2 * 64, 2 * (64 + CAPTION)));
        // Text is dark grey; the mesh is drawn in lighter, bluish shades.
        let dark = |y0: u32, y1: u32| {
            (y0..y1).any(|y| {
                (0..sheet.width()).any(|x| {
                    let p = sheet.pixels()[(y * sheet.width() + x) as usize];
                    (p.red(), p.green(), p.blue()) == (30, 30, 30)
                })
            })
        };
        assert!(dark(64, 64 + CAPTION), "first row's captions");
        assert!(!dark(0, 64), "no caption colour over the models");
        let plain = contact_sheet(&models, &[], 3, &[View::Front], 64);
        assert_eq!((plain.width(), plain.height()), (3 * 64, 64));
    }

    #[test]
    fn weight_heat_map_shows_both_ends() {
        let model = armo_testkit::rigged_tube(1.0, 6, 2);
        let options =
            RenderOptions { views: vec![View::Front], size: 96, weights_of: Some(0), mesh_opacity: 1.0 };
        let png = render(&model, &options);
        let reddish = png.pixels().iter().filter(|p| p.red() as i32 > p.blue() as i32 + 60).count();
        let bluish = png.pixels().iter().filter(|p| p.blue() as i32 > p.red() as i32 + 60).count();
        assert!(reddish > 20 && bluish > 20, "{reddish} {bluish}");
    }
}
