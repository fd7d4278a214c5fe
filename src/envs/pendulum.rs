//! Pendulum-v1, ported from Gymnasium 1.x `pendulum.py`: an inverted pendulum swung up from any
//! angle and held upright by a torque at its pivot.
//!
//! - *Actions*: `Box(1)` in [-2, 2]: the torque at the pivot (clipped to the box).
//! - *Observation*: `Box(3)`: cos θ, sin θ (θ = 0 upright) and the angular velocity in ±8 rad/s.
//! - *Dynamics*: θ'' = 3g/(2l) sin θ + 3/(m l²) u (g = 10, m = 1 kg, l = 1 m), one
//!   semi-implicit Euler step of 0.05 s: the velocity first (clipped to ±8), then the angle
//!   with the new velocity. Bit-exact with Gymnasium (the float32 terms below).
//! - *Reward*: -(θ² + 0.1 θ'² + 0.001 u²), θ normalized into [-π, π): 0 at best, about -16.3
//!   at worst.
//! - *Start*: θ uniform in [-π, π], θ' uniform in [-1, 1].
//! - *End*: never terminated; truncated after 200 steps. No reward threshold.
//! - *Arguments*: none (Gymnasium's `g` is not taken: always 10).
//! - *Version*: v1, Gymnasium's current.
//! - *Drawing*: Gymnasium's 500 x 500 screen (the rod, the axle), 30 frames a second.
//!
//! The torque is a numpy float32 in Gymnasium, so the terms that touch it are float32
//! arithmetic (numpy 2 promotion); they are computed in f32 here for bit-exact parity.

use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, np_square_f32, py_square, uniform, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::scene::{pygame_view, rotated_rect, Rgba, Scene, Shape};

const ROD_COLOR: Rgba = Rgba::rgb(204, 77, 77);
use std::f64::consts::PI;

/// Gymnasium's id.
const ID: &str = "Pendulum-v1";

pub(crate) const MAX_SPEED: f64 = 8.0;
pub(crate) const MAX_TORQUE: f32 = 2.0;
pub(crate) const DT: f64 = 0.05;
pub(crate) const G: f64 = 10.0;
const M: f64 = 1.0;
pub(crate) const L: f64 = 1.0;

/// Pendulum state: theta, theta_dot.
#[derive(Clone, Debug, Default)]
pub struct Pendulum {
    s: [f64; 2],
}

impl Pendulum {
    /// A pendulum hanging still (call reset before use).
    pub fn new() -> Self {
        Self::default()
    }
}

/// Angle wrapped into [-pi, pi), as Python's float modulo does it.
fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Dynamics for Pendulum {
    const STATE_LAYOUT: &'static str = "theta, theta_dot";
    const STATE_DIM: usize = 2;
    const RENDER_FPS: u32 = 30;

    fn spec(&self) -> EnvSpec {
        EnvSpec {
            id: ID.into(),
            observation_space: BoxSpace::symmetric(&[1.0, 1.0, MAX_SPEED as f32]),
            action_space: Space::Box(BoxSpace::new(vec![-MAX_TORQUE], vec![MAX_TORQUE])),
            observation_names: names(&["cos_theta", "sin_theta", "theta_dot"]),
            max_episode_steps: Some(200),
            reward_threshold: None,
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        self.s = [uniform(rng, -PI, PI), uniform(rng, -1.0, 1.0)];
    }

    #[inline]
    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let u = match action {
            Action::Continuous(v) => v[0].clamp(-MAX_TORQUE, MAX_TORQUE),
            Action::Discrete(_) => unreachable!("validated by TimeLimited"),
        };
        let [th, thdot] = self.s;
        let an = angle_normalize(th);
        let torque_cost = (0.001f32 * np_square_f32(u)) as f64;
        let costs = py_square(an) + 0.1 * py_square(thdot) + torque_cost;
        let torque_acc = (3.0 / (M * L * L)) as f32 * u;
        let newthdot = thdot + (3.0 * G / (2.0 * L) * th.sin() + torque_acc as f64) * DT;
        let newthdot = newthdot.clamp(-MAX_SPEED, MAX_SPEED);
        let newth = th + newthdot * DT;
        self.s = [newth, newthdot];
        (-costs, false)
    }

    #[inline]
    fn observe(&self, obs: &mut [f32]) {
        let (s, c) = self.s[0].sin_cos();
        obs[0] = c as f32;
        obs[1] = s as f32;
        obs[2] = self.s[1] as f32;
    }

    fn state(&self) -> Vec<f64> {
        self.s.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.s.copy_from_slice(state);
    }

    fn scene(&self) -> Scene {
        // Gymnasium's render(): 500 x 500, the axle in the middle, y up
        let size = 500.0f32;
        let scale = size / 4.4;
        let c = [size / 2.0, size / 2.0];
        let (len, width) = (1.0 * scale, 0.2 * scale);
        let angle = self.s[0] as f32 + std::f32::consts::FRAC_PI_2;
        let mut sc = Scene::new(pygame_view(size, size), Rgba::WHITE);
        sc.push(Shape::Polygon {
            points: rotated_rect(0.0, len, -width / 2.0, width / 2.0, angle, c),
            fill: ROD_COLOR,
        });
        sc.push(Shape::Circle { center: c, radius: width / 2.0, fill: ROD_COLOR });
        let end = [c[0] + len * angle.cos(), c[1] + len * angle.sin()];
        sc.push(Shape::Circle { center: end, radius: width / 2.0, fill: ROD_COLOR });
        sc.push(Shape::Circle { center: c, radius: 0.05 * scale, fill: Rgba::BLACK });
        sc
    }

    fn heuristic(&self, obs: &[f32], out: &mut [f32]) -> Option<i64> {
        // damp and lift
        let theta = obs[1].atan2(obs[0]);
        out[0] = (-(8.0 * theta + 2.0 * obs[2])).clamp(-2.0, 2.0);
        None
    }
}

/// The registry's entry of Pendulum-v1.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native(ID, "pendulum", include_str!("../../assets/pendulum.toml"), || boxed(Pendulum::new()))
        .with_box_dynamics(|| Box::new(super::box_dynamics::pendulum::PendulumBox));
