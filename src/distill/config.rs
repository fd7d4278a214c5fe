//! MAGNets settings (`[magnets]` in `assets/<env>.toml`).

use serde::{Deserialize, Serialize};

/// Layer-M size, MAGNet size, dataset and distillation settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagnetsConfig {
    /// Layer-M size M of the modified policy.
    pub layer_m: usize,
    /// MAGNet size k: each MAGNet is state -> k -> k -> 1 (ReLU throughout).
    pub magnet_size: usize,
    /// Episodes of the modified policy with deterministic actions in the dataset.
    pub episodes_deterministic: usize,
    /// Episodes with sampled actions (they visit states off the deterministic path).
    pub episodes_stochastic: usize,
    /// Adam learning rate (the paper: 1e-4).
    pub lr: f64,
    /// Passes over the training split (the paper: 250).
    pub epochs: usize,
    /// Minibatch size (the paper: 4000).
    pub batch_size: usize,
    /// Share of the dataset held out for validation.
    pub val_fraction: f64,
    /// More episodes, in the same deterministic : sampled mix, until the dataset holds at
    /// least this many states (0: the episodes above only). Envs whose solved episodes are
    /// short (Acrobot: ~80 steps) need it to fill the MAGNets' inputs.
    #[serde(default)]
    pub min_states: usize,
    /// DAgger rounds after the first fit: run the MAGNets policy, label the states it visits
    /// with the modified policy, add them to the dataset and fit again (0: the paper's method).
    #[serde(default)]
    pub dagger_rounds: usize,
    /// Deterministic MAGNets episodes per DAgger round.
    #[serde(default = "default_dagger_episodes")]
    pub dagger_episodes: usize,
    /// Deterministic episodes each DAgger candidate (the first fit and every round's) is scored
    /// on to choose the kept one (default: `dagger_episodes`). Under a cost limit the choice
    /// turns on a mean cost whose spread is about the limit itself: 20 episodes cannot tell
    /// 23 from 27, so the safety tasks score on 1000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub select_episodes: Option<usize>,
    /// Targeted DAgger: run this many MAGNets episodes a round and add only the
    /// `dagger_episodes` worst (the costliest, then the lowest returns; 0: plain DAgger, the
    /// first `dagger_episodes`). A policy's rare failures are where its labels are missing.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub dagger_pool: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn default_dagger_episodes() -> usize {
    20
}

impl MagnetsConfig {
    /// DAgger's rounds of a run seeded `seed`: round 0 fits the dataset as given, a later round
    /// runs `dagger_pool` episodes (targeted) or `dagger_episodes`.
    pub fn dagger_schedule(&self, seed: u64) -> crate::imitate::Schedule {
        let round_episodes = self.dagger_episodes.max(self.dagger_pool);
        crate::imitate::Schedule { rounds: self.dagger_rounds, seed, first_episodes: 0, round_episodes }
    }

    /// Episodes a DAgger candidate is scored on.
    pub fn selection_episodes(&self) -> usize {
        self.select_episodes.unwrap_or(self.dagger_episodes)
    }

    /// Check values that would make distillation meaningless; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if self.layer_m == 0 || self.magnet_size == 0 {
            return Err("magnets.layer_m and magnets.magnet_size must be at least 1".into());
        }
        if self.episodes_deterministic + self.episodes_stochastic == 0 {
            return Err("magnets.episodes_deterministic + magnets.episodes_stochastic must be at least 1".into());
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return Err(format!("magnets.lr must be > 0, got {}", self.lr));
        }
        if self.epochs == 0 || self.batch_size == 0 {
            return Err("magnets.epochs and magnets.batch_size must be at least 1".into());
        }
        if self.dagger_rounds > 0 && self.dagger_episodes == 0 {
            return Err("magnets.dagger_episodes must be at least 1 when magnets.dagger_rounds > 0".into());
        }
        if self.dagger_pool != 0 && self.dagger_pool < self.dagger_episodes {
            return Err(format!(
                "magnets.dagger_pool ({}) must be 0 or at least magnets.dagger_episodes ({})",
                self.dagger_pool, self.dagger_episodes
            ));
        }
        if self.select_episodes == Some(0) {
            return Err("magnets.select_episodes must be at least 1".into());
        }
        if !(0.0..0.9).contains(&self.val_fraction) {
            return Err(format!("magnets.val_fraction must be in [0, 0.9), got {}", self.val_fraction));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(toml_text: &str) -> MagnetsConfig {
        let base = "layer_m = 3\nmagnet_size = 10\nepisodes_deterministic = 20\nepisodes_stochastic = 20\n\
                    lr = 0.003\nepochs = 250\nbatch_size = 1024\nval_fraction = 0.1\n";
        toml::from_str(&format!("{base}{toml_text}")).unwrap()
    }

    #[test]
    fn candidates_are_scored_on_the_dagger_episodes_unless_select_episodes_says() {
        assert_eq!(cfg("dagger_rounds = 2\ndagger_episodes = 30\n").selection_episodes(), 30);
        assert_eq!(cfg("dagger_rounds = 2\nselect_episodes = 200\n").selection_episodes(), 200);
        let zero = cfg("dagger_rounds = 2\nselect_episodes = 0\n").validate().unwrap_err();
        assert!(zero.contains("magnets.select_episodes"), "{zero}");
        let pool = cfg("dagger_rounds = 2\ndagger_episodes = 20\ndagger_pool = 10\n").validate().unwrap_err();
        assert!(pool.contains("magnets.dagger_pool"), "{pool}");
    }
}
