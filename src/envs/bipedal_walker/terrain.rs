//! BipedalWalker's terrain, generated from the episode's generator in Gymnasium's order of
//! draws (`_generate_terrain`, then `_generate_clouds`): grass whose height random-walks back
//! to `TERRAIN_HEIGHT`, and in hardcore stumps, pits and stairs as solid boxes.

use super::{SCALE, TERRAIN_GRASS, TERRAIN_HEIGHT, TERRAIN_LENGTH, TERRAIN_STARTPAD, TERRAIN_STEP, VIEWPORT_H};
use crate::envs::NpRandom;

/// What the generator is laying down.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stretch {
    Grass,
    Stump,
    Stairs,
    Pit,
}

impl Stretch {
    /// Gymnasium's `GRASS, STUMP, STAIRS, PIT` numbering.
    fn from_index(i: i64) -> Self {
        match i {
            1 => Stretch::Stump,
            2 => Stretch::Stairs,
            3 => Stretch::Pit,
            _ => Stretch::Grass,
        }
    }
}

/// One episode's terrain: the surface polyline and the solid boxes (hardcore's obstacles).
#[derive(Clone, Debug)]
pub struct Terrain {
    /// The surface heights at `x = i * TERRAIN_STEP`, `i < TERRAIN_LENGTH` (m, as Box2D stores them).
    pub y: Vec<f32>,
    /// Stumps, pit walls and stair steps: boxes (m, corners in Gymnasium's order).
    pub boxes: Vec<[[f32; 2]; 4]>,
    /// The clouds the renderer draws (five points each, and their x extent).
    pub clouds: Vec<([[f32; 2]; 5], f32, f32)>,
}

/// The x of the surface's point `i`.
pub fn terrain_x(i: usize) -> f32 {
    (i as f64 * TERRAIN_STEP) as f32
}

/// The box `[left, right] x [bottom, top]` as Gymnasium lists its corners, in f32.
fn quad(left: f64, right: f64, top: f64, bottom: f64) -> [[f32; 2]; 4] {
    let (l, r, t, b) = (left as f32, right as f32, top as f32, bottom as f32);
    [[l, t], [r, t], [r, b], [l, b]]
}

impl Terrain {
    /// Gymnasium's `_generate_terrain(hardcore)` and `_generate_clouds()` from `rng`.
    pub fn generate(rng: &mut NpRandom, hardcore: bool) -> Terrain {
        let step = TERRAIN_STEP;
        let mut state = Stretch::Grass;
        let mut velocity = 0.0f64;
        let mut y = TERRAIN_HEIGHT;
        let mut counter = TERRAIN_STARTPAD as i64;
        let mut oneshot = false;
        let (mut stair_steps, mut stair_width, mut stair_height) = (0i64, 0i64, 0i64);
        let mut original_y = 0.0f64;
        let mut ys = Vec::with_capacity(TERRAIN_LENGTH);
        let mut boxes = Vec::new();
        for i in 0..TERRAIN_LENGTH {
            let x = i as f64 * step;
            match (state, oneshot) {
                (Stretch::Grass, false) => {
                    velocity = 0.8 * velocity + 0.01 * sign(TERRAIN_HEIGHT - y);
                    if i > TERRAIN_STARTPAD {
                        velocity += rng.uniform(-1.0, 1.0) / SCALE;
                    }
                    y += velocity;
                }
                (Stretch::Pit, true) => {
                    counter = rng.integers(3, 5);
                    let bottom = y - 4.0 * step;
                    let shift = step * counter as f64;
                    boxes.push(quad(x, x + step, y, bottom));
                    boxes.push(quad(x + shift, (x + step) + shift, y, bottom));
                    counter += 2;
                    original_y = y;
                }
                (Stretch::Pit, false) => {
                    y = original_y;
                    if counter > 1 {
                        y -= 4.0 * step;
                    }
                }
                (Stretch::Stump, true) => {
                    counter = rng.integers(1, 3);
                    let w = counter as f64 * step;
                    boxes.push(quad(x, x + w, y + w, y));
                }
                (Stretch::Stairs, true) => {
                    stair_height = if rng.random() > 0.5 { 1 } else { -1 };
                    stair_width = rng.integers(4, 5);
                    stair_steps = rng.integers(3, 5);
                    original_y = y;
                    for s in 0..stair_steps {
                        let left = x + (s * stair_width) as f64 * step;
                        let right = x + ((1 + s) * stair_width) as f64 * step;
                        let top = y + (s * stair_height) as f64 * step;
                        let bottom = y + (-1 + s * stair_height) as f64 * step;
                        boxes.push(quad(left, right, top, bottom));
                    }
                    counter = stair_steps * stair_width;
                }
                (Stretch::Stairs, false) => {
                    let s = (stair_steps * stair_width - counter - stair_height) as f64;
                    let n = s / stair_width as f64;
                    y = original_y + (n * stair_height as f64) * step;
                }
                (Stretch::Grass, true) | (Stretch::Stump, false) => {}
            }
            oneshot = false;
            ys.push(y as f32);
            counter -= 1;
            if counter == 0 {
                counter = rng.integers((TERRAIN_GRASS / 2) as i64, TERRAIN_GRASS as i64);
                state = if state == Stretch::Grass && hardcore {
                    Stretch::from_index(rng.integers(1, 4))
                } else {
                    Stretch::Grass
                };
                oneshot = true;
            }
        }
        let clouds = generate_clouds(rng);
        Terrain { y: ys, boxes, clouds }
    }
}

/// numpy's `np.sign` of a float.
pub(super) fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Gymnasium's `_generate_clouds()`: `TERRAIN_LENGTH / 20` clouds of five points.
fn generate_clouds(rng: &mut NpRandom) -> Vec<([[f32; 2]; 5], f32, f32)> {
    let step = TERRAIN_STEP;
    (0..TERRAIN_LENGTH / 20)
        .map(|_| {
            let x = rng.uniform(0.0, TERRAIN_LENGTH as f64) * step;
            let y = (VIEWPORT_H / SCALE) * 3.0 / 4.0;
            let poly: [[f32; 2]; 5] = std::array::from_fn(|a| {
                // Gymnasium's `_generate_clouds` writes 3.14, not pi: kept, so the clouds match
                #[allow(clippy::approx_constant)]
                let angle = 3.14 * 2.0 * a as f64 / 5.0;
                let px = x + 15.0 * step * angle.sin() + rng.uniform(0.0, 5.0 * step);
                let py = y + 5.0 * step * angle.cos() + rng.uniform(0.0, 5.0 * step);
                [px as f32, py as f32]
            });
            let x1 = poly.iter().map(|p| p[0]).fold(f32::INFINITY, f32::min);
            let x2 = poly.iter().map(|p| p[0]).fold(f32::NEG_INFINITY, f32::max);
            (poly, x1, x2)
        })
        .collect()
}
