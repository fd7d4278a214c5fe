//! PPO losses on burn tensors: log-probabilities, the clipped surrogate, the value loss.

use burn::tensor::activation::{log_softmax, softmax};
use burn::tensor::Tensor;

/// ln(2 pi) / 2.
const HALF_LN_2PI: f32 = 0.918_938_5;

/// Log-probabilities of taken actions (one-hot `[B, A]`) under logits `[B, A]`, and the mean entropy.
pub fn categorical_logp(logits: Tensor<2>, one_hot: Tensor<2>) -> (Tensor<1>, Tensor<1>) {
    let logp_all = log_softmax(logits.clone(), 1);
    let logp = (logp_all.clone() * one_hot).sum_dim(1).squeeze_dim::<1>(1);
    let entropy = (softmax(logits, 1) * logp_all).sum_dim(1).mean().neg();
    (logp, entropy)
}

/// Log-probabilities of actions `[B, A]` under a diagonal Gaussian (means `[B, A]`,
/// log-std `[A]`), and the entropy (state-independent).
pub fn gaussian_logp(means: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> (Tensor<1>, Tensor<1>) {
    let a = log_std.dims()[0];
    let ls = log_std.clone().unsqueeze_dim::<2>(0);
    let z = (actions - means) / ls.clone().exp();
    let per_dim = z.powi_scalar(2).mul_scalar(-0.5) - ls - HALF_LN_2PI;
    let logp = per_dim.sum_dim(1).squeeze_dim::<1>(1);
    let entropy = log_std.sum().add_scalar(a as f32 * (0.5 + HALF_LN_2PI));
    (logp, entropy)
}

/// gSDE: log-probabilities of actions `[B, A]` when the noise is `latent · Θ` with
/// `Θ[j, a] ~ N(0, exp(log_std[j, a])²)`: per state a diagonal Gaussian around the means with
/// variance `Σ_j latent_j² σ_ja² + 1e-6` (SB3's `StateDependentNoiseDistribution`, `full_std`);
/// `latent` is `[B, L]` (no gradient flows into it), `log_std` flat `[L * A]`, row-major. Also
/// the mean entropy over the batch.
pub fn sde_logp(means: Tensor<2>, latent: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> (Tensor<1>, Tensor<1>) {
    let [_, a] = means.dims();
    let l = latent.dims()[1];
    let var_theta = log_std.reshape([l, a]).mul_scalar(2.0).exp();
    let var = latent.detach().powi_scalar(2).matmul(var_theta).add_scalar(SDE_EPS);
    let log_sd = var.clone().log().mul_scalar(0.5);
    let per_dim = (actions - means).powi_scalar(2).div(var).mul_scalar(-0.5) - log_sd.clone() - HALF_LN_2PI;
    let logp = per_dim.sum_dim(1).squeeze_dim::<1>(1);
    let entropy = log_sd.add_scalar(0.5 + HALF_LN_2PI).sum_dim(1).mean();
    (logp, entropy)
}

/// Variance floor of the gSDE distribution (SB3's epsilon).
pub const SDE_EPS: f32 = 1e-6;

/// The clipped surrogate loss `-mean(min(r A, clip(r, 1-c, 1+c) A))` with `r = exp(logp - old)`;
/// also returns the approximate KL `mean((r - 1) - ln r)` and the fraction of clipped ratios.
pub fn clipped_surrogate(
    logp: Tensor<1>,
    old_logp: Tensor<1>,
    advantages: Tensor<1>,
    clip: f32,
) -> (Tensor<1>, Tensor<1>, Tensor<1>) {
    let log_ratio = logp - old_logp;
    let ratio = log_ratio.clone().exp();
    let surr1 = ratio.clone() * advantages.clone();
    let surr2 = ratio.clone().clamp(1.0 - clip, 1.0 + clip) * advantages;
    let loss = surr1.min_pair(surr2).mean().neg();
    let approx_kl = ((ratio.clone() - 1.0) - log_ratio).mean().detach();
    let clip_frac = (ratio - 1.0).abs().greater_elem(clip).float().mean().detach();
    (loss, approx_kl, clip_frac)
}

/// Mean squared error of values `[B, 1]` against returns `[B]`.
pub fn value_loss(values: Tensor<2>, returns: Tensor<1>) -> Tensor<1> {
    (values.squeeze_dim::<1>(1) - returns).powi_scalar(2).mean()
}
