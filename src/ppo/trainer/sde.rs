//! gSDE (generalized state-dependent exploration, Raffin et al. 2022): the exploration noise is
//! `latent(s) · Θ`, with `latent` the actor's last hidden layer and `Θ` a noise matrix per env.

use super::Trainer;
use crate::nn::{ReluNet, Workspace};
use crate::ppo::loss::SDE_EPS;
use crate::seeds::Rng;

/// The actor cut before its head, with buffers: the body gives the latent features gSDE draws
/// its noise from, the head the action means.
pub(super) struct SdeNets {
    body: ReluNet,
    head: ReluNet,
    body_ws: Workspace,
    head_ws: Workspace,
    /// The latent features of the current state.
    pub latent: Vec<f32>,
}

impl SdeNets {
    /// Buffers for `(body, head)`.
    pub fn new((body, head): (ReluNet, ReluNet)) -> Self {
        let (body_ws, head_ws) = (body.workspace(), head.workspace());
        let latent = vec![0.0f32; body.out_dim()];
        SdeNets { body, head, body_ws, head_ws, latent }
    }

    /// The means of `obs` into `out`, keeping the latent features.
    pub fn forward(&mut self, obs: &[f32], out: &mut [f32]) {
        self.body.forward(obs, &mut self.body_ws, &mut self.latent);
        self.head.forward(&self.latent, &mut self.head_ws, out);
    }

    /// Fresh noise matrices `Θ ~ N(0, σ²)`, one `[L × A]` per env, into `theta`.
    pub fn resample(&self, log_std: &[f32], n_envs: usize, theta: &mut Vec<f32>, rng: &mut Rng) {
        let n = self.head.in_dim() * self.head.out_dim();
        theta.resize(n_envs * n, 0.0);
        for (j, th) in theta.iter_mut().enumerate() {
            let eps: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, rng);
            *th = ((log_std[j % n] as f64).exp() * eps) as f32;
        }
    }
}

impl Trainer {
    /// The actor in the IR cut before its head: (the features gSDE draws its noise from,
    /// the head).
    pub(super) fn sde_split(&self) -> (ReluNet, ReluNet) {
        let layers = self.learner.actor_ir().layers().to_vec();
        let (feat, rest) = layers.split_at(layers.len() - 1);
        (ReluNet::new(feat.to_vec()).expect("valid layers"), ReluNet::new(rest.to_vec()).expect("valid layers"))
    }

    /// gSDE's noise as a state-independent log-std per action dimension, for the policy file
    /// (whose stochastic use, e.g. the MAGNets dataset's stochastic episodes, draws diagonal
    /// Gaussian noise): `ln sqrt(mean over the last rollout's states of Σ_j latent_j² σ_ja²)`.
    pub(super) fn sde_effective_log_std(&self, log_std: &[f32]) -> Vec<f32> {
        let (body, head) = self.sde_split();
        let (l, ad, od) = (body.out_dim(), head.out_dim(), self.spec.obs_dim());
        let mut ws = body.workspace();
        let mut latent = vec![0.0f32; l];
        let mut var = vec![0.0f64; ad];
        let rows = self.buf.obs.len() / od;
        for o in self.buf.obs.chunks_exact(od) {
            body.forward(o, &mut ws, &mut latent);
            for (d, v) in var.iter_mut().enumerate() {
                *v += latent
                    .iter()
                    .enumerate()
                    .map(|(j, &z)| (z as f64).powi(2) * (2.0 * log_std[j * ad + d] as f64).exp())
                    .sum::<f64>();
            }
        }
        var.iter().map(|v| (0.5 * (v / rows.max(1) as f64 + SDE_EPS as f64).ln()) as f32).collect()
    }
}

/// gSDE: `action = mean + latent · Θ` into `out`; returns its log-probability under the
/// per-state Gaussian of `sde_logp` (variance `Σ_j latent_j² σ_ja² + 1e-6`). `theta` and
/// `log_std` are `[L × A]` row-major.
pub(super) fn sde_sample(mean: &[f32], latent: &[f32], theta: &[f32], log_std: &[f32], out: &mut [f32]) -> f32 {
    let ad = mean.len();
    let mut logp = 0.0f64;
    for d in 0..ad {
        let (mut noise, mut var) = (0.0f64, SDE_EPS as f64);
        for (j, &z) in latent.iter().enumerate() {
            let z = z as f64;
            noise += z * theta[j * ad + d] as f64;
            var += z * z * (2.0 * log_std[j * ad + d] as f64).exp();
        }
        out[d] = (mean[d] as f64 + noise) as f32;
        // the sample is read back as f32, as `sde_logp` will see it
        let dev = out[d] as f64 - mean[d] as f64;
        logp += -0.5 * dev * dev / var - 0.5 * var.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
    }
    logp as f32
}
