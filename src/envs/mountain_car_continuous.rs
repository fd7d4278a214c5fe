//! MountainCarContinuous-v0, ported from Gymnasium 1.x `continuous_mountain_car.py`: the mountain
//! car with a continuous engine, paying for the fuel it burns.
//!
//! - *Actions*: `Box(1)` in [-1, 1]: the engine's force (clipped to the box).
//! - *Observation*: `Box(2)`: position in [-1.2, 0.6] and velocity in [-0.07, 0.07].
//! - *Dynamics*: velocity += force · 0.0015 - 0.0025 · cos(3 · position), clipped to ±0.07;
//!   position += velocity, clipped, a car at the left wall stopped — in Gymnasium's mix of
//!   float32 and float64 (below), bit-exact (tests/gym_parity.rs).
//! - *Reward*: -0.1 · force² every step, and +100 on reaching the goal.
//! - *Start*: position uniform in [-0.6, -0.4], velocity 0.
//! - *End*: terminated when position >= 0.45 with velocity >= 0; truncated after 999 steps.
//!   Solved at an average return of 90.
//! - *Arguments*: none (Gymnasium's `goal_velocity` is not taken: always 0).
//! - *Version*: v0, Gymnasium's current.
//! - *Drawing*: as MountainCar-v0's, 30 frames a second.
//!
//! Gymnasium computes this env with a mix of numpy float32 and Python floats and stores the
//! state as float32 after every step. To agree to the last bit we replay numpy 2's promotion
//! rules (NEP 50) with [`Num`]: float32 op Python-float stays float32 (the Python float is
//! rounded first), float32 op float64 becomes float64.

use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, py_square, uniform, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::scene::Scene;

/// Gymnasium's id.
const ID: &str = "MountainCarContinuous-v0";

pub(crate) const MIN_ACTION: f64 = -1.0;
pub(crate) const MAX_ACTION: f64 = 1.0;
const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
pub(crate) const GOAL_POSITION: f64 = 0.45;
const GOAL_VELOCITY: f64 = 0.0;
pub(crate) const POWER: f64 = 0.0015;
pub(crate) const GRAVITY: f64 = 0.0025;

/// How numpy would type a scalar: `np.float32`, `np.float64`, or a (weak) Python float.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    F32,
    F64,
    Py,
}

/// A scalar with its numpy type; `v` holds the exact value.
#[derive(Clone, Copy, Debug)]
struct Num {
    v: f64,
    k: Kind,
}

impl Num {
    fn py(v: f64) -> Num {
        Num { v, k: Kind::Py }
    }
    fn kind_of(a: Num, b: Num) -> Kind {
        match (a.k, b.k) {
            (Kind::F64, _) | (_, Kind::F64) => Kind::F64,
            (Kind::F32, _) | (_, Kind::F32) => Kind::F32,
            _ => Kind::Py,
        }
    }
    fn op(a: Num, b: Num, f64op: fn(f64, f64) -> f64, f32op: fn(f32, f32) -> f32) -> Num {
        match Num::kind_of(a, b) {
            Kind::F32 => Num { v: f32op(a.v as f32, b.v as f32) as f64, k: Kind::F32 },
            k => Num { v: f64op(a.v, b.v), k },
        }
    }
    fn add(self, b: Num) -> Num {
        Num::op(self, b, |x, y| x + y, |x, y| x + y)
    }
    fn sub(self, b: Num) -> Num {
        Num::op(self, b, |x, y| x - y, |x, y| x - y)
    }
    fn mul(self, b: Num) -> Num {
        Num::op(self, b, |x, y| x * y, |x, y| x * y)
    }
    /// Comparison as numpy does it: in float32 when the promoted kind is float32.
    fn cmp(self, b: Num) -> std::cmp::Ordering {
        let o = match Num::kind_of(self, b) {
            Kind::F32 => (self.v as f32).partial_cmp(&(b.v as f32)),
            _ => self.v.partial_cmp(&b.v),
        };
        o.expect("finite by construction")
    }
    fn gt(self, b: Num) -> bool {
        self.cmp(b).is_gt()
    }
    fn lt(self, b: Num) -> bool {
        self.cmp(b).is_lt()
    }
    fn ge(self, b: Num) -> bool {
        self.cmp(b).is_ge()
    }
    fn eq(self, b: Num) -> bool {
        self.cmp(b).is_eq()
    }
}

