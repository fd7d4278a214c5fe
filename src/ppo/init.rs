//! Weight initialization from our own seeded RNG (burn's generator is global, which would tie
//! results to thread scheduling): orthogonal weights with a gain, zero biases — the
//! SB3/CleanRL choice for PPO.

use crate::nn::{Dense, ReluNet};
use crate::seeds::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Initial bias of the Layer-M units: with only M units, a Layer-M that goes dead on every
/// state never recovers (no gradient reaches it); a positive bias starts every unit active.
pub const LAYER_M_BIAS_INIT: f32 = 0.5;

/// An MLP of `sizes` (`[in, h1, ..., out]`) in the IR: orthogonal weights with gain √2 on the
/// hidden layers and `head_gain` on the last, zero biases; the hidden layers ReLU when `relu`.
/// Draws from `rng` layer by layer, so every engine starts from the same weights.
pub fn mlp_ir(sizes: &[usize], head_gain: f64, relu: bool, rng: &mut Rng) -> ReluNet {
    let n = sizes.len() - 1;
    let layers = (0..n)
        .map(|k| {
            let gain = if k + 1 == n { head_gain } else { std::f64::consts::SQRT_2 };
            let w = orthogonal(rng, sizes[k + 1], sizes[k], gain);
            Dense::new(w, vec![0.0; sizes[k + 1]], relu && k + 1 < n).expect("a valid layer")
        })
        .collect();
    ReluNet::new(layers).expect("consecutive layers fit")
}

/// The actor's initial network: `obs -> hidden... -> [Layer-M] -> outputs`, the head small
/// (gain 0.01), Layer-M's biases at `LAYER_M_BIAS_INIT`.
pub fn actor_ir(obs_dim: usize, hidden: &[usize], layer_m: usize, outputs: usize, rng: &mut Rng) -> ReluNet {
    let mut sizes = vec![obs_dim];
    sizes.extend_from_slice(hidden);
    if layer_m > 0 {
        sizes.push(layer_m);
    }
    sizes.push(outputs);
    let net = mlp_ir(&sizes, 0.01, true, rng);
    if layer_m == 0 {
        return net;
    }
    let mut layers = net.layers().to_vec();
    let k = layers.len() - 2;
    let m = &layers[k];
    layers[k] = Dense::new(m.rows(), vec![LAYER_M_BIAS_INIT; layer_m], true).expect("a valid layer");
    ReluNet::new(layers).expect("consecutive layers fit")
}

/// The critic's initial network: `obs -> hidden... -> 1`, gain 1 on the head; tanh hidden
/// layers are written linear (as every critic in the IR).
pub fn critic_ir(obs_dim: usize, hidden: &[usize], tanh: bool, rng: &mut Rng) -> ReluNet {
    let mut sizes = vec![obs_dim];
    sizes.extend_from_slice(hidden);
    sizes.push(1);
    mlp_ir(&sizes, 1.0, !tanh, rng)
}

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
