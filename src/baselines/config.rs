//! Baseline settings (`[viper]` and `[pirl]` in `assets/<env>.toml`): how `magnets baseline`
//! and `magnets table2` fit the interpretable baselines to a teacher.

use serde::{Deserialize, Serialize};

/// VIPER (Bastani et al. 2018): DAgger rounds of CART trees on states resampled by the
/// teacher's weight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ViperConfig {
    /// Guards on a tree's longest path (`--depth` overrides it).
    pub max_depth: usize,
    /// States each leaf keeps at least.
    pub min_samples_leaf: usize,
    /// Teacher episodes (deterministic) whose states start the dataset.
    pub teacher_episodes: usize,
    /// DAgger rounds after the first fit: the tree's own episodes, labelled by the teacher.
    pub rounds: usize,
    /// Tree episodes per round.
    pub round_episodes: usize,
    /// States drawn (with replacement, by weight) from the dataset for each fit; VIPER's
    /// `max_samples`.
    pub max_states: usize,
    /// Held-out episodes from `seeds::SELECTION_SEED` that pick the best round's tree.
    pub select_episodes: usize,
}

impl Default for ViperConfig {
    fn default() -> Self {
        ViperConfig {
            max_depth: 8,
            min_samples_leaf: 1,
            teacher_episodes: 20,
            rounds: 20,
            round_episodes: 20,
            max_states: 200_000,
            select_episodes: 20,
        }
    }
}

/// PIRL / NDPS (Verma et al. 2018): programs of a small grammar — if-then-else over linear
/// guards, action (discrete) or affine (continuous) leaves — tuned to the teacher by CMA-ES on
/// a DAgger-grown state set and ranked by return.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PirlConfig {
    /// Largest program depth searched (every depth 0..=max_depth is a candidate sketch).
    pub max_depth: usize,
    pub teacher_episodes: usize,
    /// DAgger rounds: the best program's episodes, labelled by the teacher.
    pub rounds: usize,
    pub round_episodes: usize,
    /// CMA-ES generations per sketch and round.
    pub generations: usize,
    /// CMA-ES runs per sketch and round (the first from the sketch's last constants, the
    /// others from CART's splits), each a candidate ranked by return.
    pub restarts: usize,
    /// States the tuning loss is measured on (a random subset when the dataset is larger).
    pub fit_states: usize,
    /// Held-out episodes from `seeds::SELECTION_SEED` that rank the candidates.
    pub select_episodes: usize,
}

impl Default for PirlConfig {
    fn default() -> Self {
        PirlConfig {
            max_depth: 2,
            teacher_episodes: 10,
            rounds: 3,
            round_episodes: 10,
            generations: 80,
            restarts: 3,
            fit_states: 4000,
            select_episodes: 20,
        }
    }
}

fn at_least_one(values: &[(&str, usize)]) -> Result<(), String> {
    match values.iter().find(|(_, v)| *v == 0) {
        Some((k, _)) => Err(format!("{k} must be at least 1")),
        None => Ok(()),
    }
}

impl ViperConfig {
    /// DAgger's rounds of a fit seeded `seed`: the teacher's episodes, then the candidate's.
    pub fn dagger_schedule(&self, seed: u64) -> crate::imitate::Schedule {
        let (first_episodes, round_episodes) = (self.teacher_episodes, self.round_episodes);
        crate::imitate::Schedule { rounds: self.rounds, seed, first_episodes, round_episodes }
    }

    /// Check values that would make the fit meaningless; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        at_least_one(&[
            ("viper.max_depth", self.max_depth),
            ("viper.min_samples_leaf", self.min_samples_leaf),
            ("viper.teacher_episodes", self.teacher_episodes),
            ("viper.max_states", self.max_states),
            ("viper.select_episodes", self.select_episodes),
        ])?;
        if self.rounds > 0 && self.round_episodes == 0 {
            return Err("viper.round_episodes must be at least 1 when viper.rounds > 0".into());
        }
        Ok(())
    }
}

impl PirlConfig {
    /// DAgger's rounds of a fit seeded `seed`: the teacher's episodes, then the candidate's.
    pub fn dagger_schedule(&self, seed: u64) -> crate::imitate::Schedule {
        let (first_episodes, round_episodes) = (self.teacher_episodes, self.round_episodes);
        crate::imitate::Schedule { rounds: self.rounds, seed, first_episodes, round_episodes }
    }

    /// Check values that would make the search meaningless; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        at_least_one(&[
            ("pirl.teacher_episodes", self.teacher_episodes),
            ("pirl.fit_states", self.fit_states),
            ("pirl.select_episodes", self.select_episodes),
        ])?;
        if self.max_depth > 4 {
            return Err(format!("pirl.max_depth {} is more than the grammar's 4 (2^4 leaves)", self.max_depth));
        }
        if self.rounds > 0 && self.round_episodes == 0 {
            return Err("pirl.round_episodes must be at least 1 when pirl.rounds > 0".into());
        }
        Ok(())
    }
}
