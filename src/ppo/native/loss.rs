//! PPO's losses over a minibatch and their gradients with respect to the networks' outputs
//! (and the log-std parameters), written out by hand: the clipped surrogate with an entropy
//! bonus for categorical, diagonal-Gaussian and gSDE policies, and the value MSE. The same
//! functions as `ppo::loss` computes in burn, which the tests hold these gradients against.

/// ln(2 pi) / 2.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// What a policy loss measured, before any step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PolicyStats {
    /// `-mean(min(r A, clip(r) A)) - ent_coef · entropy`.
    pub loss: f64,
    /// `mean((r - 1) - ln r)`.
    pub approx_kl: f64,
    pub entropy: f64,
    /// The share of ratios outside `[1 - clip, 1 + clip]`.
    pub clip_frac: f64,
}

/// The clipped surrogate's inputs of one minibatch.
pub struct Surrogate<'a> {
    pub old_logp: &'a [f32],
    pub adv: &'a [f32],
    pub clip: f64,
    pub ent_coef: f64,
}

impl Surrogate<'_> {
    /// For row `b` with log-probability `logp`: its surrogate term, and the gradient of the
    /// mean loss with respect to `logp`; the KL and clip statistics go into `stats`.
    fn row(&self, b: usize, logp: f64, rows: usize, stats: &mut PolicyStats) -> (f64, f64) {
        let log_ratio = logp - self.old_logp[b] as f64;
        let r = log_ratio.exp();
        let a = self.adv[b] as f64;
        let (s1, s2) = (r * a, r.clamp(1.0 - self.clip, 1.0 + self.clip) * a);
        stats.approx_kl += ((r - 1.0) - log_ratio) / rows as f64;
        stats.clip_frac += ((r - 1.0).abs() > self.clip) as u8 as f64 / rows as f64;
        // d min(s1, s2) / dr: the unclipped term's when it is the smaller (or they are equal),
        // else that of the clipped term, which is flat outside the clip range
        let d_logp = if s1 <= s2 { -a * r / rows as f64 } else { 0.0 };
        (s1.min(s2), d_logp)
    }
}

/// Categorical policy: `logits` `[rows × n]`, `actions` the indices (as f32). Writes the
/// gradient with respect to the logits into `d_logits`.
pub fn categorical(logits: &[f32], actions: &[f32], s: &Surrogate, d_logits: &mut [f32]) -> PolicyStats {
    let n = logits.len() / actions.len();
    let rows = actions.len();
    let mut stats = PolicyStats::default();
    let (mut surr, mut entropy) = (0.0, 0.0);
    for b in 0..rows {
        let l = &logits[b * n..(b + 1) * n];
        let max = l.iter().fold(f32::NEG_INFINITY, |m, v| m.max(*v)) as f64;
        let lse = max + l.iter().map(|v| (*v as f64 - max).exp()).sum::<f64>().ln();
        let h: f64 = -l.iter().map(|v| (*v as f64 - lse).exp() * (*v as f64 - lse)).sum::<f64>();
        let a = actions[b] as usize;
        let (term, d_logp) = s.row(b, l[a] as f64 - lse, rows, &mut stats);
        surr += term;
        entropy += h / rows as f64;
        let d = &mut d_logits[b * n..(b + 1) * n];
        for (j, (dj, v)) in d.iter_mut().zip(l).enumerate() {
            let lp = *v as f64 - lse;
            let p = lp.exp();
            let one_hot = (j == a) as u8 as f64;
            *dj = (d_logp * (one_hot - p) + s.ent_coef / rows as f64 * p * (lp + h)) as f32;
        }
    }
    stats.entropy = entropy;
    stats.loss = -surr / rows as f64 - s.ent_coef * entropy;
    stats
}