/// MountainCarContinuous state: position, velocity.
#[derive(Clone, Debug, Default)]
pub struct MountainCarContinuous {
    s: [f64; 2],
    /// After a step Gymnasium's state is a float32 array; after reset it is float64.
    state_is_f32: bool,
}

impl MountainCarContinuous {
    /// A car at the origin (call reset before use).
    pub fn new() -> Self {
        Self::default()
    }
}

impl Dynamics for MountainCarContinuous {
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
            action_space: Space::Box(BoxSpace::new(vec![MIN_ACTION as f32], vec![MAX_ACTION as f32])),
            observation_names: names(&["position", "velocity"]),
            max_episode_steps: Some(999),
            reward_threshold: Some(90.0),
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        self.s = [uniform(rng, -0.6, -0.4), 0.0];
        self.state_is_f32 = false;
    }

    #[inline]
    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let a = match action {
            Action::Continuous(v) => v[0],
            Action::Discrete(_) => unreachable!("validated by TimeLimited"),
        };
        let state_kind = if self.state_is_f32 { Kind::F32 } else { Kind::F64 };
        let mut position = Num { v: self.s[0], k: state_kind };
        let mut velocity = Num { v: self.s[1], k: state_kind };
        let action = Num { v: a as f64, k: Kind::F32 };

        // force = min(max(action[0], min_action), max_action): Python's max/min keep the first
        // argument unless the second is strictly larger/smaller.
        let mut force = action;
        if Num::py(MIN_ACTION).gt(force) {
            force = Num::py(MIN_ACTION);
        }
        if Num::py(MAX_ACTION).lt(force) {
            force = Num::py(MAX_ACTION);
        }
        let three_pos = Num::py(3.0).mul(position);
        let hill = Num::py(GRAVITY * three_pos.v.cos());
        velocity = velocity.add(force.mul(Num::py(POWER)).sub(hill));
        if velocity.gt(Num::py(MAX_SPEED)) {
            velocity = Num::py(MAX_SPEED);
        }
        if velocity.lt(Num::py(-MAX_SPEED)) {
            velocity = Num::py(-MAX_SPEED);
        }
        position = position.add(velocity);
        if position.gt(Num::py(MAX_POSITION)) {
            position = Num::py(MAX_POSITION);
        }
        if position.lt(Num::py(MIN_POSITION)) {
            position = Num::py(MIN_POSITION);
        }
        if position.eq(Num::py(MIN_POSITION)) && velocity.v < 0.0 {
            velocity = Num::py(0.0);
        }
        let terminated = position.ge(Num::py(GOAL_POSITION)) && velocity.ge(Num::py(GOAL_VELOCITY));
        // The action penalty uses the unclipped action (math.pow in double precision).
        let reward = if terminated { 100.0 } else { 0.0 } - py_square(a as f64) * 0.1;
        self.s = [position.v as f32 as f64, velocity.v as f32 as f64];
        self.state_is_f32 = true;
        (reward, terminated)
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
        self.state_is_f32 = false;
    }

    fn scene(&self) -> Scene {
        super::mountain_car::scene_at(self.s[0])
    }

    fn heuristic(&self, obs: &[f32], out: &mut [f32]) -> Option<i64> {
        // full power along the velocity
        out[0] = if obs[1] < 0.0 { -1.0 } else { 1.0 };
        None
    }
}

/// The registry's entry of MountainCarContinuous-v0.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native(ID, "mountaincar-continuous", include_str!("../../assets/mountaincar-continuous.toml"), || {
        boxed(MountainCarContinuous::new())
    })
    .with_box_dynamics(|| Box::new(super::box_dynamics::mountain_car::MountainCarContinuousBox));
