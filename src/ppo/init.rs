//! Weight initialization from our own seeded RNG (burn's generator is global, which would tie
//! results to thread scheduling): orthogonal weights with a gain, zero biases — the
//! SB3/CleanRL choice for PPO.

use crate::seeds::Rng;
use rand_distr::{Distribution, StandardNormal};

/// An `out × in` matrix (row per output) with orthonormal rows or columns, times `gain`.
pub fn orthogonal(rng: &mut Rng, out_dim: usize, in_dim: usize, gain: f64) -> Vec<Vec<f32>> {
    let (rows, cols) = (out_dim.max(in_dim), out_dim.min(in_dim));
    // columns of a rows x cols Gaussian matrix, orthonormalized (modified Gram-Schmidt)
    let mut q: Vec<Vec<f64>> = (0..cols).map(|_| (0..rows).map(|_| StandardNormal.sample(rng)).collect()).collect();
    for j in 0..cols {
        for k in 0..j {
            let dot: f64 = (0..rows).map(|r| q[j][r] * q[k][r]).sum();
            for r in 0..rows {
                q[j][r] -= dot * q[k][r];
            }
        }
        let norm = q[j].iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
        q[j].iter_mut().for_each(|v| *v /= norm);
    }
    (0..out_dim)
        .map(|o| {
            (0..in_dim)
                .map(|i| {
                    // out >= in: W = Q (rows = out); out < in: W = Q^T (rows = in)
                    let v = if out_dim >= in_dim { q[i][o] } else { q[o][i] };
                    (v * gain) as f32
                })
                .collect()
        })
        .collect()
}