/// Diagonal Gaussian with state-independent `log_std` `[A]`: `means` and `actions` `[rows × A]`.
/// Writes the gradients with respect to the means and the log-stds.
pub fn gaussian(
    means: &[f32],
    log_std: &[f32],
    actions: &[f32],
    s: &Surrogate,
    d_means: &mut [f32],
    d_log_std: &mut [f32],
) -> PolicyStats {
    let ad = log_std.len();
    let rows = actions.len() / ad;
    let mut stats = PolicyStats::default();
    let mut surr = 0.0;
    let entropy = log_std.iter().map(|v| *v as f64).sum::<f64>() + ad as f64 * (0.5 + HALF_LN_2PI);
    // the entropy bonus: d(-ent_coef · Σ log_std) / d log_std
    d_log_std.fill(-s.ent_coef as f32);
    for b in 0..rows {
        let (mu, a) = (&means[b * ad..(b + 1) * ad], &actions[b * ad..(b + 1) * ad]);
        let mut logp = 0.0;
        for d in 0..ad {
            let z = (a[d] as f64 - mu[d] as f64) / (log_std[d] as f64).exp();
            logp += -0.5 * z * z - log_std[d] as f64 - HALF_LN_2PI;
        }
        let (term, d_logp) = s.row(b, logp, rows, &mut stats);
        surr += term;
        for d in 0..ad {
            let sigma = (log_std[d] as f64).exp();
            let z = (a[d] as f64 - mu[d] as f64) / sigma;
            d_means[b * ad + d] = (d_logp * z / sigma) as f32;
            d_log_std[d] += (d_logp * (z * z - 1.0)) as f32;
        }
    }
    stats.entropy = entropy;
    stats.loss = -surr / rows as f64 - s.ent_coef * entropy;
    stats
}

/// gSDE: the noise is `latent · Θ` with `Θ[j, a] ~ N(0, exp(log_std[j, a])²)`, so each state's
/// action is Gaussian around the means with variance `Σ_j latent_j² σ_ja² + eps`. `latent`
/// `[rows × L]` takes no gradient; `log_std` is `[L × A]` row-major.
#[allow(clippy::too_many_arguments)]
pub fn sde(
    means: &[f32],
    latent: &[f32],
    log_std: &[f32],
    actions: &[f32],
    eps: f64,
    s: &Surrogate,
    d_means: &mut [f32],
    d_log_std: &mut [f32],
) -> PolicyStats {
    let rows = s.adv.len();
    let ad = means.len() / rows;
    let l = latent.len() / rows;
    let var_theta: Vec<f64> = log_std.iter().map(|v| (2.0 * *v as f64).exp()).collect();
    let mut stats = PolicyStats::default();
    let (mut surr, mut entropy) = (0.0, 0.0);
    d_log_std.fill(0.0);
    for b in 0..rows {
        let phi = &latent[b * l..(b + 1) * l];
        let var = |d: usize| eps + (0..l).map(|j| (phi[j] as f64).powi(2) * var_theta[j * ad + d]).sum::<f64>();
        let mut logp = 0.0;
        for d in 0..ad {
            let (v, dev) = (var(d), actions[b * ad + d] as f64 - means[b * ad + d] as f64);
            logp += -0.5 * dev * dev / v - 0.5 * v.ln() - HALF_LN_2PI;
            entropy += (0.5 * v.ln() + 0.5 + HALF_LN_2PI) / rows as f64;
        }
        let (term, d_logp) = s.row(b, logp, rows, &mut stats);
        surr += term;
        for d in 0..ad {
            let (v, dev) = (var(d), actions[b * ad + d] as f64 - means[b * ad + d] as f64);
            d_means[b * ad + d] = (d_logp * dev / v) as f32;
            let d_var = d_logp * (0.5 * dev * dev / (v * v) - 0.5 / v) - s.ent_coef * 0.5 / v / rows as f64;
            for j in 0..l {
                d_log_std[j * ad + d] += (d_var * 2.0 * (phi[j] as f64).powi(2) * var_theta[j * ad + d]) as f32;
            }
        }
    }
    stats.entropy = entropy;
    stats.loss = -surr / rows as f64 - s.ent_coef * entropy;
    stats
}

/// The value loss `mean((v - ret)²)`; writes its gradient with respect to the values.
pub fn value(values: &[f32], returns: &[f32], d_values: &mut [f32]) -> f64 {
    let n = returns.len() as f64;
    let mut loss = 0.0;
    for ((d, v), r) in d_values.iter_mut().zip(values).zip(returns) {
        let e = *v as f64 - *r as f64;
        loss += e * e / n;
        *d = (2.0 * e / n) as f32;
    }
    loss
}
