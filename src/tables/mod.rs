//! The paper's comparison tables as jobs of independent units: `table2` (every env × seed: the
//! pipeline, then VIPER and PIRL on the seed's PPO teacher), and the sweeps `table7` (Layer-M
//! sizes on the MuJoCo tasks) and `table8` (MAGNet sizes at a fixed Layer-M). A unit is one process's work and resumes from what a finished unit left in
//! the runs directory; `--shard K/N` runs one contiguous slice of the units (a Slurm array
//! task or a Kubernetes Indexed Job pod each), and `merge` joins the slices' files into the
//! table, refusing a unit that is missing or doubled. The table's JSON holds no wall times, so
//! a merged table equals the table of the same units run on one machine.

pub mod paper;
pub mod sweeps;
pub mod table2;
mod units;

pub use units::{merge, run_table, Shard, ShardFile, TableKind, TableOptions, UnitKey, UnitResult};

use crate::stages::StageError;

/// Mean and standard deviation (numpy's default, ddof 0) of `v`.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// An error of the table commands.
pub(crate) fn invalid(msg: impl Into<String>) -> StageError {
    StageError::Invalid(msg.into())
}
