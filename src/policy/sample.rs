//! Drawing actions: uniform over a space, from a categorical over logits, from a Gaussian.

use crate::envs::Space;
use crate::seeds::Rng;

/// A uniform-random action of `space`: `Some(index)`, or `None` with the vector written to `out`
/// (each dimension uniform between its bounds).
pub fn random_action(space: &Space, rng: &mut Rng, out: &mut [f32]) -> Option<i64> {
    use rand::RngExt;
    match space {
        Space::Discrete(n) => Some(rng.random_range(0..*n as i64)),
        Space::Box(b) => {
            for (c, (lo, hi)) in out.iter_mut().zip(b.low.iter().zip(&b.high)) {
                *c = lo + (hi - lo) * rng.random::<f32>();
            }
            None
        }
    }
}

/// Draw from softmax(logits); returns the action and its log-probability.
pub fn sample_categorical(logits: &[f32], rng: &mut Rng) -> (usize, f32) {
    use rand::RngExt;
    let max = logits.iter().fold(f32::NEG_INFINITY, |a, b| a.max(*b)) as f64;
    let z: f64 = logits.iter().map(|l| (*l as f64 - max).exp()).sum();
    let u: f64 = rng.random::<f64>() * z;
    let mut acc = 0.0;
    let mut a = logits.len() - 1;
    for (i, l) in logits.iter().enumerate() {
        acc += (*l as f64 - max).exp();
        if u < acc {
            a = i;
            break;
        }
    }
    (a, (logits[a] as f64 - max - z.ln()) as f32)
}

/// Draw `mean + exp(log_std) * N(0, 1)` per dimension into `out`; returns the log-probability.
pub fn sample_gaussian(mean: &[f32], log_std: &[f32], rng: &mut Rng, out: &mut [f32]) -> f32 {
    use rand_distr::{Distribution, StandardNormal};
    let mut logp = 0.0f64;
    for d in 0..mean.len() {
        let eps: f64 = StandardNormal.sample(rng);
        out[d] = (mean[d] as f64 + (log_std[d] as f64).exp() * eps) as f32;
        logp += -0.5 * eps * eps - log_std[d] as f64 - 0.5 * (2.0 * std::f64::consts::PI).ln();
    }
    logp as f32
}
