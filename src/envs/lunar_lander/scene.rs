//! LunarLander as Gymnasium draws it: the black sky above the terrain, the hull and legs in
//! their colours, flames where the engines fired, the helipad's flags.

use super::world::{chunk_x, hull_polygon};
use super::*;

impl LunarLander {
    /// The scene as Gymnasium draws it: sky over the terrain, the lander, its flames, the flags.
    pub(super) fn draw(&self) -> Scene {
        let mut sc = Scene::new(pygame_view(VIEWPORT_W, VIEWPORT_H), Rgba::WHITE);
        let px = |x: f32, y: f32| [x * SCALE, y * SCALE];
        // each chunk's sky reaches half a pixel into its neighbours: no seams between them
        let seam = 0.5 / SCALE;
        for i in 0..CHUNKS - 1 {
            let (x1, x2) = (chunk_x(i) - seam, chunk_x(i + 1) + seam);
            sc.push(Shape::Polygon {
                points: vec![px(x1, self.smooth_y[i]), px(x2, self.smooth_y[i + 1]), px(x2, H), px(x1, H)],
                fill: Rgba::BLACK,
            });
        }
        let Some(world) = &self.world else { return sc };
        let body_poly = |h: RigidBodyHandle, local: &[Vector]| -> Vec<[f32; 2]> {
            let b = &world.w.bodies[h];
            let (t, a) = (b.translation(), b.rotation().angle());
            let (s, c) = a.sin_cos();
            local.iter().map(|v| px(t.x + v.x * c - v.y * s, t.y + v.x * s + v.y * c)).collect()
        };
        let fill = Rgba::rgb(128, 102, 230);
        let outline = Rgba::rgb(77, 77, 128);
        // flames where the engines fired, below the hull
        let b = &world.w.bodies[world.lander];
        let (t, a) = (b.translation(), b.rotation().angle());
        let (s, c) = a.sin_cos();
        // (x, y) in Box2D's hull frame, whose origin lies HULL_COM below the body's
        let local = |x: f32, y: f32| {
            let (x, y) = (x - HULL_COM[0], y - HULL_COM[1]);
            px(t.x + x * c - y * s, t.y + x * s + y * c)
        };
        if self.last_main > 0.0 {
            let len = (10.0 + 12.0 * self.last_main as f32) / SCALE;
            sc.push(Shape::Polygon {
                points: vec![
                    local(-6.0 / SCALE, -10.0 / SCALE),
                    local(6.0 / SCALE, -10.0 / SCALE),
                    local(0.0, -10.0 / SCALE - len),
                ],
                fill: Rgba::rgb(255, 140, 40),
            });
        }
        if self.last_side > 0.0 {
            let d = -self.last_dir as f32;
            let len = (6.0 + 6.0 * self.last_side as f32) / SCALE;
            let (x, y) = (d * 17.0 / SCALE, SIDE_ENGINE_HEIGHT as f32 / SCALE - 6.0 / SCALE);
            sc.push(Shape::Polygon {
                points: vec![local(x, y + 3.0 / SCALE), local(x, y - 3.0 / SCALE), local(x + d * len, y)],
                fill: Rgba::rgb(255, 140, 40),
            });
        }
        let hull = hull_polygon();
        let (lw, lh) = (LEG_W / SCALE, LEG_H / SCALE);
        let leg: Vec<Vector> =
            vec![Vector::new(-lw, -lh), Vector::new(lw, -lh), Vector::new(lw, lh), Vector::new(-lw, lh)];
        for (h, shape) in [(world.lander, &hull), (world.legs[0], &leg), (world.legs[1], &leg)] {
            let pts = body_poly(h, shape);
            let mut ring = pts.clone();
            ring.push(pts[0]);
            sc.push(Shape::Polygon { points: pts, fill });
            sc.push(Shape::Line { points: ring, width: 1.0, color: outline });
        }
        for x in [chunk_x(CHUNKS / 2 - 1), chunk_x(CHUNKS / 2 + 1)] {
            let x = x * SCALE;
            let y1 = self.helipad_y * SCALE;
            let y2 = y1 + 50.0;
            sc.push(Shape::Line { points: vec![[x, y1], [x, y2]], width: 1.0, color: Rgba::WHITE });
            sc.push(Shape::Polygon {
                points: vec![[x, y2], [x, y2 - 10.0], [x + 25.0, y2 - 5.0]],
                fill: Rgba::rgb(204, 204, 0),
            });
        }
        sc
    }
}
