//! Restarting an attempt that failed, from the next attempt's seed (`seeds::restart_seed`), for
//! one of two reasons. A failed start (`ppo.restart_at`): at `restart_at` steps the deterministic
//! policy is scored on `select_episodes` selection episodes, and below `restart_below` the run
//! starts over, at most `restarts` times. A dead Layer-M (`ppo.dead_layer_m_below`, modified
//! policies): under that share of the rollout's states fire any Layer-M neuron for
//! `DEAD_LAYER_M_UPDATES` updates in a row, at most `dead_layer_m_restarts` times. The clock
//! carries on across attempts, so a time to solve counts the failed ones too.

use super::periodic::evaluate_off_the_clock;
use crate::ppo::config::DEAD_LAYER_M_UPDATES;
use crate::ppo::{PpoError, Trainer};
use crate::seeds;

/// The restart rules of one run and where it stands.
pub struct Restarts {
    env: String,
    at: u64,
    below: f64,
    max: usize,
    dead_below: f64,
    dead_max: usize,
    /// The attempt running now (0: the first).
    pub attempt: usize,
    /// How many of the attempts so far a dead Layer-M restarted.
    pub dead_restarts: usize,
    /// Whether this attempt has passed its score check (or has none).
    checked: bool,
    /// Updates in a row with the Layer-M under `dead_below`.
    dead_updates: usize,
}

/// Why an attempt was given up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// Its selection return at `restart_at` was under `restart_below`.
    Score(f64),
    /// The share of states firing its Layer-M stayed under `dead_layer_m_below` (the last share).
    DeadLayerM(f64),
}

/// A failed attempt and its successor.
pub struct Restart {
    pub failure: Failure,
    /// The failed attempt's steps when it was given up.
    pub steps: u64,
    /// A fresh trainer from the next attempt's seed, its clock carrying the failed attempt's.
    pub trainer: Trainer,
}

impl Restarts {
    /// The rules of `trainer`'s config (`env` with its options), for attempt `attempt` of
    /// which `dead_restarts` came from a dead Layer-M.
    pub fn new(env: &str, trainer: &Trainer, attempt: usize, dead_restarts: usize) -> Self {
        let cfg = trainer.cfg();
        Restarts {
            env: env.to_string(),
            at: cfg.restart_at,
            below: cfg.restart_below,
            max: cfg.restarts,
            dead_below: cfg.dead_layer_m_below,
            dead_max: cfg.dead_layer_m_restarts,
            attempt,
            dead_restarts,
            checked: cfg.restart_at == 0 || trainer.steps() >= cfg.restart_at,
            dead_updates: 0,
        }
    }

    /// After an update: the next attempt when this one has failed and a restart is left for
    /// its failure. `selected` is model selection's best score so far: an attempt whose
    /// selected policy clears the bar has passed its score check, whatever its policy of the
    /// moment returns.
    pub fn maybe_restart(&mut self, trainer: &mut Trainer, selected: Option<f64>) -> Result<Option<Restart>, PpoError> {
        if let Some(share) = self.dead_layer_m(trainer) {
            self.dead_restarts += 1;
            return self.next_attempt(trainer, Failure::DeadLayerM(share)).map(Some);
        }
        if self.checked || trainer.steps() < self.at {
            return Ok(None);
        }
        self.checked = true;
        let score_restarts = self.attempt - self.dead_restarts;
        if score_restarts >= self.max || selected.is_some_and(|m| m >= self.below) {
            return Ok(None);
        }
        let policy = trainer.policy();
        let episodes = trainer.cfg().select_episodes;
        let r = evaluate_off_the_clock(trainer, &policy, episodes, seeds::SELECTION_SEED)?;
        if r.mean >= self.below {
            return Ok(None);
        }
        self.next_attempt(trainer, Failure::Score(r.mean)).map(Some)
    }

    /// The Layer-M's share of firing states when it has now been under the bar for
    /// `DEAD_LAYER_M_UPDATES` updates in a row and a dead-Layer-M restart is left.
    fn dead_layer_m(&mut self, trainer: &Trainer) -> Option<f64> {
        if self.dead_below <= 0.0 || self.dead_restarts >= self.dead_max {
            return None;
        }
        let share = trainer.layer_m_activity()?;
        self.dead_updates = if share < self.dead_below { self.dead_updates + 1 } else { 0 };
        (self.dead_updates >= DEAD_LAYER_M_UPDATES).then_some(share)
    }

    fn next_attempt(&mut self, trainer: &Trainer, failure: Failure) -> Result<Restart, PpoError> {
        let mut next = Trainer::new(&self.env, trainer.cfg(), seeds::restart_seed(trainer.seed()))?;
        next.carry_clock(trainer.wall_s());
        self.attempt += 1;
        self.checked = self.at == 0;
        self.dead_updates = 0;
        Ok(Restart { failure, steps: trainer.steps(), trainer: next })
    }
}
