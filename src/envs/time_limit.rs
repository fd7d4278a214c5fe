//! `TimeLimited`: turns a bare MDP (`Dynamics`) into an `Env` with Gymnasium's `TimeLimit`,
//! order enforcement and input checks.

use super::NpRandom;
use super::{Action, Env, EnvError, EnvSpec, Space, StepOutcome};

/// The MDP of one env: no time limit, no checks; actions reach it already validated.
pub trait Dynamics: Send + 'static {
    /// Names of the internal state entries, in Gymnasium's `env.unwrapped.state` order.
    const STATE_LAYOUT: &'static str;
    /// Number of internal state entries.
    const STATE_DIM: usize;
    /// Gymnasium's `metadata["render_fps"]`: the frame rate of rendered episodes.
    const RENDER_FPS: u32;
    /// Whether the steps carry a safety cost (`cost`).
    const HAS_COSTS: bool = false;
    /// The env's spec.
    fn spec(&self) -> EnvSpec;
    /// Draw an initial state from Gymnasium's reset distribution.
    fn reset(&mut self, rng: &mut NpRandom);
    /// One transition; returns (reward, terminated).
    fn step(&mut self, action: Action<'_>) -> (f64, bool);
    /// The safety cost of the latest transition (tasks with `HAS_COSTS`).
    fn cost(&self) -> f64 {
        0.0
    }
    /// Write the observation of the current state.
    fn observe(&self, obs: &mut [f32]);
    /// The internal state (f64).
    fn state(&self) -> Vec<f64>;
    /// Replace the internal state; `state` has `STATE_DIM` finite entries.
    fn set_state(&mut self, state: &[f64]);
    /// What the env looks like now, as Gymnasium draws it.
    fn scene(&self) -> crate::scene::Scene;
    /// The env's hand-written controller (`--policy heuristic`) at `obs`: a discrete action,
    /// or `None` with the continuous action written to `out`.
    fn heuristic(&self, obs: &[f32], out: &mut [f32]) -> Option<i64>;
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    NotReset,
    Running,
    Over,
}

/// Where an env is in its episode, and the checks every `step` makes: reset first, no step
/// after the episode ended, an action of the action space. Shared by every `Env` so that their
/// errors read the same.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EpisodeGuard {
    phase: Phase,
}

impl EpisodeGuard {
    /// Before the first reset.
    pub(crate) fn new() -> Self {
        EpisodeGuard { phase: Phase::NotReset }
    }
    /// An episode started (reset or set_state).
    pub(crate) fn started(&mut self) {
        self.phase = Phase::Running;
    }
    /// Whether `action` may be stepped now.
    pub(crate) fn check_step(&self, spec: &EnvSpec, action: Action<'_>) -> Result<(), EnvError> {
        match self.phase {
            Phase::Running => check_action(spec, action),
            Phase::NotReset => Err(EnvError::NotReset { env: spec.id.clone() }),
            Phase::Over => Err(EnvError::EpisodeOver { env: spec.id.clone() }),
        }
    }
    /// A step happened; `ended` when it terminated or truncated the episode.
    pub(crate) fn stepped(&mut self, ended: bool) {
        if ended {
            self.phase = Phase::Over;
        }
    }
}

/// An env made of its dynamics plus Gymnasium's time limit and the checks every env shares.
pub struct TimeLimited<D: Dynamics> {
    dynamics: D,
    spec: EnvSpec,
    rng: NpRandom,
    elapsed: u32,
    guard: EpisodeGuard,
}

impl<D: Dynamics> TimeLimited<D> {
    /// Wrap `dynamics`; until a seeded reset its generator is the one of seed 0 (Gymnasium's
    /// would draw OS entropy: ours stays reproducible).
    pub fn new(dynamics: D) -> Self {
        let spec = dynamics.spec();
        TimeLimited { dynamics, spec, rng: NpRandom::from_seed(0), elapsed: 0, guard: EpisodeGuard::new() }
    }
    /// The wrapped dynamics.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }
}

/// Whether `action` belongs to the action space of `spec`: a discrete index in range, or a
/// continuous vector of the right length with finite values (out-of-box values are allowed,
/// as in Gymnasium, where the envs clip them).
pub(crate) fn check_action(spec: &EnvSpec, action: Action<'_>) -> Result<(), EnvError> {
    let env = || spec.id.clone();
    match (&spec.action_space, action) {
        (Space::Discrete(n), Action::Discrete(a)) => {
            if a < 0 || a as u64 >= *n as u64 {
                return Err(EnvError::ActionOutOfRange { env: env(), action: a, n: *n });
            }
        }
        (Space::Box(b), Action::Continuous(v)) => {
            if v.len() != b.dim() {
                return Err(EnvError::ActionDim { env: env(), got: v.len(), expected: b.dim() });
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(EnvError::ActionNotFinite { env: env(), value: *x });
            }
        }
        (Space::Discrete(_), Action::Continuous(_)) => {
            return Err(EnvError::ActionKind { env: env(), expected: "discrete", got: "continuous" })
        }
        (Space::Box(_), Action::Discrete(_)) => {
            return Err(EnvError::ActionKind { env: env(), expected: "continuous", got: "discrete" })
        }
    }
    Ok(())
}

impl<D: Dynamics> Env for TimeLimited<D> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) {
        if let Some(s) = seed {
            // Gymnasium's `np_random(seed)`: the same first states as its envs
            self.rng = NpRandom::from_seed(s);
        }
        self.dynamics.reset(&mut self.rng);
        self.elapsed = 0;
        self.guard.started();
        self.dynamics.observe(obs);
    }

    #[inline]
    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        self.guard.check_step(&self.spec, action)?;
        let (reward, terminated) = self.dynamics.step(action);
        self.elapsed += 1;
        let truncated = self.spec.max_episode_steps.is_some_and(|m| self.elapsed >= m);
        self.guard.stepped(terminated || truncated);
        self.dynamics.observe(obs);
        Ok(StepOutcome { reward, cost: self.dynamics.cost(), terminated, truncated })
    }

    fn state(&self) -> Vec<f64> {
        self.dynamics.state()
    }

    fn state_layout(&self) -> &'static str {
        D::STATE_LAYOUT
    }

    fn scene(&self) -> crate::scene::Scene {
        self.dynamics.scene()
    }

    fn has_scene(&self) -> bool {
        true
    }

    fn render_fps(&self) -> u32 {
        D::RENDER_FPS
    }

    fn has_costs(&self) -> bool {
        D::HAS_COSTS
    }

    fn heuristic_action(&self, obs: &[f32], out: &mut [f32]) -> Result<Option<i64>, EnvError> {
        Ok(self.dynamics.heuristic(obs, out))
    }

    fn set_state_into(&mut self, state: &[f64], obs: &mut [f32]) -> Result<(), EnvError> {
        if state.len() != D::STATE_DIM {
            return Err(EnvError::StateDim {
                env: self.spec.id.clone(),
                got: state.len(),
                expected: D::STATE_DIM,
                layout: D::STATE_LAYOUT,
            });
        }
        if let Some((index, value)) = state.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EnvError::StateNotFinite { env: self.spec.id.clone(), index, value: *value });
        }
        self.dynamics.set_state(state);
        self.elapsed = 0;
        self.guard.started();
        self.dynamics.observe(obs);
        Ok(())
    }
}
