//! MountainCar-v0, ported from Gymnasium 1.x `mountain_car.py` (200 steps).

use super::{names, uniform, Action, BoxSpace, Dynamics, EnvRng, EnvSpec, Space};

const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
const GOAL_POSITION: f64 = 0.5;
const GOAL_VELOCITY: f64 = 0.0;
const FORCE: f64 = 0.001;
const GRAVITY: f64 = 0.0025;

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

    fn spec(&self) -> EnvSpec {
        EnvSpec {
            id: "MountainCar-v0".into(),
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

    fn reset(&mut self, rng: &mut EnvRng) {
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
}
