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
