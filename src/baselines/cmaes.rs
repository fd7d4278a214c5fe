//! CMA-ES (Hansen 2016, "The CMA Evolution Strategy: A Tutorial", the default (μ/μ_w, λ)
//! strategy with rank-one and rank-μ updates and cumulative step-size adaptation): PIRL's
//! tuner of a program's guard constants, whose loss is piecewise constant in them (a guard
//! moves states between leaves), where gradients do not exist and BayesOpt's kernels assume
//! smoothness. Each generation's candidates are evaluated in parallel.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// The best point found and its loss.
#[derive(Clone, Debug)]
pub struct Minimum {
    pub x: Vec<f64>,
    pub loss: f64,
    pub evaluations: usize,
}

/// Minimize `loss` from `start` with initial step `sigma`, for `generations` generations of
/// the default population size `4 + ⌊3 ln n⌋` (at least `min_population`).
pub fn minimize(
    loss: &(dyn Fn(&[f64]) -> f64 + Sync),
    start: &[f64],
    sigma: f64,
    generations: usize,
    min_population: usize,
    rng: &mut crate::seeds::Rng,
) -> Minimum {
    let n = start.len();
    let nf = n as f64;
    let lambda = (4 + (3.0 * nf.ln()).floor() as usize).max(min_population);
    let mu = lambda / 2;
    let raw: Vec<f64> = (0..mu).map(|i| (mu as f64 + 0.5).ln() - ((i + 1) as f64).ln()).collect();
    let sum: f64 = raw.iter().sum();
    let w: Vec<f64> = raw.iter().map(|v| v / sum).collect();
    let mu_eff = 1.0 / w.iter().map(|v| v * v).sum::<f64>();
    let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
    let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
    let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
    let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
    let c_mu = (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
    let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));

    let mut mean = DVector::from_column_slice(start);
    let mut sigma = sigma;
    let mut cov = DMatrix::<f64>::identity(n, n);
    let (mut p_sigma, mut p_c) = (DVector::<f64>::zeros(n), DVector::<f64>::zeros(n));
    let mut best = Minimum { x: start.to_vec(), loss: loss(start), evaluations: 1 };
    for generation in 0..generations {
        let eig = SymmetricEigen::new(cov.clone());
        let d: DVector<f64> = eig.eigenvalues.map(|v| v.max(1e-20).sqrt());
        let b = eig.eigenvectors;
        let ys: Vec<DVector<f64>> = (0..lambda)
            .map(|_| {
                let z = DVector::<f64>::from_fn(n, |_, _| StandardNormal.sample(rng));
                &b * z.component_mul(&d)
            })
            .collect();
        let xs: Vec<Vec<f64>> = ys.iter().map(|y| (&mean + y * sigma).as_slice().to_vec()).collect();
        let losses: Vec<f64> = xs.par_iter().map(|x| loss(x)).collect();
        best.evaluations += lambda;
        let mut order: Vec<usize> = (0..lambda).collect();
        order.sort_by(|a, b| losses[*a].total_cmp(&losses[*b]));
        if losses[order[0]] < best.loss {
            best.loss = losses[order[0]];
            best.x = xs[order[0]].clone();
        }
        let y_w: DVector<f64> = order[..mu].iter().zip(&w).map(|(k, wi)| &ys[*k] * *wi).sum();
        mean += &y_w * sigma;
        // C^(-1/2) y_w = B D^-1 B^T y_w
        let c_inv_half_y = &b * (b.transpose() * &y_w).component_div(&d);
        p_sigma = &p_sigma * (1.0 - c_sigma) + c_inv_half_y * (c_sigma * (2.0 - c_sigma) * mu_eff).sqrt();
        let norm = p_sigma.norm();
        let h_sigma =
            norm / (1.0 - (1.0 - c_sigma).powi(2 * (generation as i32 + 1))).sqrt() / chi_n < 1.4 + 2.0 / (nf + 1.0);
        let h = if h_sigma { 1.0 } else { 0.0 };
        p_c = &p_c * (1.0 - c_c) + &y_w * (h * (c_c * (2.0 - c_c) * mu_eff).sqrt());
        let rank_mu: DMatrix<f64> = order[..mu].iter().zip(&w).map(|(k, wi)| &ys[*k] * ys[*k].transpose() * *wi).sum();
        cov = &cov * (1.0 - c_1 - c_mu)
            + (&p_c * p_c.transpose() + &cov * ((1.0 - h) * c_c * (2.0 - c_c))) * c_1
            + rank_mu * c_mu;
        cov = (&cov + cov.transpose()) * 0.5;
        sigma *= ((c_sigma / d_sigma) * (norm / chi_n - 1.0)).exp();
        if !sigma.is_finite() || sigma < 1e-12 {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_rotated_ellipsoid() {
        // f(x) = Σ 10^(i/(n-1)·3) (R x - c)_i², minimum 0 at x = R^T c: needs the covariance
        let n = 5;
        let c: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let f = |x: &[f64]| -> f64 {
            (0..n)
                .map(|i| {
                    // a fixed rotation: mix neighbours
                    let r = (x[i] + x[(i + 1) % n]) / 2f64.sqrt();
                    10f64.powf(3.0 * i as f64 / (n - 1) as f64) * (r - c[i]).powi(2)
                })
                .sum()
        };
        let mut rng = crate::seeds::stream(1, 0);
        let m = minimize(&f, &vec![0.0; n], 1.0, 400, 0, &mut rng);
        assert!(m.loss < 1e-8, "loss {}", m.loss);
    }
}
