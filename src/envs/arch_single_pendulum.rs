//! ARCH-COMP's single inverted pendulum (AINNCS category, 2020 onwards), as a small env so that
//! `magnets reach` can run the published benchmark: a ball of mass m = 0.5 on a massless rod of
//! length L = 0.5, actuated by a torque T, with no friction (c = 0) and g = 1:
//!
//! ```text
//! θ'' = g / L · sin θ + (T − c θ') / (m L²)        θ from the upward vertical
//! ```
//!
//! The controller holds its torque for the control period of 0.05 s (zero-order hold); the
//! benchmark runs 20 periods from θ ∈ [1, 1.2], θ' ∈ [0, 0.2] and asks that θ ∈ [0, 1] at every
//! time in [0.5 s, 1 s] (control steps 10 to 20). `reset` draws the initial state uniformly from
//! that set.
//!
//! What differs from the benchmark, and why:
//! - the flow over a period is integrated by classic RK4 in 20 substeps (h = 0.0025 s); its error
//!   against a reference integration at a relative tolerance of 1e-12 (the fixture
//!   `tests/fixtures/arch_single_pendulum.json`) is below 1e-9 over the 20 periods;
//! - the controller reads the state as f32 (every policy here reads f32 observations);
//! - the benchmark defines no reward: this env's, −(θ² + 0.1 θ'²) per step, is Pendulum-v1's
//!   shape, so the env can be trained on too; the episode never terminates and ends after 20 steps;
//! - the torque is clipped to [−10, 10], far outside what the benchmark's controller outputs
//!   (its exact range over θ ∈ [−1, 2], θ' ∈ [−3, 3] is [−2.57, 1.77]).

use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, uniform, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::scene::{pygame_view, rotated_rect, Rgba, Scene, Shape};

/// This project's id for the benchmark.
const ID: &str = "ArchSinglePendulum-v0";

/// The benchmark's constants.
pub const MASS: f64 = 0.5;
pub const LENGTH: f64 = 0.5;
pub const FRICTION: f64 = 0.0;
pub const GRAVITY: f64 = 1.0;
/// The control period, seconds.
pub const PERIOD: f64 = 0.05;
/// RK4 substeps per control period.
pub const SUBSTEPS: usize = 20;
/// The torque's clip.
pub const MAX_TORQUE: f64 = 10.0;
/// Control periods per episode (the benchmark's horizon of 1 s).
pub const HORIZON: usize = 20;
/// The benchmark's initial set: θ, then θ'.
pub const INIT_LOW: [f64; 2] = [1.0, 0.0];
pub const INIT_HIGH: [f64; 2] = [1.2, 0.2];

const ROD_COLOR: Rgba = Rgba::rgb(77, 110, 204);

/// The state's time derivative under torque `torque`.
#[inline]
pub fn derivative(s: [f64; 2], torque: f64) -> [f64; 2] {
    [s[1], GRAVITY / LENGTH * s[0].sin() + (torque - FRICTION * s[1]) / (MASS * LENGTH * LENGTH)]
}

/// One control period under a held torque: RK4 in `SUBSTEPS` steps.
pub fn flow(mut s: [f64; 2], torque: f64) -> [f64; 2] {
    let h = PERIOD / SUBSTEPS as f64;
    let along = |s: [f64; 2], k: [f64; 2], c: f64| [s[0] + c * k[0], s[1] + c * k[1]];
    for _ in 0..SUBSTEPS {
        let k1 = derivative(s, torque);
        let k2 = derivative(along(s, k1, h / 2.0), torque);
        let k3 = derivative(along(s, k2, h / 2.0), torque);
        let k4 = derivative(along(s, k3, h), torque);
        for d in 0..2 {
            s[d] += h / 6.0 * (k1[d] + 2.0 * k2[d] + 2.0 * k3[d] + k4[d]);
        }
    }
    s
}

/// The single pendulum's state: θ (rad, from upright), θ' (rad/s).
#[derive(Clone, Debug, Default)]
pub struct ArchSinglePendulum {
    s: [f64; 2],
}

impl ArchSinglePendulum {
    /// A pendulum upright and still (call reset before use).
    pub fn new() -> Self {
        Self::default()
    }
}

impl Dynamics for ArchSinglePendulum {
    const STATE_LAYOUT: &'static str = "theta, theta_dot";
    const STATE_DIM: usize = 2;
    const RENDER_FPS: u32 = 20;

    fn spec(&self) -> EnvSpec {
        EnvSpec {
            id: ID.into(),
            observation_space: BoxSpace::new(vec![f32::NEG_INFINITY; 2], vec![f32::INFINITY; 2]),
            action_space: Space::Box(BoxSpace::symmetric(&[MAX_TORQUE as f32])),
            observation_names: names(&["theta", "theta_dot"]),
            max_episode_steps: Some(HORIZON as u32),
            reward_threshold: None,
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        self.s = [uniform(rng, INIT_LOW[0], INIT_HIGH[0]), uniform(rng, INIT_LOW[1], INIT_HIGH[1])];
    }

    #[inline]
    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let torque = match action {
            Action::Continuous(v) => (v[0] as f64).clamp(-MAX_TORQUE, MAX_TORQUE),
            Action::Discrete(_) => unreachable!("validated by TimeLimited"),
        };
        self.s = flow(self.s, torque);
        let [th, thdot] = self.s;
        (-(th * th + 0.1 * thdot * thdot), false)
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
        // as Pendulum-v1 draws: 500 x 500, the axle in the middle, y up; θ from upright
        let size = 500.0f32;
        let scale = size / 2.4;
        let c = [size / 2.0, size / 2.0];
        let (len, width) = (LENGTH as f32 * scale * 1.6, 0.06 * scale);
        let angle = std::f32::consts::FRAC_PI_2 - self.s[0] as f32;
        let mut sc = Scene::new(pygame_view(size, size), Rgba::WHITE);
        sc.push(Shape::Polygon {
            points: rotated_rect(0.0, len, -width / 2.0, width / 2.0, angle, c),
            fill: ROD_COLOR,
        });
        let end = [c[0] + len * angle.cos(), c[1] + len * angle.sin()];
        sc.push(Shape::Circle { center: end, radius: 0.08 * scale, fill: ROD_COLOR });
        sc.push(Shape::Circle { center: c, radius: 0.03 * scale, fill: Rgba::BLACK });
        sc
    }

    fn heuristic(&self, obs: &[f32], out: &mut [f32]) -> Option<i64> {
        // a PD law that cancels gravity and brings the pendulum upright
        let (th, thdot) = (obs[0] as f64, obs[1] as f64);
        let m_l2 = MASS * LENGTH * LENGTH;
        let torque = -m_l2 * (GRAVITY / LENGTH * th.sin() + 4.0 * th + 4.0 * thdot);
        out[0] = torque.clamp(-MAX_TORQUE, MAX_TORQUE) as f32;
        None
    }
}

/// The registry's entry of ArchSinglePendulum-v0.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native(ID, "arch-single-pendulum", include_str!("../../assets/arch-single-pendulum.toml"), || {
        boxed(ArchSinglePendulum::new())
    })
    .with_box_dynamics(|| Box::new(super::box_dynamics::arch_single_pendulum::ArchSinglePendulumBox));
