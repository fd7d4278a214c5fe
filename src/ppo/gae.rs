//! Generalized advantage estimation over a time-major rollout `[T × N]`.

/// Advantages and returns (`advantages + values`) for a rollout.
///
/// For step `t` of env `i` (index `t * n + i`):
/// `delta = r + gamma * (1 - terminated) * V(next) - V(s)` and
/// `A = delta + gamma * lambda * (1 - done) * A(t + 1)`, `done = terminated || truncated`.
/// `next_values[k]` is the value of the state that followed step `k`: the next state in the
/// episode, or, where the episode ended, its final observation — so a truncated episode is
/// bootstrapped from where it was cut, and a terminated one is not bootstrapped at all.
pub fn gae(
    n_envs: usize,
    rewards: &[f32],
    values: &[f32],
    next_values: &[f32],
    terminated: &[bool],
    truncated: &[bool],
    gamma: f32,
    lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let len = rewards.len();
    assert!(len % n_envs == 0, "rollout length is a multiple of n_envs");
    for arr in [values.len(), next_values.len(), terminated.len(), truncated.len(), advantages.len(), returns.len()] {
        assert_eq!(arr, len, "rollout buffers have one entry per step");
    }
    let steps = len / n_envs;
    for i in 0..n_envs {
        let mut next_adv = 0.0f32;
        for t in (0..steps).rev() {
            let k = t * n_envs + i;
            let not_term = if terminated[k] { 0.0 } else { 1.0 };
            let not_done = if terminated[k] || truncated[k] { 0.0 } else { 1.0 };
            let delta = rewards[k] + gamma * not_term * next_values[k] - values[k];
            next_adv = delta + gamma * lambda * not_done * next_adv;
            advantages[k] = next_adv;
            returns[k] = next_adv + values[k];
        }
    }
}
