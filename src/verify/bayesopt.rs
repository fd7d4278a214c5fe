//! `bayesopt` ranges: Gaussian-process Bayesian optimization of each output's maximum over a
//! box, and of the negated output's maximum for the minimum. Like `random`, a lower estimate of
//! the range (every value it reports was seen at a point of the box); unlike it, it spends its
//! evaluations where a GP says a new extreme is most likely (expected improvement).
//!
//! The GP is small and our own (a few hundred points at most, so dense Cholesky is cheap): an
//! isotropic squared-exponential or Matérn-5/2 kernel on the box scaled to the unit cube, on
//! standardized values, its length scale chosen by marginal likelihood over a fixed ladder at
//! every step; expected improvement maximized over random candidates plus candidates near the
//! best points seen.

use super::bounds::NetF64;
use super::{InputBox, Range};
use crate::nn::ReluNet;
use crate::seeds::{self, Rng};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Covariance function of the GP.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kernel {
    /// `exp(-r² / 2ℓ²)`: very smooth.
    Rbf,
    /// Matérn ν = 5/2: twice differentiable, the usual choice for BayesOpt.
    Matern52,
}

impl std::str::FromStr for Kernel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "rbf" => Ok(Kernel::Rbf),
            "matern52" => Ok(Kernel::Matern52),
            _ => Err(format!("unknown kernel '{s}' (rbf, matern52)")),
        }
    }
}

/// Settings of one BayesOpt search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BayesOptOptions {
    /// Evaluations per extreme (per output: `budget` for the max and `budget` for the min).
    pub budget: usize,
    /// Uniform random points before the GP takes over.
    pub initial: usize,
    pub kernel: Kernel,
    /// Candidates scored by expected improvement per step.
    pub candidates: usize,
}

impl Default for BayesOptOptions {
    fn default() -> Self {
        BayesOptOptions { budget: 50, initial: 10, kernel: Kernel::Matern52, candidates: 256 }
    }
}

impl BayesOptOptions {
    /// Check the settings; the message names the bad one.
    pub fn validate(&self) -> Result<(), String> {
        if self.budget == 0 || self.initial == 0 || self.candidates == 0 {
            return Err("bayesopt budget, initial and candidates must be at least 1".into());
        }
        if self.initial > self.budget {
            return Err(format!("bayesopt initial ({}) exceeds the budget ({})", self.initial, self.budget));
        }
        Ok(())
    }
}

/// Length scales (in unit-cube coordinates) the marginal likelihood chooses from.
const LENGTH_SCALES: [f64; 8] = [0.03, 0.06, 0.1, 0.17, 0.3, 0.5, 0.8, 1.3];
/// Noise variance added to the kernel diagonal (on standardized values): numerical jitter.
const JITTER: f64 = 1e-6;

/// Ranges of every output of `net` over `bx` by BayesOpt, `opts.budget` evaluations per extreme.
pub fn bayesopt_ranges(net: &ReluNet, bx: &InputBox, opts: &BayesOptOptions, seed: u64) -> Vec<Range> {
    let f = NetF64::from_net(net);
    let mut rng = seeds::stream(seed, seeds::BAYESOPT);
    (0..net.out_dim())
        .map(|j| {
            let (max, argmax) = maximize(|x| f.eval_all(x)[j], bx, opts, &mut rng);
            let (neg_min, argmin) = maximize(|x| -f.eval_all(x)[j], bx, opts, &mut rng);
            Range { min: -neg_min, max, argmin, argmax, exact: false }
        })
        .collect()
}

