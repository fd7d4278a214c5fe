//! Adam as burn's `AdamConfig` computes it (β₁ 0.9, β₂ 0.999, ε scaled by the second bias
//! correction), over a list of parameter slices.

use serde::{Deserialize, Serialize};

/// Moments below this are flushed to zero: far below anything that moves a parameter (ε is
/// 1e-5), and above the subnormal range, where arithmetic is slow.
const TINY: f32 = 1e-30;

/// Adam's moments for a fixed list of parameter slices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    pub beta_1: f32,
    pub beta_2: f32,
    pub epsilon: f32,
    /// Steps taken.
    pub time: i32,
    pub moment_1: Vec<Vec<f32>>,
    pub moment_2: Vec<Vec<f32>>,
}

impl Adam {
    /// Zero moments for parameters of these lengths; ε as the trainer's burn optimizers use.
    pub fn new(lengths: impl Iterator<Item = usize>, epsilon: f32) -> Self {
        let zeros: Vec<Vec<f32>> = lengths.map(|n| vec![0.0; n]).collect();
        Adam { beta_1: 0.9, beta_2: 0.999, epsilon, time: 0, moment_1: zeros.clone(), moment_2: zeros }
    }

    /// One step: `p -= lr · m̂ / (√v̂ + ε)` for every parameter, with gradients `scale · g`.
    pub fn step<'p>(
        &mut self,
        lr: f64,
        scale: f32,
        params: impl Iterator<Item = &'p mut [f32]>,
        grads: impl Iterator<Item = &'p [f32]>,
    ) {
        self.time += 1;
        let (b1, b2) = (self.beta_1, self.beta_2);
        let bias2_sqrt = (1.0 - b2.powi(self.time)).sqrt();
        let factor = bias2_sqrt / (1.0 - b1.powi(self.time));
        let eps = self.epsilon * bias2_sqrt;
        let lr = lr as f32;
        for (((p, g), m), v) in params.zip(grads).zip(&mut self.moment_1).zip(&mut self.moment_2) {
            let n = p.len();
            let (g, m, v) = (&g[..n], &mut m[..n], &mut v[..n]);
            for i in 0..n {
                let gi = g[i] * scale;
                // moments that decay towards zero (a unit whose gradient has stopped) are
                // flushed once negligible: subnormal floats cost ~100x per operation
                let mi = m[i] * b1 + gi * (1.0 - b1);
                let vi = v[i] * b2 + gi * gi * (1.0 - b2);
                m[i] = if mi.abs() < TINY { 0.0 } else { mi };
                v[i] = if vi < TINY { 0.0 } else { vi };
                p[i] -= (m[i] * factor / (v[i].sqrt() + eps)) * lr;
            }
        }
    }
}
