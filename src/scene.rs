//! `Scene`: what an env looks like at one moment, as shapes in world coordinates. Envs build
//! scenes; renderers rasterize them. Nothing here touches a GPU.

/// An sRGB colour with alpha.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgba(pub u8, pub u8, pub u8, pub u8);

impl Rgba {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Rgba(r, g, b, 255)
    }
    pub const WHITE: Rgba = Rgba::rgb(255, 255, 255);
    pub const BLACK: Rgba = Rgba::rgb(0, 0, 0);
}

/// One shape, in world coordinates (y up).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A filled convex polygon.
    Polygon { points: Vec<[f32; 2]>, fill: Rgba },
    /// An open polyline of the given width (world units).
    Line { points: Vec<[f32; 2]>, width: f32, color: Rgba },
    /// A filled circle.
    Circle { center: [f32; 2], radius: f32, fill: Rgba },
    /// Text anchored at its top-left corner; `size` in pixels (text does not scale with the view).
    Text { pos: [f32; 2], text: String, size: f32, color: Rgba },
}

/// A picture of an env: the world rectangle it shows (fitted into the image with its aspect
/// ratio kept), a background, and shapes painted in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The world rectangle `[min_x, min_y, max_x, max_y]` shown, stretched over the image.
    pub view: [f32; 4],
    pub background: Rgba,
    pub shapes: Vec<Shape>,
}

impl Scene {
    /// An empty scene over `view`.
    pub fn new(view: [f32; 4], background: Rgba) -> Self {
        Scene { view, background, shapes: Vec::new() }
    }
    /// Add a shape.
    pub fn push(&mut self, s: Shape) {
        self.shapes.push(s);
    }
    /// Add a text overlay in the top-left corner, one line per entry.
    /// The text sits on a translucent white box, so it reads on dark scenes too (LunarLander's sky).
    pub fn overlay(&mut self, lines: &[String]) {
        let [x0, _, _, y1] = self.view;
        // about one world unit per pixel in the envs' pygame-sized views; 14 px monospace text
        let w = 12.0 + 8.5 * lines.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f32;
        let h = 8.0 + 17.0 * lines.len() as f32;
        self.shapes.push(Shape::Polygon {
            points: vec![[x0, y1], [x0 + w, y1], [x0 + w, y1 - h], [x0, y1 - h]],
            fill: Rgba(255, 255, 255, 200),
        });
        self.shapes.push(Shape::Text { pos: [x0, y1], text: lines.join("\n"), size: 14.0, color: Rgba::BLACK });
    }
    /// Pixels per world unit in a `width` x `height` image: the view fits, aspect kept.
    pub fn scale(&self, width: u32, height: u32) -> f32 {
        let [x0, y0, x1, y1] = self.view;
        (width as f32 / (x1 - x0)).min(height as f32 / (y1 - y0))
    }
    /// World point to pixel position in a `width` x `height` image (y down), the view centred.
    pub fn to_pixels(&self, p: [f32; 2], width: u32, height: u32) -> [f32; 2] {
        let [x0, y0, x1, y1] = self.view;
        let s = self.scale(width, height);
        let (ox, oy) = ((width as f32 - s * (x1 - x0)) / 2.0, (height as f32 - s * (y1 - y0)) / 2.0);
        [ox + (p[0] - x0) * s, oy + (y1 - p[1]) * s]
    }
}

/// The view of a scene drawn in Gymnasium's pygame screen coordinates (`w` x `h` pixels,
/// y up after its final flip): pygame puts integer coordinates at pixel centres, so the view
/// is shifted by half a pixel and a 1 px line at `y = 100` lands on one pixel row, as there.
pub fn pygame_view(w: f32, h: f32) -> [f32; 4] {
    [-0.5, -0.5, w - 0.5, h - 0.5]
}

/// The corners of the rectangle `[l, r] x [b, t]` of a local frame, rotated by `angle`
/// (radians, counter-clockwise) about the frame's origin and moved to `origin`.
pub fn rotated_rect(l: f32, r: f32, b: f32, t: f32, angle: f32, origin: [f32; 2]) -> Vec<[f32; 2]> {
    let (s, c) = angle.sin_cos();
    [[l, b], [l, t], [r, t], [r, b]]
        .iter()
        .map(|[x, y]| [origin[0] + x * c - y * s, origin[1] + x * s + y * c])
        .collect()
}
