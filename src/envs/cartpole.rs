//! CartPole-v1, ported from Gymnasium 1.x `cartpole.py` (Barto, Sutton and Anderson's cart-pole):
//! a pole hinged on a cart that moves along a frictionless track, balanced by pushing the cart.
//!
//! - *Actions*: `Discrete(2)`: 0 pushes the cart left, 1 right, with a force of 10 N.
//! - *Observation*: `Box(4)` of cart position (±4.8), cart velocity (unbounded), pole angle
//!   (±0.418 rad, 24°) and pole angular velocity (unbounded); the bounds are twice the limits
//!   at which an episode ends.
//! - *Dynamics*: the classic equations of motion (cart 1 kg, pole 0.1 kg, half-length 0.5 m,
//!   g = 9.8), one explicit Euler step of 0.02 s, in Gymnasium's operation order so that every
//!   trajectory agrees with Gymnasium's to the last bit (tests/gym_parity.rs).
//! - *Reward*: +1 for every step, the terminating one included.
//! - *Start*: every state entry uniform in [-0.05, 0.05] (numpy's generator, seeded as
//!   Gymnasium seeds it).
//! - *End*: terminated when the pole leans past ±12° or the cart leaves ±2.4 m; truncated
//!   after 500 steps. Solved at an average return of 475.
//! - *Arguments*: none. Gymnasium's `sutton_barto_reward` (0 a step, -1 at the end) is not
//!   taken, nor the Euler variant `kinematics_integrator = "semi-implicit"`.
//! - *Version*: v1 (Gymnasium's current): 500 steps and threshold 475 (v0: 200 and 195).
//! - *Drawing*: Gymnasium's 600 x 400 screen at 125 px a metre (the cart 50 x 30 px, the pole
//!   10 x 125 px), 50 frames a second.

use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, uniform, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::scene::{pygame_view, rotated_rect, Rgba, Scene, Shape};

/// Gymnasium's id.
const ID: &str = "CartPole-v1";

/// Gymnasium's colours.
const POLE_COLOR: Rgba = Rgba::rgb(202, 152, 101);
const AXLE_COLOR: Rgba = Rgba::rgb(129, 132, 203);

pub(crate) const GRAVITY: f64 = 9.8;
const MASS_CART: f64 = 1.0;
pub(crate) const MASS_POLE: f64 = 0.1;
pub(crate) const TOTAL_MASS: f64 = MASS_POLE + MASS_CART;
/// Half the pole's length.
pub(crate) const LENGTH: f64 = 0.5;
pub(crate) const POLE_MASS_LENGTH: f64 = MASS_POLE * LENGTH;
pub(crate) const FORCE_MAG: f64 = 10.0;
pub(crate) const TAU: f64 = 0.02;
/// 12 degrees, computed as Gymnasium does (12 * 2 * pi / 360).
pub(crate) const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
pub(crate) const X_THRESHOLD: f64 = 2.4;

/// CartPole state: x, x_dot, theta, theta_dot.
#[derive(Clone, Debug, Default)]
pub struct CartPole {
    s: [f64; 4],
}

impl CartPole {
    /// A cart-pole at rest in the upright position (call reset before use).
    pub fn new() -> Self {
        Self::default()
    }
}

impl Dynamics for CartPole {
    const STATE_LAYOUT: &'static str = "x, x_dot, theta, theta_dot";
    const STATE_DIM: usize = 4;
    const RENDER_FPS: u32 = 50;

    fn spec(&self) -> EnvSpec {
        let high = [(X_THRESHOLD * 2.0) as f32, f32::INFINITY, (THETA_THRESHOLD * 2.0) as f32, f32::INFINITY];
        EnvSpec {
            id: ID.into(),
            observation_space: BoxSpace::symmetric(&high),
            action_space: Space::Discrete(2),
            observation_names: names(&["cart_position", "cart_velocity", "pole_angle", "pole_angular_velocity"]),
            max_episode_steps: Some(500),
            reward_threshold: Some(475.0),
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        for v in &mut self.s {
            *v = uniform(rng, -0.05, 0.05);
        }
    }

    #[inline]
    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let [x, x_dot, theta, theta_dot] = self.s;
        let force = if matches!(action, Action::Discrete(1)) { FORCE_MAG } else { -FORCE_MAG };
        let (sintheta, costheta) = theta.sin_cos();
        // Operation order as in Gymnasium, so that results agree to the last bit.
        let temp = (force + POLE_MASS_LENGTH * (theta_dot * theta_dot) * sintheta) / TOTAL_MASS;
        let thetaacc = (GRAVITY * sintheta - costheta * temp)
            / (LENGTH * (4.0 / 3.0 - MASS_POLE * (costheta * costheta) / TOTAL_MASS));
        let xacc = temp - POLE_MASS_LENGTH * thetaacc * costheta / TOTAL_MASS;
        let x = x + TAU * x_dot;
        let x_dot = x_dot + TAU * xacc;
        let theta = theta + TAU * theta_dot;
        let theta_dot = theta_dot + TAU * thetaacc;
        self.s = [x, x_dot, theta, theta_dot];
        let terminated = x < -X_THRESHOLD || x > X_THRESHOLD || theta < -THETA_THRESHOLD || theta > THETA_THRESHOLD;
        (1.0, terminated)
    }

    #[inline]
    fn observe(&self, obs: &mut [f32]) {
        for (o, s) in obs.iter_mut().zip(&self.s) {
            *o = *s as f32;
        }
    }

    fn state(&self) -> Vec<f64> {
        self.s.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.s.copy_from_slice(state);
    }

    fn scene(&self) -> Scene {
        // Gymnasium's render(): a 600 x 400 screen, y up, 125 px per metre
        let (w, h) = (600.0f32, 400.0f32);
        let scale = w / (2.0 * X_THRESHOLD as f32);
        let (pole_w, pole_len) = (10.0, scale * (2.0 * LENGTH as f32));
        let (cart_w, cart_h) = (50.0, 30.0);
        let cart_x = self.s[0] as f32 * scale + w / 2.0;
        let cart_y = 100.0;
        let mut sc = Scene::new(pygame_view(w, h), Rgba::WHITE);
        sc.push(Shape::Line { points: vec![[0.0, cart_y], [w, cart_y]], width: 1.0, color: Rgba::BLACK });
        sc.push(Shape::Polygon {
            points: rotated_rect(-cart_w / 2.0, cart_w / 2.0, -cart_h / 2.0, cart_h / 2.0, 0.0, [cart_x, cart_y]),
            fill: Rgba::BLACK,
        });
        let axle = [cart_x, cart_y + cart_h / 4.0];
        sc.push(Shape::Polygon {
            points: rotated_rect(
                -pole_w / 2.0,
                pole_w / 2.0,
                -pole_w / 2.0,
                pole_len - pole_w / 2.0,
                -self.s[2] as f32,
                axle,
            ),
            fill: POLE_COLOR,
        });
        sc.push(Shape::Circle { center: axle, radius: pole_w / 2.0, fill: AXLE_COLOR });
        sc
    }

    fn heuristic(&self, obs: &[f32], _out: &mut [f32]) -> Option<i64> {
        // push towards where the pole falls
        Some((obs[2] + 0.5 * obs[3] > 0.0) as i64)
    }
}

/// The registry's entry of CartPole-v1.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native(ID, "cartpole", include_str!("../../assets/cartpole.toml"), || boxed(CartPole::new()))
        .with_box_dynamics(|| Box::new(super::box_dynamics::cartpole::CartPoleBox));
