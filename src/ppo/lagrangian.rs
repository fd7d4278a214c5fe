//! PPO-Lagrangian's parts besides PPO: the Lagrange multiplier, the cost critic and the cost
//! side of the rollout, as OmniSafe's `PPOLag` (`omnisafe/common/lagrange.py`,
//! `algorithms/on_policy/naive_lagrange/ppo_lag.py`) computes them:
//! - the multiplier λ ≥ 0 is one parameter trained by Adam (torch's: β 0.9 / 0.999, ε 1e-8) on
//!   the loss `−λ (J_c − cost_limit)`, `J_c` the mean cost of the episodes that ended in the
//!   rollout, once per update before the policy steps, then clamped at 0; or, with
//!   `lagrangian = "pid"`, the output of a PID controller on `J_c − cost_limit`
//!   (`super::pid_lagrangian`, OmniSafe's `CPPOPID`);
//! - the cost critic is a second value network (the critic's shape) regressed on the cost
//!   returns; cost advantages come from GAE over the costs with the reward's γ and λ;
//! - the policy's advantage is `(A_r − λ A_c) / (1 + λ)`, with `A_r` standardized and `A_c`
//!   centred over the whole rollout (OmniSafe's buffer), and not normalized again per minibatch.

use super::native::{Adam, Hidden, NativeCritic};
use super::pid_lagrangian::{PidGains, PidLagrangian};
use crate::nn::ReluNet;
use serde::{Deserialize, Serialize};

/// torch.optim.Adam's ε, for the multiplier.
const LAGRANGE_EPS: f64 = 1e-8;

/// The Lagrange multiplier and its Adam state (or its PID controller).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lagrange {
    /// λ, never negative.
    pub value: f64,
    pub lr: f64,
    /// The mean episode cost the multiplier steers toward.
    pub cost_limit: f64,
    moment_1: f64,
    moment_2: f64,
    steps: i32,
    /// `lagrangian = "pid"`: the controller that sets λ instead of Adam.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pid: Option<PidLagrangian>,
}

impl Lagrange {
    /// λ starting at `init`, stepped by Adam at `lr`.
    pub fn new(init: f64, lr: f64, cost_limit: f64) -> Self {
        Lagrange { value: init.max(0.0), lr, cost_limit, moment_1: 0.0, moment_2: 0.0, steps: 0, pid: None }
    }

    /// λ set by a PID controller whose integral starts at `init`; λ is 0 until the first
    /// update, as OmniSafe's.
    pub fn pid(gains: PidGains, init: f64, cost_limit: f64) -> Self {
        Lagrange { value: 0.0, pid: Some(PidLagrangian::new(gains, init)), ..Lagrange::new(init, 0.0, cost_limit) }
    }

    /// One update from the mean episode cost: the PID controller's, or one Adam step on
    /// `−λ (mean_episode_cost − cost_limit)`, then λ clamped at 0.
    pub fn update(&mut self, mean_episode_cost: f64) {
        if let Some(pid) = &mut self.pid {
            self.value = pid.update(mean_episode_cost, self.cost_limit);
            return;
        }
        let grad = -(mean_episode_cost - self.cost_limit);
        self.steps += 1;
        let (b1, b2) = (0.9f64, 0.999f64);
        self.moment_1 = b1 * self.moment_1 + (1.0 - b1) * grad;
        self.moment_2 = b2 * self.moment_2 + (1.0 - b2) * grad * grad;
        let m_hat = self.moment_1 / (1.0 - b1.powi(self.steps));
        let v_hat = self.moment_2 / (1.0 - b2.powi(self.steps));
        self.value = (self.value - self.lr * m_hat / (v_hat.sqrt() + LAGRANGE_EPS)).max(0.0);
    }
}

/// The cost side of a PPO-Lagrangian run: the multiplier, the cost critic, and the rollout's
/// cost buffers (time-major `[T × N]`, as the rollout's).
pub struct CostLearner {
    pub lagrange: Lagrange,
    pub critic: NativeCritic,
    /// Whether the critic's hidden layers are tanh (for the rollout's copy of it).
    pub tanh: bool,
    pub costs: Vec<f32>,
    pub values: Vec<f32>,
    pub next_values: Vec<f32>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

/// What a checkpoint keeps of a PPO-Lagrangian run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CostLearnerState {
    pub lagrange: Lagrange,
    pub critic: ReluNet,
    pub adam: Adam,
}

impl CostLearner {
    /// The cost side for rollouts of `n` steps: a fresh (or checkpointed) critic.
    pub fn new(lagrange: Lagrange, critic: &ReluNet, tanh: bool, adam: Option<Adam>, n: usize) -> Self {
        let hidden = if tanh { Hidden::Tanh } else { Hidden::Relu };
        CostLearner {
            lagrange,
            critic: NativeCritic::new(critic, hidden, adam),
            tanh,
            costs: vec![0.0; n],
            values: vec![0.0; n],
            next_values: vec![0.0; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
        }
    }

    /// What a checkpoint keeps.
    pub fn state(&self) -> CostLearnerState {
        CostLearnerState {
            lagrange: self.lagrange.clone(),
            critic: self.critic.to_ir(),
            adam: self.critic.adam().clone(),
        }
    }

    /// The policy's advantages from the reward's (`reward_adv`, replaced in place):
    /// `(std(A_r) − λ centred(A_c)) / (1 + λ)` over the whole rollout.
    pub fn penalize(&self, reward_adv: &mut [f32]) {
        let (mr, sr) = mean_std(reward_adv);
        let (mc, _) = mean_std(&self.advantages);
        let lambda = self.lagrange.value;
        for (a, c) in reward_adv.iter_mut().zip(&self.advantages) {
            let ar = (*a as f64 - mr) / (sr + 1e-8);
            let ac = *c as f64 - mc;
            *a = ((ar - lambda * ac) / (1.0 + lambda)) as f32;
        }
    }
}

/// Mean and population standard deviation, as OmniSafe's `dist_statistics_scalar`.
fn mean_std(v: &[f32]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().map(|x| *x as f64).sum::<f64>() / n;
    let var = v.iter().map(|x| (*x as f64 - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_multiplier_moves_by_about_its_learning_rate_toward_the_limit() {
        // Adam's first steps move a scalar by ~lr whatever the gradient's size
        let mut l = Lagrange::new(0.001, 0.035, 25.0);
        l.update(60.0);
        assert!((l.value - (0.001 + 0.035)).abs() < 1e-9, "{}", l.value);
        l.update(60.0);
        assert!((l.value - (0.001 + 0.070)).abs() < 1e-9, "{}", l.value);
        // below the limit it falls, and stops at 0
        for _ in 0..10 {
            l.update(0.0);
        }
        assert_eq!(l.value, 0.0);
    }

    #[test]
    fn the_penalized_advantage_is_omnisafes() {
        let net = ReluNet::new(vec![crate::nn::Dense::new(vec![vec![0.0]], vec![0.0], false).unwrap()]).unwrap();
        let mut c = CostLearner::new(Lagrange::new(1.0, 0.035, 25.0), &net, false, None, 4);
        c.advantages.copy_from_slice(&[1.0, 1.0, 3.0, 3.0]);
        let mut adv = [0.0f32, 2.0, 0.0, 2.0];
        c.penalize(&mut adv);
        // A_r standardized: -1, 1, -1, 1; A_c centred: -1, -1, 1, 1; λ = 1: (A_r - A_c) / 2
        let want = [0.0, 1.0, -1.0, 0.0];
        for (a, w) in adv.iter().zip(want) {
            assert!((*a as f64 - w).abs() < 1e-6, "{adv:?}");
        }
    }
}
