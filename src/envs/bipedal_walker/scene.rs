//! BipedalWalker as Gymnasium draws it: the view scrolled to follow the hull, the sky, clouds
//! at half the scroll, the grass and its edges, hardcore's obstacles, one lidar ray per frame,
//! the legs and the hull in their colours, the start flag.

use super::terrain::terrain_x;
use super::world::{hull_polygon, LEG_SIDES};
use super::*;
use crate::scene::{pygame_view, Rgba, Scene, Shape};
use rapier2d::prelude::*;

impl BipedalWalker {
    /// The scene as Gymnasium's `render` draws it.
    pub(super) fn draw(&self) -> Scene {
        let s = SCALE as f32;
        let (w, h) = (VIEWPORT_W as f32, VIEWPORT_H as f32);
        let hull_x = self.world.as_ref().map_or(0.0, |wd| wd.hull_origin()[0]);
        let scroll = hull_x - w / s / 5.0;
        let [x0, y0, x1, y1] = pygame_view(w, h);
        let mut sc = Scene::new([x0 + scroll * s, y0, x1 + scroll * s, y1], Rgba::rgb(215, 215, 255));
        let px = |p: [f32; 2]| [p[0] * s, p[1] * s];
        for (poly, cx1, cx2) in &self.terrain.clouds {
            if *cx2 < scroll / 2.0 || *cx1 > scroll / 2.0 + w / s {
                continue;
            }
            let points = poly.iter().map(|p| [p[0] * s + scroll * s / 2.0, p[1] * s]).collect();
            sc.push(Shape::Polygon { points, fill: Rgba::WHITE });
        }
        for i in 0..TERRAIN_LENGTH - 1 {
            let (xa, xb) = (terrain_x(i), terrain_x(i + 1));
            if xb < scroll || xa > scroll + w / s {
                continue;
            }
            let (ya, yb) = (self.terrain.y[i], self.terrain.y[i + 1]);
            // half a pixel into the next strip: no seams between them
            let seam = 0.5 / s;
            let points = vec![px([xa, ya]), px([xb + seam, yb]), px([xb + seam, 0.0]), px([xa, 0.0])];
            sc.push(Shape::Polygon { points, fill: Rgba::rgb(102, 153, 76) });
        }
        self.draw_lidar(&mut sc);
        // Gymnasium's drawlist: the terrain bodies (edges, then the boxes), the legs, the hull
        for i in (0..TERRAIN_LENGTH - 1).rev() {
            let color = Rgba::rgb(76, if i % 2 == 0 { 255 } else { 204 }, 76);
            let points = vec![px([terrain_x(i), self.terrain.y[i]]), px([terrain_x(i + 1), self.terrain.y[i + 1]])];
            sc.push(Shape::Line { points, width: 1.0, color });
        }
        for corners in self.terrain.boxes.iter().rev() {
            let points: Vec<[f32; 2]> = corners.iter().map(|p| px(*p)).collect();
            outlined(&mut sc, points, Rgba::WHITE, Rgba::rgb(153, 153, 153));
        }
        if let Some(world) = &self.world {
            let body_poly = |handle: RigidBodyHandle, local: &[Vector]| -> Vec<[f32; 2]> {
                let b = &world.w.bodies[handle];
                let (t, (sn, c)) = (b.translation(), b.rotation().angle().sin_cos());
                local.iter().map(|v| px([t.x + v.x * c - v.y * sn, t.y + v.x * sn + v.y * c])).collect()
            };
            let rect = |half_w: f32| {
                let hh = LEG_H / 2.0;
                vec![
                    Vector::new(-half_w, -hh),
                    Vector::new(half_w, -hh),
                    Vector::new(half_w, hh),
                    Vector::new(-half_w, hh),
                ]
            };
            let (upper, lower) = (rect(LEG_W / 2.0), rect(0.8 * LEG_W / 2.0));
            for (k, leg) in world.legs.iter().enumerate() {
                let i = LEG_SIDES[k / 2] as i32;
                let shade = |c: i32| (c - i * 25) as u8;
                let fill = Rgba::rgb(shade(153), shade(76), shade(127));
                let outline = Rgba::rgb(shade(102), shade(51), shade(76));
                let shape = if k % 2 == 0 { &upper } else { &lower };
                outlined(&mut sc, body_poly(*leg, shape), fill, outline);
            }
            outlined(&mut sc, body_poly(world.hull, &hull_polygon()), Rgba::rgb(127, 51, 229), Rgba::rgb(76, 76, 127));
        }
        let flag_y1 = TERRAIN_HEIGHT as f32 * s;
        let flag_y2 = flag_y1 + 50.0;
        let x = TERRAIN_STEP as f32 * 3.0 * s;
        sc.push(Shape::Line { points: vec![[x, flag_y1], [x, flag_y2]], width: 1.0, color: Rgba::BLACK });
        let flag = vec![[x, flag_y2], [x, flag_y2 - 10.0], [x + 25.0, flag_y2 - 5.0]];
        outlined(&mut sc, flag, Rgba::rgb(230, 51, 0), Rgba::BLACK);
        sc
    }

    /// Gymnasium's renderer shows one lidar ray a frame: rays 0..9, then 9..0, then none for
    /// 80 frames; each from the hull to its nearest terrain hit.
    fn draw_lidar(&self, sc: &mut Scene) {
        let Some(world) = &self.world else { return };
        let i = (self.frames % 100) as usize;
        if i >= 2 * LIDAR_RAYS {
            return;
        }
        let ray = if i < LIDAR_RAYS { i } else { 2 * LIDAR_RAYS - 1 - i };
        let (from, to, f) = (world.hull_origin(), self.lidar_end[ray], self.lidar_fraction[ray]);
        let hit = [from[0] + f * (to[0] - from[0]), from[1] + f * (to[1] - from[1])];
        let s = SCALE as f32;
        let points = vec![[from[0] * s, from[1] * s], [hit[0] * s, hit[1] * s]];
        sc.push(Shape::Line { points, width: 1.0, color: Rgba::rgb(255, 0, 0) });
    }
}

/// A filled polygon with a 1 px outline, as Gymnasium draws bodies.
fn outlined(sc: &mut Scene, points: Vec<[f32; 2]>, fill: Rgba, outline: Rgba) {
    let mut ring = points.clone();
    ring.push(points[0]);
    sc.push(Shape::Polygon { points, fill });
    sc.push(Shape::Line { points: ring, width: 1.0, color: outline });
}
