//! The dataset stage: the states a modified policy visits, with its Layer-M activations and
//! action outputs there — what distillation learns from.

use super::StageError;
use crate::distill::{collect, Dataset, Episodes, MagnetsConfig};
use crate::policy::PolicyFile;
use crate::progress::Progress;

/// Whose states, and how many episodes.
pub struct DatasetOptions<'a> {
    /// The modified policy (trained with a Layer-M).
    pub modified: &'a PolicyFile,
    /// Env id with options.
    pub env: &'a str,
    /// Deterministic and sampled episodes (`magnets.episodes_deterministic` / `_stochastic`,
    /// repeated until `magnets.min_states`).
    pub cfg: &'a MagnetsConfig,
    /// Episode `e` resets with `seed + e`.
    pub seed: u64,
}

/// Collect the dataset.
pub fn run(opts: &DatasetOptions, progress: &dyn Progress) -> Result<Dataset, StageError> {
    let m = opts.cfg;
    progress.begin("dataset", None, "episodes");
    let episodes = Episodes {
        deterministic: m.episodes_deterministic,
        stochastic: m.episodes_stochastic,
        min_states: m.min_states,
    };
    let ds = collect(opts.modified, opts.env, episodes, opts.seed);
    progress.end();
    Ok(ds?)
}
