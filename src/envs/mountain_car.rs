//! MountainCar-v0, ported from Gymnasium 1.x `mountain_car.py` (Moore's mountain car): a car in
//! a valley, too weak to drive up the right hill directly, that must rock back and forth.
//!
//! - *Actions*: `Discrete(3)`: 0 accelerates left, 1 does nothing, 2 accelerates right.
//! - *Observation*: `Box(2)`: position in [-1.2, 0.6] and velocity in [-0.07, 0.07].
//! - *Dynamics*: velocity += (action - 1) · 0.001 - cos(3 · position) · 0.0025, clipped to
//!   ±0.07; position += velocity, clipped to [-1.2, 0.6], where a car at the left wall stops
//!   (velocity 0 when it hits -1.2 moving left). Bit-exact with Gymnasium (tests/gym_parity.rs).
//! - *Reward*: -1 for every step.
//! - *Start*: position uniform in [-0.6, -0.4], velocity 0.
//! - *End*: terminated when position >= 0.5 (the flag) with velocity >= 0; truncated after 200
//!   steps. Solved at an average return of -110.
//! - *Arguments*: none (Gymnasium's `goal_velocity` is not taken: always 0).
//! - *Version*: v0, Gymnasium's current.
//! - *Drawing*: Gymnasium's 600 x 400 screen (the hill's curve, the car with its wheels, the
//!   flag), 30 frames a second.

use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, uniform, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::scene::{pygame_view, rotated_rect, Rgba, Scene, Shape};

/// Gymnasium's id.
const ID: &str = "MountainCar-v0";

pub(crate) const MIN_POSITION: f64 = -1.2;
pub(crate) const MAX_POSITION: f64 = 0.6;
pub(crate) const MAX_SPEED: f64 = 0.07;
pub(crate) const GOAL_POSITION: f64 = 0.5;
const GOAL_VELOCITY: f64 = 0.0;
pub(crate) const FORCE: f64 = 0.001;
pub(crate) const GRAVITY: f64 = 0.0025;

/// MountainCar state: position, velocity.
#[derive(Clone, Debug, Default)]
pub struct MountainCar {
    s: [f64; 2],
}

impl MountainCar {
    /// A car at the origin (call reset before use).
    pub fn new() -> Self {
        Self::default()
    }
}

impl Dynamics for MountainCar {
    const STATE_LAYOUT: &'static str = "position, velocity";
    const STATE_DIM: usize = 2;
    const RENDER_FPS: u32 = 30;

    fn spec(&self) -> EnvSpec {
        EnvSpec {
            id: ID.into(),
            observation_space: BoxSpace::new(
                vec![MIN_POSITION as f32, -MAX_SPEED as f32],
                vec![MAX_POSITION as f32, MAX_SPEED as f32],
            ),
            action_space: Space::Discrete(3),
            observation_names: names(&["position", "velocity"]),
            max_episode_steps: Some(200),
            reward_threshold: Some(-110.0),
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        self.s = [uniform(rng, -0.6, -0.4), 0.0];
    }

    #[inline]
    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let a = match action {
            Action::Discrete(a) => a as f64,
            Action::Continuous(_) => unreachable!("validated by TimeLimited"),
        };
        let [mut position, mut velocity] = self.s;
        velocity += (a - 1.0) * FORCE + (3.0 * position).cos() * -GRAVITY;
        velocity = velocity.clamp(-MAX_SPEED, MAX_SPEED);
        position += velocity;
        position = position.clamp(MIN_POSITION, MAX_POSITION);
        if position == MIN_POSITION && velocity < 0.0 {
            velocity = 0.0;
        }
        self.s = [position, velocity];
        (-1.0, position >= GOAL_POSITION && velocity >= GOAL_VELOCITY)
    }

    #[inline]
    fn observe(&self, obs: &mut [f32]) {
        obs[0] = self.s[0] as f32;
        obs[1] = self.s[1] as f32;
    }

    fn state(&self) -> Vec<f64> {
        self.s.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.s.copy_from_slice(state);
    }

    fn scene(&self) -> Scene {
        scene_at(self.s[0])
    }

    fn heuristic(&self, obs: &[f32], _out: &mut [f32]) -> Option<i64> {
        // push along the velocity
        Some(if obs[1] < 0.0 { 0 } else { 2 })
    }
}

/// Gymnasium's picture of a mountain car at `position` (shared with the continuous variant):
/// 600 x 400, the hill `sin(3x) * 0.45 + 0.55`, the car tilted with the slope, the goal flag.
pub(crate) fn scene_at(position: f64) -> Scene {
    let (w, h) = (600.0f32, 400.0f32);
    let min = MIN_POSITION as f32;
    let scale = w / (MAX_POSITION - MIN_POSITION) as f32;
    let height = |x: f32| (3.0 * x).sin() * 0.45 + 0.55;
    let mut sc = Scene::new(pygame_view(w, h), Rgba::WHITE);
    let hill: Vec<[f32; 2]> = (0..100)
        .map(|i| {
            let x = min + (MAX_POSITION as f32 - min) * i as f32 / 99.0;
            [(x - min) * scale, height(x) * scale]
        })
        .collect();
    sc.push(Shape::Line { points: hill, width: 1.0, color: Rgba::BLACK });
    let pos = position as f32;
    let (car_w, car_h, clearance) = (40.0, 20.0, 10.0);
    let angle = (3.0 * pos).cos();
    let origin = [(pos - min) * scale, clearance + height(pos) * scale];
    sc.push(Shape::Polygon {
        points: rotated_rect(-car_w / 2.0, car_w / 2.0, 0.0, car_h, angle, origin),
        fill: Rgba::BLACK,
    });
    for dx in [car_w / 4.0, -car_w / 4.0] {
        let (s, c) = angle.sin_cos();
        let center = [origin[0] + dx * c, origin[1] + dx * s];
        sc.push(Shape::Circle { center, radius: car_h / 2.5, fill: Rgba::rgb(128, 128, 128) });
    }
    let flag_x = (GOAL_POSITION as f32 - min) * scale;
    let flag_y1 = height(GOAL_POSITION as f32) * scale;
    let flag_y2 = flag_y1 + 50.0;
    sc.push(Shape::Line { points: vec![[flag_x, flag_y1], [flag_x, flag_y2]], width: 1.0, color: Rgba::BLACK });
    sc.push(Shape::Polygon {
        points: vec![[flag_x, flag_y2], [flag_x, flag_y2 - 10.0], [flag_x + 25.0, flag_y2 - 5.0]],
        fill: Rgba::rgb(204, 204, 0),
    });
    sc
}

/// The registry's entry of MountainCar-v0.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native(ID, "mountaincar", include_str!("../../assets/mountaincar.toml"), || boxed(MountainCar::new()))
        .with_box_dynamics(|| Box::new(super::box_dynamics::mountain_car::MountainCarBox));
