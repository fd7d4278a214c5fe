//! Running mean and variance of observations (parallel Welford, as SB3's RunningMeanStd).

use crate::nn::{Dense, ReluNet};
use serde::{Deserialize, Serialize};

/// Running per-dimension mean and variance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    /// Observations seen; infinite for fixed statistics (`from_bounds`). JSON has no infinity:
    /// it is written as `null` (as unbounded space limits are) and read back as infinity.
    #[serde(deserialize_with = "count_or_infinite")]
    pub count: f64,
}

/// A count, `null` standing for infinity (serde_json writes non-finite numbers as `null`).
fn count_or_infinite<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// Added to the variance before the square root.
pub const NORM_EPS: f64 = 1e-8;

impl RunningMeanStd {
    /// Mean 0, variance 1, and a tiny prior count (SB3's epsilon = 1e-4).
    pub fn new(dim: usize) -> Self {
        RunningMeanStd { mean: vec![0.0; dim], var: vec![1.0; dim], count: 1e-4 }
    }

    /// The fixed standardization of a box onto [-1, 1]: mean = midpoint, std = half-width
    /// (unbounded dimensions: mean 0, std 1).
    pub fn from_bounds(low: &[f32], high: &[f32]) -> Self {
        let (mut mean, mut var) = (Vec::new(), Vec::new());
        for (lo, hi) in low.iter().zip(high) {
            let (lo, hi) = (*lo as f64, *hi as f64);
            if lo.is_finite() && hi.is_finite() && hi > lo {
                mean.push((lo + hi) / 2.0);
                var.push(((hi - lo) / 2.0).powi(2) - NORM_EPS);
            } else {
                mean.push(0.0);
                var.push(1.0 - NORM_EPS);
            }
        }
        RunningMeanStd { mean, var, count: f64::INFINITY }
    }

    /// Fold a batch of rows `[n × dim]` into the statistics.
    pub fn update(&mut self, batch: &[f32]) {
        let dim = self.mean.len();
        let n = batch.len() / dim;
        if n == 0 {
            return;
        }
        for d in 0..dim {
            let col = batch.iter().skip(d).step_by(dim).map(|v| *v as f64);
            let bmean = col.clone().sum::<f64>() / n as f64;
            let bvar = col.map(|v| (v - bmean).powi(2)).sum::<f64>() / n as f64;
            let delta = bmean - self.mean[d];
            let tot = self.count + n as f64;
            let m2 = self.var[d] * self.count + bvar * n as f64 + delta * delta * self.count * n as f64 / tot;
            self.mean[d] += delta * n as f64 / tot;
            self.var[d] = m2 / tot;
        }
        self.count += n as f64;
    }

    /// Standard deviation used for normalization, per dimension.
    pub fn std(&self) -> Vec<f64> {
        self.var.iter().map(|v| (v + NORM_EPS).sqrt()).collect()
    }

    /// Normalize `x` in place: `(x - mean) / std`.
    pub fn normalize(&self, x: &mut [f32], std: &[f64]) {
        let dim = self.mean.len();
        for (k, v) in x.iter_mut().enumerate() {
            let d = k % dim;
            *v = ((*v as f64 - self.mean[d]) / std[d]) as f32;
        }
    }
}

/// `net` (which reads normalized inputs) with the normalization `(x - mean) / std` folded into
/// its first layer, so that it reads raw inputs: `w' = w / std`, `b' = b - Σ w' mean`, in f64.
pub fn fold_into(net: &ReluNet, mean: &[f64], std: &[f64]) -> ReluNet {
    let mut layers = net.layers().to_vec();
    let first = &layers[0];
    let mut rows: Vec<Vec<f64>> = first.rows().iter().map(|r| r.iter().map(|v| *v as f64).collect()).collect();
    let mut bias: Vec<f64> = first.biases().iter().map(|v| *v as f64).collect();
    for (row, bo) in rows.iter_mut().zip(bias.iter_mut()) {
        for i in 0..row.len() {
            row[i] /= std[i];
            *bo -= row[i] * mean[i];
        }
    }
    let rows32 = rows.iter().map(|r| r.iter().map(|v| *v as f32).collect()).collect();
    layers[0] = Dense::new(rows32, bias.iter().map(|v| *v as f32).collect(), first.relu).expect("a finite layer");
    ReluNet::new(layers).expect("consecutive layers fit")
}