/// The largest value of `f` BayesOpt finds in `bx` with `opts.budget` evaluations, and where.
pub fn maximize(f: impl Fn(&[f64]) -> f64, bx: &InputBox, opts: &BayesOptOptions, rng: &mut Rng) -> (f64, Vec<f64>) {
    let d = bx.len();
    // clamped: lo + (hi - lo) * 1 may round past hi
    let to_box = |u: &[f64]| -> Vec<f64> {
        u.iter().zip(bx).map(|(u, (lo, hi))| (lo + (hi - lo) * u).clamp(*lo, *hi)).collect()
    };
    let mut xs: Vec<Vec<f64>> = Vec::with_capacity(opts.budget);
    let mut ys: Vec<f64> = Vec::with_capacity(opts.budget);
    let mut best = 0usize;
    let push = |u: Vec<f64>, xs: &mut Vec<Vec<f64>>, ys: &mut Vec<f64>, best: &mut usize| {
        let y = f(&to_box(&u));
        xs.push(u);
        ys.push(y);
        if y > ys[*best] {
            *best = ys.len() - 1;
        }
    };
    for _ in 0..opts.initial.min(opts.budget) {
        let u: Vec<f64> = (0..d).map(|_| rng.random::<f64>()).collect();
        push(u, &mut xs, &mut ys, &mut best);
    }
    let mut gp = Gp::default();
    while xs.len() < opts.budget {
        gp.fit(&xs, &ys, opts.kernel);
        let incumbent = gp.standardize(ys[best]);
        // candidates: uniform, and Gaussian steps around the three best points seen
        let mut order: Vec<usize> = (0..ys.len()).collect();
        order.sort_by(|a, b| ys[*b].total_cmp(&ys[*a]));
        let (mut best_u, mut best_ei) = (Vec::new(), f64::NEG_INFINITY);
        for c in 0..opts.candidates {
            let u: Vec<f64> = if c % 2 == 0 {
                (0..d).map(|_| rng.random::<f64>()).collect()
            } else {
                let centre = &xs[order[(c / 2) % order.len().min(3)]];
                let step = gp.length_scale * 0.5;
                centre
                    .iter()
                    .map(|v| {
                        let z: f64 = StandardNormal.sample(rng);
                        (v + step * z).clamp(0.0, 1.0)
                    })
                    .collect()
            };
            let ei = gp.expected_improvement(&u, incumbent);
            if ei > best_ei {
                best_ei = ei;
                best_u = u;
            }
        }
        push(best_u, &mut xs, &mut ys, &mut best);
    }
    (ys[best], to_box(&xs[best]))
}

/// A fitted GP on standardized values.
#[derive(Default)]
struct Gp {
    kernel: Option<Kernel>,
    length_scale: f64,
    xs: Vec<Vec<f64>>,
    mean: f64,
    scale: f64,
    /// Lower Cholesky factor of K + jitter, row-major n × n.
    chol: Vec<f64>,
    /// K⁻¹ y.
    alpha: Vec<f64>,
}

fn kernel(k: Kernel, a: &[f64], b: &[f64], l: f64) -> f64 {
    let r2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / (l * l);
    match k {
        Kernel::Rbf => (-0.5 * r2).exp(),
        Kernel::Matern52 => {
            let r = (5.0 * r2).sqrt();
            (1.0 + r + r * r / 3.0) * (-r).exp()
        }
    }
}

/// In-place Cholesky of an n × n symmetric positive definite matrix; false if it is not.
fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut s = a[j * n + j];
        for k in 0..j {
            s -= a[j * n + k] * a[j * n + k];
        }
        if s <= 0.0 || !s.is_finite() {
            return false;
        }
        let d = s.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
        for i in 0..j {
            a[i * n + j] = 0.0;
        }
    }
    true
}

/// Solve L z = b in place (L lower triangular, row-major).
fn forward_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solve Lᵀ z = b in place.
fn backward_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

