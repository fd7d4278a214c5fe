//! `magnets bench search`: how often `random` and `bayesopt` find the true extremes of a
//! network over a box on the same budget (the paper's comparison), against reference extremes
//! from an exact solver — the big-M MILP cases of `tests/fixtures/verify_milp.json`.

use super::bayesopt::{maximize, BayesOptOptions};
use super::bounds::NetF64;
use super::{random_ranges, InputBox};
use crate::nn::ReluNet;
use crate::seeds;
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
            // (case, output, sign, true max of sign * f_j)
            let jobs: Vec<(usize, usize, f64, f64)> = cases
                .iter()
                .enumerate()
                .flat_map(|(k, c)| {
                    c.outputs.iter().enumerate().flat_map(move |(j, r)| [(k, j, 1.0, r.max), (k, j, -1.0, -r.min)])
                })
                .collect();
            // the largest value of sign * f_j each method finds, and the seconds it took
            let run = |bayes: bool| -> (Vec<f64>, f64) {
                let t = Instant::now();
                let found: Vec<f64> = jobs
                    .par_iter()
                    .map(|&(k, j, sign, _)| {
                        let c = &cases[k];
                        let bx: InputBox = c.bx.clone();
                        let seed = (k * 64 + j * 2 + (sign > 0.0) as usize) as u64;
                        if bayes {
                            let f = NetF64::from_net(&c.net);
                            maximize(
                                |x: &[f64]| sign * f.eval_all(x)[j],
                                &bx,
                                &o,
                                &mut seeds::stream(seed, seeds::SEARCH_BENCH),
                            )
                            .0
                        } else {
                            // `budget` uniform samples for this extreme
                            let r = &random_ranges(&c.net, &bx, budget, seed)[j];
                            if sign > 0.0 {
                                r.max
                            } else {
                                -r.min
                            }
                        }
                    })
                    .collect();
                (found, t.elapsed().as_secs_f64())
            };
            let (rf, rs) = run(false);
            let (bf, bs) = run(true);
            let hits = |f: &[f64]| f.iter().zip(&jobs).filter(|(v, job)| hit(**v, job.3, tol)).count();
            let mean_gap =
                |f: &[f64]| f.iter().zip(&jobs).map(|(v, job)| job.3 - v).sum::<f64>() / f.len().max(1) as f64;
            SearchComparison {
                budget,
                extremes: jobs.len(),
                random_hits: hits(&rf),
                bayesopt_hits: hits(&bf),
                random_mean_gap: mean_gap(&rf),
                bayesopt_mean_gap: mean_gap(&bf),
                random_s: rs,
                bayesopt_s: bs,
            }
        })
        .collect()
}
