//! The distill stage: one MAGNet per live Layer-M neuron fitted on the dataset, the MAGNets
//! policy file, and the plot of the fit.

use super::{io, StageError};
use crate::distill::{fit_magnets, magnets_policy, Dataset, Distilled, MagnetsConfig};
use crate::policy::PolicyFile;
use crate::progress::Progress;
use std::path::Path;

/// What to distil, and where the results go.
pub struct DistillOptions<'a> {
    pub modified: &'a PolicyFile,
    pub dataset: &'a Dataset,
    /// MAGNet size and the regression's settings.
    pub cfg: &'a MagnetsConfig,
    /// Seeds the MAGNets' initialization, the validation split and the minibatches.
    pub seed: u64,
    /// Where to write the MAGNets policy file, if anywhere.
    pub policy_path: Option<&'a Path>,
    /// Where to draw the fit (train and validation MSE per MAGNet), if anywhere.
    pub plot_path: Option<&'a Path>,
}

/// Distil; returns the distillation and its policy file.
pub fn run(opts: &DistillOptions, progress: &dyn Progress) -> Result<(Distilled, PolicyFile), StageError> {
    progress.begin("distill", Some(opts.cfg.epochs as u64), "epochs");
    let d = fit_magnets(opts.modified, opts.dataset, opts.cfg, opts.seed, |_, loss| {
        progress.tick();
        progress.status(&format!("mse {loss:.3e}"));
    });
    progress.end();
    let d = d?;
    let policy = magnets_policy(opts.modified, &d);
    if let Some(p) = opts.policy_path {
        policy.save(p)?;
    }
    if let Some(p) = opts.plot_path {
        crate::render::plots::distill_fit(p, &policy.env, &d.fits).map_err(io(p))?;
    }
    Ok((d, policy))
}
