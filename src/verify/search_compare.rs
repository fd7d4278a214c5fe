//! `magnets bench search`: how often `random` and `bayesopt` find the true extremes of a
//! network over a box on the same budget (the paper's comparison), against reference extremes
//! from an exact solver — the big-M MILP cases of `tests/fixtures/verify_milp.json`.

use super::bayesopt::{maximize, BayesOptOptions};
use super::bounds::NetF64;
use super::InputBox;
use crate::envs::env_rng;
use crate::nn::ReluNet;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One reference case: a network, a box, and each output's exact `(min, max)`.
#[derive(Clone, Debug, Deserialize)]
pub struct ReferenceCase {
    pub net: ReluNet,
    #[serde(rename = "box")]
    pub bx: Vec<(f64, f64)>,
    pub outputs: Vec<ReferenceRange>,
}

/// An exact range.
#[derive(Clone, Copy, Debug, Deserialize)]
pub struct ReferenceRange {
    pub min: f64,
    pub max: f64,
}

/// The reference file: `{"cases": [...]}` (other keys ignored).
#[derive(Debug, Deserialize)]
pub struct ReferenceFile {
    pub cases: Vec<ReferenceCase>,
}

/// Hit rates of both methods at one budget.
#[derive(Clone, Debug, Serialize)]
pub struct SearchComparison {
    pub budget: usize,
    /// Extremes searched (every output's max, and its min as the max of the negation).
    pub extremes: usize,
    pub random_hits: usize,
    pub bayesopt_hits: usize,
    /// Mean shortfall `true - found` (in output units).
    pub random_mean_gap: f64,
    pub bayesopt_mean_gap: f64,
    pub random_s: f64,
    pub bayesopt_s: f64,
}

/// A found value hits the true extreme when within `tol * max(1, |true|)`.
pub fn hit(found: f64, truth: f64, tol: f64) -> bool {
    truth - found <= tol * truth.abs().max(1.0)
}

/// Compare `random` (uniform samples) and `bayesopt` at each budget on every extreme of every case.
pub fn compare(cases: &[ReferenceCase], budgets: &[usize], opts: &BayesOptOptions, tol: f64) -> Vec<SearchComparison> {
    budgets
        .iter()
        .map(|&budget| {
            let o = BayesOptOptions { budget, initial: opts.initial.min(budget), ..*opts };
            // (case, output, sign): maximize sign * f_j
            let jobs: Vec<(usize, usize, f64)> = cases
                .iter()
                .enumerate()
                .flat_map(|(k, c)| (0..c.outputs.len()).flat_map(move |j| [(k, j, 1.0), (k, j, -1.0)]))
                .collect();
            let run = |bayes: bool| -> (Vec<f64>, f64) {
                let t = Instant::now();
                let gaps: Vec<f64> = jobs
                    .par_iter()
                    .map(|&(k, j, sign)| {
                        let c = &cases[k];
                        let f = NetF64::from_net(&c.net);
                        let g = |x: &[f64]| sign * f.eval_all(x)[j];
                        let bx: InputBox = c.bx.clone();
                        let seed = (k * 64 + j * 2 + (sign > 0.0) as usize) as u64;
                        let found = if bayes {
                            maximize(g, &bx, &o, &mut env_rng(seed, 0xB1)).0
                        } else {
                            let mut rng = env_rng(seed, 0xB2);
                            (0..budget)
                                .map(|_| {
                                    let x: Vec<f64> =
                                        bx.iter().map(|(lo, hi)| lo + (hi - lo) * rng.random::<f64>()).collect();
                                    g(&x)
                                })
                                .fold(f64::NEG_INFINITY, f64::max)
                        };
                        let r = c.outputs[j];
                        let truth = if sign > 0.0 { r.max } else { -r.min };
                        truth - found
                    })
                    .collect();
                (gaps, t.elapsed().as_secs_f64())
            };
            let (rg, rs) = run(false);
            let (bg, bs) = run(true);
            let count = |g: &[f64]| {
                g.iter()
                    .zip(&jobs)
                    .filter(|(gap, &(k, j, sign))| {
                        let r = cases[k].outputs[j];
                        let truth = if sign > 0.0 { r.max } else { -r.min };
                        hit(truth - **gap, truth, tol)
                    })
                    .count()
            };
            let mean = |g: &[f64]| g.iter().sum::<f64>() / g.len().max(1) as f64;
            SearchComparison {
                budget,
                extremes: jobs.len(),
                random_hits: count(&rg),
                bayesopt_hits: count(&bg),
                random_mean_gap: mean(&rg),
                bayesopt_mean_gap: mean(&bg),
                random_s: rs,
                bayesopt_s: bs,
            }
        })
        .collect()
}
