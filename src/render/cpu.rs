//! The CPU rasterizer: a `Scene` painted by tiny-skia (anti-aliased polygons, polylines and
//! circles) with its text drawn by ab_glyph in egui's monospace face (Hack) at egui's sizes, so
//! a frame looks as the wgpu renderer's does. No GPU stack is loaded: the Python envs draw
//! their `rgb_array` frames with it, where Mesa's LLVM would meet another LLVM in the user's
//! process (triton's, imported by torch), and the CLI falls back to it where wgpu finds no adapter.

use super::frame::{check_size, Rasterizer, RenderError, RgbaImage};
use crate::scene::{Rgba, Scene, Shape};
use ab_glyph::{Font, FontRef, ScaleFont};
use tiny_skia::{Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// Paints scenes into one reused `width` x `height` pixmap.
pub struct CpuRenderer {
    pixmap: Pixmap,
    font: FontRef<'static>,
    /// Why the CPU draws (e.g. wgpu found no adapter), shown in its name.
    pub note: Option<String>,
}

/// Where egui puts a text shape's first line, in pixels from its anchor (as `gpu.rs` draws it).
const TEXT_OFFSET: (f32, f32) = (6.0, 4.0);

fn color(c: Rgba) -> Color {
    Color::from_rgba8(c.0, c.1, c.2, c.3)
}

fn paint(c: Rgba) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(color(c));
    p.anti_alias = true;
    p
}

impl CpuRenderer {
    /// A renderer of `width` x `height` images.
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        check_size(width, height)?;
        let pixmap = Pixmap::new(width, height).ok_or(RenderError::Size(width, height))?;
        let font = FontRef::try_from_slice(epaint_default_fonts::HACK_REGULAR)
            .map_err(|e| RenderError::Device(format!("the embedded Hack font: {e}")))?;
        Ok(CpuRenderer { pixmap, font, note: None })
    }

    fn shape(&mut self, scene: &Scene, s: &Shape) {
        let (w, h) = (self.pixmap.width(), self.pixmap.height());
        let px = |p: &[f32; 2]| scene.to_pixels(*p, w, h);
        let scale = scene.scale(w, h);
        match s {
            Shape::Polygon { points, fill } => {
                if let Some(path) = polyline(points.iter().map(px), true) {
                    self.pixmap.fill_path(&path, &paint(*fill), FillRule::Winding, Transform::identity(), None);
                }
            }
            Shape::Line { points, width, color: c } => {
                let stroke = Stroke {
                    width: width * scale,
                    line_cap: LineCap::Butt,
                    line_join: LineJoin::Miter,
                    ..Stroke::default()
                };
                if let Some(path) = polyline(points.iter().map(px), false) {
                    self.pixmap.stroke_path(&path, &paint(*c), &stroke, Transform::identity(), None);
                }
            }
            Shape::Circle { center, radius, fill } => {
                let [x, y] = px(center);
                if let Some(path) = PathBuilder::from_circle(x, y, radius * scale) {
                    self.pixmap.fill_path(&path, &paint(*fill), FillRule::Winding, Transform::identity(), None);
                }
            }
            Shape::Text { pos, text, size, color: c } => {
                let [x, y] = px(pos);
                self.text(x + TEXT_OFFSET.0, y + TEXT_OFFSET.1, text, *size, *c);
            }
        }
    }

    /// Left-top anchored lines of text at egui's `size` (the em square, in pixels).
    fn text(&mut self, x0: f32, y0: f32, text: &str, size: f32, c: Rgba) {
        // egui's size is the em square in pixels; ab_glyph's scale is the ascent-to-descent height
        let em = self.font.units_per_em().unwrap_or(2048.0);
        let font = self.font.as_scaled(ab_glyph::PxScale::from(size * self.font.height_unscaled() / em));
        let row = font.height() + font.line_gap();
        let (w, h) = (self.pixmap.width() as i32, self.pixmap.height() as i32);
        let data = self.pixmap.data_mut();
        for (k, line) in text.split('\n').enumerate() {
            let baseline = y0 + k as f32 * row + font.ascent();
            let mut x = x0;
            for ch in line.chars() {
                let id = font.glyph_id(ch);
                let glyph = id.with_scale_and_position(font.scale(), ab_glyph::point(x, baseline));
                x += font.h_advance(id);
                let Some(outline) = self.font.outline_glyph(glyph) else { continue };
                let b = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    let (px, py) = (b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32);
                    if (0..w).contains(&px) && (0..h).contains(&py) {
                        let i = 4 * (py as usize * w as usize + px as usize);
                        blend_over(&mut data[i..i + 4], c, coverage.clamp(0.0, 1.0));
                    }
                });
            }
        }
    }
}

/// Source-over of `c` at `coverage` onto one premultiplied RGBA8 pixel.
fn blend_over(dst: &mut [u8], c: Rgba, coverage: f32) {
    let a = c.3 as f32 / 255.0 * coverage;
    let src = [c.0, c.1, c.2];
    for k in 0..3 {
        dst[k] = (src[k] as f32 * a + dst[k] as f32 * (1.0 - a)).round() as u8;
    }
    dst[3] = (255.0 * a + dst[3] as f32 * (1.0 - a)).round() as u8;
}

/// The path through `points` (closed into a polygon when `close`); `None` with under two points.
fn polyline(mut points: impl Iterator<Item = [f32; 2]>, close: bool) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    let [x, y] = points.next()?;
    pb.move_to(x, y);
    for [x, y] in points {
        pb.line_to(x, y);
    }
    if close {
        pb.close();
    }
    pb.finish()
}

impl Rasterizer for CpuRenderer {
    fn size(&self) -> (u32, u32) {
        (self.pixmap.width(), self.pixmap.height())
    }

    fn render(&mut self, scene: &Scene) -> Result<RgbaImage, RenderError> {
        self.pixmap.fill(color(scene.background));
        for s in &scene.shapes {
            self.shape(scene, s);
        }
        let mut pixels = Vec::with_capacity(self.pixmap.data().len());
        for p in self.pixmap.pixels() {
            let c = p.demultiply();
            pixels.extend_from_slice(&[c.red(), c.green(), c.blue(), c.alpha()]);
        }
        Ok(RgbaImage { width: self.pixmap.width(), height: self.pixmap.height(), pixels })
    }

    fn name(&self) -> String {
        match &self.note {
            Some(n) => format!("CPU (tiny-skia; {n})"),
            None => "CPU (tiny-skia)".into(),
        }
    }
}
