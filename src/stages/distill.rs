//! The distill stage: one MAGNet per live Layer-M neuron fitted on the dataset, the MAGNets
//! policy file, and the plot of the fit.

use super::{io, StageError};
use crate::distill::{aggregate, fit_magnets, magnets_policy, Dataset, Distilled, MagnetsConfig};
use crate::imitate::{dagger, RoundEpisodes};
use crate::policy::{evaluate, PolicyFile, Score};
use crate::progress::Progress;
use crate::seeds;
use std::path::Path;

/// What to distil, and where the results go.
pub struct DistillOptions<'a> {
    pub modified: &'a PolicyFile,
    /// Env id with options (DAgger runs the MAGNets policy in it).
    pub env: &'a str,
    pub dataset: &'a Dataset,
    /// MAGNet size and the regression's settings.
    pub cfg: &'a MagnetsConfig,
    /// Seeds the MAGNets' initialization, the validation split and the minibatches; DAgger
    /// round r runs its episodes from `seeds::dagger_round_seed(seed, r, _)`.
    pub seed: u64,
    /// On a task with a cost limit (PPO-Lagrangian's), DAgger keeps the best fit within it.
    pub cost_limit: Option<f64>,
    /// Where to write the MAGNets policy file, if anywhere.
    pub policy_path: Option<&'a Path>,
    /// Where to draw the fit (train and validation MSE per MAGNet), if anywhere.
    pub plot_path: Option<&'a Path>,
}

/// Distil; with `cfg.dagger_rounds` > 0, DAgger: after each fit, run the MAGNets policy, label
/// the states it visits with the modified policy and fit again on the grown dataset, and keep
/// the fit whose MAGNets policy returns most over `select_episodes` episodes on the selection
/// seeds (as DAgger picks its best policy; rounds do not improve monotonically) — with
/// `cost_limit`, the best within it (`Score::beats`). Returns the kept fit and its policy file.
pub fn run(opts: &DistillOptions, progress: &dyn Progress) -> Result<(Distilled, PolicyFile), StageError> {
    let cfg = opts.cfg;
    let best = if cfg.dagger_rounds == 0 {
        fit(opts, opts.dataset, "distill", progress)?
    } else {
        let mut ds = opts.dataset.clone();
        let mut rows = Vec::new();
        let kept = dagger(
            &cfg.dagger_schedule(opts.seed),
            opts.cost_limit,
            |r, eps: RoundEpisodes, driver: Option<&(Distilled, PolicyFile)>| {
                let label = match driver {
                    None => "distill".to_string(),
                    Some((_, driver)) => {
                        aggregate(
                            opts.modified,
                            driver,
                            opts.env,
                            cfg.dagger_episodes,
                            cfg.dagger_pool,
                            eps.first_seed, // the round runs `eps.count` episodes: the pool, where there is one
                            &mut ds,
                        )?;
                        format!("DAgger {r}/{}", cfg.dagger_rounds)
                    }
                };
                let next = fit(opts, &ds, &label, progress)?;
                let score = selection_score(opts, &next.1)?;
                if r > 0 {
                    progress.note(&format!("DAgger round {r}: {} states, selection {}", ds.len(), score.describe()));
                }
                rows.push(ds.len());
                Ok::<_, StageError>((next, score))
            },
        )?;
        let mut best = kept.candidate;
        best.0.dagger_rows = rows[kept.round] - opts.dataset.len();
        best.0.dagger_selection = kept.scores;
        best.0.dagger_kept = Some(kept.round);
        best
    };
    let (d, policy) = best;
    if let Some(p) = opts.policy_path {
        policy.save(p)?;
    }
    if let Some(p) = opts.plot_path {
        crate::render::plots::distill_fit(p, &policy.env, &d.fits).map_err(io(p))?;
    }
    Ok((d, policy))
}

/// The MAGNets policy's deterministic return (and cost) on the selection seeds, which no
/// reported number is measured on.
fn selection_score(opts: &DistillOptions, policy: &PolicyFile) -> Result<Score, StageError> {
    Ok(Score::from(&evaluate(policy, opts.env, opts.cfg.selection_episodes(), seeds::SELECTION_SEED)?))
}

/// One fit of the MAGNets on `ds`.
fn fit(
    opts: &DistillOptions,
    ds: &Dataset,
    label: &str,
    progress: &dyn Progress,
) -> Result<(Distilled, PolicyFile), StageError> {
    progress.begin(label, Some(opts.cfg.epochs as u64), "epochs");
    let d = fit_magnets(opts.modified, ds, opts.cfg, opts.seed, |_, loss| {
        progress.tick();
        progress.status(&format!("mse {loss:.3e}"));
    });
    progress.end();
    let d = d?;
    let policy = magnets_policy(opts.modified, &d);
    Ok((d, policy))
}
