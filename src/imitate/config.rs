//! Imitation settings (`[imitation]` in `assets/<env>.toml`): how `pipeline --teacher` trains
//! the modified policy from a teacher's actions.

use serde::{Deserialize, Serialize};

/// DAgger over a teacher: rounds, episodes, and the supervised fit of each round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImitationConfig {
    /// Teacher episodes (deterministic) whose states start the dataset.
    pub teacher_episodes: usize,
    /// DAgger rounds after the first fit: the student's own episodes, labelled by the teacher.
    pub rounds: usize,
    /// Student episodes (deterministic) per round.
    pub round_episodes: usize,
    /// Passes over the dataset per fit.
    pub epochs: usize,
    pub batch_size: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Episodes from `seeds::SELECTION_SEED` that pick the best round's student.
    pub select_episodes: usize,
}

impl Default for ImitationConfig {
    fn default() -> Self {
        ImitationConfig {
            teacher_episodes: 10,
            rounds: 6,
            round_episodes: 10,
            epochs: 20,
            batch_size: 256,
            lr: 1e-3,
            select_episodes: 20,
        }
    }
}

impl ImitationConfig {
    /// DAgger's rounds of a run seeded `seed`: the teacher's episodes, then the student's.
    pub fn dagger_schedule(&self, seed: u64) -> super::Schedule {
        let (first_episodes, round_episodes) = (self.teacher_episodes, self.round_episodes);
        super::Schedule { rounds: self.rounds, seed, first_episodes, round_episodes }
    }

    /// Check values that would make imitation meaningless; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if self.teacher_episodes == 0 {
            return Err("imitation.teacher_episodes must be at least 1".into());
        }
        if self.epochs == 0 || self.batch_size == 0 {
            return Err("imitation.epochs and imitation.batch_size must be at least 1".into());
        }
        if self.rounds > 0 && self.round_episodes == 0 {
            return Err("imitation.round_episodes must be at least 1 when imitation.rounds > 0".into());
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return Err(format!("imitation.lr must be > 0, got {}", self.lr));
        }
        if self.select_episodes == 0 {
            return Err("imitation.select_episodes must be at least 1".into());
        }
        Ok(())
    }
}
