//! VIPER (Bastani, Pu and Solar-Lezama 2018, "Verifiable Reinforcement Learning via Policy
//! Extraction"): DAgger over a teacher into CART trees, each fit on states drawn from the
//! dataset with probability proportional to the state's weight — how much it costs there to
//! act wrongly — and the round whose tree returns most on held-out episodes kept (the one
//! DAgger loop, `imitate::dagger`: ties keep the earlier round).
//!
//! The weight. VIPER's is `V(s) − min_a Q(s, a)` from the teacher's Q-function. A PPO
//! teacher has no Q-function in its policy file (the critic stays behind; an imported ONNX
//! network is only the actor), but the spread of its outputs is the same quantity in its own
//! units: for logits, `max_a log π(a|s) − min_a log π(a|s) = max_a z_a − min_a z_a` (the
//! log-softmax's constant cancels), how much more the teacher prefers its action to the worst
//! one; for a DQN's Q-values it is exactly VIPER's `max_a Q − min_a Q`. So the weight is
//! `max − min` of the teacher's outputs — cheap (no rollouts per state, where Monte-Carlo Q
//! estimates would cost |A| episodes a state) and defined for every discrete teacher. A
//! continuous teacher has no finite action set to take the worst of (a Gaussian's log-density
//! spread over the box measures where the mean sits, not what is at stake): its states weigh
//! the same, and the tree is a regression tree of the clipped means.

use super::cart::{self, CartOptions, Targets};
use super::{teacher_outputs, tree_policy, BaselineError, Fitted, Round, ViperConfig};
use crate::envs::{make, Space};
use crate::imitate::{dagger, fidelity, record, Labelled};
use crate::policy::{evaluate, PolicyFile, PolicyKind, Score};
use crate::seeds::{self, SELECTION_SEED};
use rand::RngExt;

/// VIPER's weight of each state from its teacher outputs (`width` per state).
fn weights(outputs: &[f32], width: usize, discrete: bool) -> Vec<f64> {
    outputs
        .chunks(width)
        .map(|o| {
            if !discrete {
                return 1.0;
            }
            let (lo, hi) = o.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
            (hi - lo) as f64
        })
        .collect()
}

/// Draw `n` row indices with probability proportional to `w` (with replacement).
fn resample(w: &[f64], n: usize, rng: &mut seeds::Rng) -> Vec<usize> {
    let mut cumulative = Vec::with_capacity(w.len());
    let mut total = 0.0;
    for v in w {
        total += v.max(0.0);
        cumulative.push(total);
    }
    if total <= 0.0 {
        return (0..w.len()).collect();
    }
    (0..n)
        .map(|_| {
            let u = rng.random::<f64>() * total;
            cumulative.partition_point(|c| *c <= u).min(w.len() - 1)
        })
        .collect()
}

/// Fit one tree on the rows `idx` of `data`.
fn fit_tree(
    data: &Labelled,
    idx: &[usize],
    discrete: Option<usize>,
    opts: &CartOptions,
) -> (crate::nn::DecisionTree, f64) {
    let sd = data.state_dim;
    let ad = data.action_dim;
    let states: Vec<f32> = idx.iter().flat_map(|k| data.states[k * sd..(k + 1) * sd].iter().copied()).collect();
    let values: Vec<f32> = idx.iter().flat_map(|k| data.actions[k * ad..(k + 1) * ad].iter().copied()).collect();
    let tree = match discrete {
        Some(n) => {
            let labels: Vec<usize> = values.iter().map(|a| *a as usize).collect();
            cart::fit(&states, sd, &Targets::Classes { labels: &labels, n }, opts)
        }
        None => cart::fit(&states, sd, &Targets::Values { values: &values, dim: ad }, opts),
    };
    // the fit's loss on the drawn states: error rate, or mean squared error of the means
    let mut out = vec![0.0f32; tree.out_dim()];
    let mut loss = 0.0;
    for (r, k) in idx.iter().enumerate() {
        tree.forward(&states[r * sd..(r + 1) * sd], &mut out);
        loss += match discrete {
            Some(_) => f64::from(crate::policy::argmax(&out) as f32 != data.actions[*k]),
            None => out.iter().zip(&values[r * ad..(r + 1) * ad]).map(|(a, b)| ((a - b) as f64).powi(2)).sum(),
        };
    }
    (tree, loss / idx.len().max(1) as f64)
}

/// VIPER over `teacher` in `env_id`; `on_round(round, rounds)` reports progress.
pub fn viper(
    teacher: &PolicyFile,
    env_id: &str,
    cfg: &ViperConfig,
    seed: u64,
    mut on_round: impl FnMut(usize, usize),
) -> Result<Fitted, BaselineError> {
    cfg.validate().map_err(BaselineError::Config)?;
    let spec = make(env_id)?.spec().clone();
    let (discrete, action_dim) = match &spec.action_space {
        Space::Discrete(n) => (Some(*n), 1),
        Space::Box(b) => (None, b.dim()),
    };
    let opts = CartOptions { max_depth: cfg.max_depth, min_samples_leaf: cfg.min_samples_leaf };
    let mut rng = seeds::stream(seed, seeds::VIPER);
    let mut teacher_run = teacher.runner();
    let mut data = Labelled { state_dim: spec.obs_dim(), action_dim, ..Default::default() };
    let (mut outputs, mut w) = (Vec::new(), Vec::new());
    let width = teacher.out_dim();
    let mut rounds = Vec::new();
    let kept = dagger(&cfg.dagger_schedule(seed), None, |r, eps, driver: Option<&PolicyFile>| {
        on_round(r, cfg.rounds);
        record(env_id, driver.unwrap_or(teacher), &mut teacher_run, eps.count, eps.first_seed, &mut data)?;
        let from = outputs.len() / width;
        teacher_outputs(teacher, &data, from, &mut outputs);
        w.extend(weights(&outputs[from * width..], width, discrete.is_some()));
        // VIPER draws min(max_samples, states of positive weight) states
        let positive = w.iter().filter(|v| **v > 0.0).count();
        let idx = resample(&w, cfg.max_states.min(positive.max(1)), &mut rng);
        let (tree, loss) = fit_tree(&data, &idx, discrete, &opts);
        let (nodes, constants) = (tree.num_nodes(), tree.num_constants());
        let policy = tree_policy(tree, teacher, PolicyKind::Viper);
        let selection = Score::from(&evaluate(&policy, env_id, cfg.select_episodes, SELECTION_SEED)?);
        rounds.push(Round { states: data.len(), selection_return: selection.mean, nodes, constants, loss });
        Ok::<_, BaselineError>((policy, selection))
    })?;
    let (policy, kept) = (kept.candidate, kept.round);
    let fidelity = fidelity(&policy, &data);
    Ok(Fitted { policy, rounds, kept, fidelity })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_the_spread_of_the_outputs() {
        let w = weights(&[0.0, 2.0, -1.0, 5.0, 5.0, 5.0], 3, true);
        assert_eq!(w, vec![3.0, 0.0]);
        assert_eq!(weights(&[0.3, -0.2], 1, false), vec![1.0, 1.0]);
    }

    #[test]
    fn resampling_follows_the_weights() {
        let mut rng = seeds::stream(3, seeds::VIPER);
        let idx = resample(&[1.0, 0.0, 3.0], 40_000, &mut rng);
        let count = |i| idx.iter().filter(|k| **k == i).count() as f64 / 40_000.0;
        assert_eq!(count(1), 0.0, "a state of weight 0 is never drawn");
        assert!((count(2) - 0.75).abs() < 0.01, "{}", count(2));
    }
}