impl Gp {
    /// Fit to `(xs, ys)`, choosing the length scale of largest marginal likelihood.
    fn fit(&mut self, xs: &[Vec<f64>], ys: &[f64], k: Kernel) {
        let n = xs.len();
        let mean = ys.iter().sum::<f64>() / n as f64;
        let var = ys.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n as f64;
        let scale = if var > 1e-24 { var.sqrt() } else { 1.0 };
        let y: Vec<f64> = ys.iter().map(|v| (v - mean) / scale).collect();
        let mut best: Option<(f64, f64, Vec<f64>, Vec<f64>)> = None;
        for &l in &LENGTH_SCALES {
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..=i {
                    let v = kernel(k, &xs[i], &xs[j], l) + if i == j { JITTER } else { 0.0 };
                    a[i * n + j] = v;
                    a[j * n + i] = v;
                }
            }
            if !cholesky(&mut a, n) {
                continue;
            }
            let mut alpha = y.clone();
            forward_solve(&a, n, &mut alpha);
            // log marginal likelihood = -½ yᵀK⁻¹y - Σ ln L_ii (constant dropped)
            let fit = -0.5 * alpha.iter().map(|v| v * v).sum::<f64>();
            let logdet: f64 = (0..n).map(|i| a[i * n + i].ln()).sum();
            let lml = fit - logdet;
            backward_solve(&a, n, &mut alpha);
            if best.as_ref().is_none_or(|b| lml > b.0) {
                best = Some((lml, l, a, alpha));
            }
        }
        // with the jitter a kernel matrix of distinct points always factors; if every length
        // scale failed (duplicate points), fall back to the shortest with more jitter
        let (_, l, chol, alpha) = best.unwrap_or_else(|| {
            let l = LENGTH_SCALES[0];
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    a[i * n + j] = kernel(k, &xs[i], &xs[j], l) + if i == j { 1e-3 } else { 0.0 };
                }
            }
            let ok = cholesky(&mut a, n);
            debug_assert!(ok);
            let mut alpha = y.clone();
            forward_solve(&a, n, &mut alpha);
            backward_solve(&a, n, &mut alpha);
            (0.0, l, a, alpha)
        });
        *self = Gp { kernel: Some(k), length_scale: l, xs: xs.to_vec(), mean, scale, chol, alpha };
    }

    fn standardize(&self, y: f64) -> f64 {
        (y - self.mean) / self.scale
    }

    /// Expected improvement over `incumbent` (standardized) at `u`.
    fn expected_improvement(&self, u: &[f64], incumbent: f64) -> f64 {
        let k = self.kernel.expect("fitted");
        let n = self.xs.len();
        let mut ks: Vec<f64> = self.xs.iter().map(|x| kernel(k, x, u, self.length_scale)).collect();
        let mu: f64 = ks.iter().zip(&self.alpha).map(|(a, b)| a * b).sum();
        forward_solve(&self.chol, n, &mut ks);
        let var = (1.0 + JITTER - ks.iter().map(|v| v * v).sum::<f64>()).max(1e-12);
        let sd = var.sqrt();
        let z = (mu - incumbent) / sd;
        (mu - incumbent) * normal_cdf(z) + sd * normal_pdf(z)
    }
}

fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Φ(z) from erfc (Numerical Recipes' Chebyshev fit, |error| < 1.2e-7 everywhere).
fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_known_values() {
        // erfc(0) = 1, erfc(1) = 0.157299207050285, erfc(-0.5) = 1.520499877813047
        for (x, want) in [(0.0, 1.0), (1.0, 0.157_299_207_050_285), (-0.5, 1.520_499_877_813_047)] {
            assert!((erfc(x) - want).abs() < 2e-7, "erfc({x}) = {}", erfc(x));
        }
    }

    #[test]
    fn the_gp_interpolates_its_points() {
        let xs = vec![vec![0.1, 0.2], vec![0.7, 0.4], vec![0.4, 0.9]];
        let ys = vec![1.0, -2.0, 0.5];
        let mut gp = Gp::default();
        gp.fit(&xs, &ys, Kernel::Matern52);
        for (x, y) in xs.iter().zip(&ys) {
            let k = Kernel::Matern52;
            let ks: Vec<f64> = gp.xs.iter().map(|p| kernel(k, p, x, gp.length_scale)).collect();
            let mu: f64 = ks.iter().zip(&gp.alpha).map(|(a, b)| a * b).sum();
            assert!((mu * gp.scale + gp.mean - y).abs() < 1e-3, "{mu} vs {y}");
        }
    }
}
