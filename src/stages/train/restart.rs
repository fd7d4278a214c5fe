//! Restarting a failed start (`ppo.restart_at`): at `restart_at` steps the deterministic policy
//! is scored on `select_episodes` selection episodes, and below `restart_below` the run starts
//! over from the next attempt's seed (`seeds::restart_seed`), at most `restarts` times. The
//! clock carries on across attempts, so a time to solve counts the failed ones too.

use super::periodic::evaluate_off_the_clock;
use crate::ppo::{PpoError, Trainer};
use crate::seeds;

/// The restart rule of one run and where it stands.
pub struct Restarts {
    env: String,
    at: u64,
    below: f64,
    max: usize,
    /// The attempt running now (0: the first).
    pub attempt: usize,
    /// Whether this attempt has passed its check (or has none).
    checked: bool,
}

/// A failed attempt and its successor.
pub struct Restart {
    /// The failed attempt's selection return.
    pub score: f64,
    /// Its steps when it was scored.
    pub steps: u64,
    /// A fresh trainer from the next attempt's seed, its clock carrying the failed attempt's.
    pub trainer: Trainer,
}

impl Restarts {
    /// The rule of `trainer`'s config (`env` with its options), for attempt `attempt`.
    pub fn new(env: &str, trainer: &Trainer, attempt: usize) -> Self {
        let cfg = trainer.cfg();
        Restarts {
            env: env.to_string(),
            at: cfg.restart_at,
            below: cfg.restart_below,
            max: cfg.restarts,
            attempt,
            checked: cfg.restart_at == 0 || trainer.steps() >= cfg.restart_at,
        }
    }

    /// Check the attempt if its check is due: the next attempt when it fails and one is left.
    /// `selected` is model selection's best score so far: an attempt whose selected policy
    /// clears the bar has passed, whatever its policy of the moment returns.
    pub fn maybe_restart(&mut self, trainer: &mut Trainer, selected: Option<f64>) -> Result<Option<Restart>, PpoError> {
        if self.checked || trainer.steps() < self.at {
            return Ok(None);
        }
        self.checked = true;
        if self.attempt >= self.max || selected.is_some_and(|m| m >= self.below) {
            return Ok(None);
        }
        let policy = trainer.policy();
        let episodes = trainer.cfg().select_episodes;
        let r = evaluate_off_the_clock(trainer, &policy, episodes, seeds::SELECTION_SEED)?;
        if r.mean >= self.below {
            return Ok(None);
        }
        let mut next = Trainer::new(&self.env, trainer.cfg(), seeds::restart_seed(trainer.seed()))?;
        next.carry_clock(trainer.wall_s());
        self.attempt += 1;
        self.checked = false;
        Ok(Some(Restart { score: r.mean, steps: trainer.steps(), trainer: next }))
    }
}
