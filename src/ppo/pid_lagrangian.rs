//! The PID Lagrangian (Stooke, Achiam & Abbeel 2020, "Responsive Safety in Reinforcement
//! Learning by PID Lagrangian Methods"), as OmniSafe's `PIDLagrangian`
//! (`omnisafe/common/pid_lagrange.py`, its `CPPOPID` settings: `sum_norm` on, `diff_norm` off)
//! computes it. Once per update, from the mean episode cost `J` and the target `d`:
//! - the integral `I ← max(0, I + k_i (J − d))`, from `lagrangian_init`;
//! - the proportional error, an exponential moving average: `P ← α_p P + (1 − α_p)(J − d)`;
//! - the derivative from a smoothed cost `C ← α_d C + (1 − α_d) J`, against its value
//!   `d_delay` updates ago (0 before the first): `D = max(0, C − C_old)`;
//! - the multiplier `λ = max(0, k_p P + I + k_d D)` (0 before the first update). Under
//!   `sum_norm` the penalized advantage `(A_r − λ A_c) / (1 + λ)` is the normalization, and
//!   OmniSafe applies no `penalty_max`.
//!
//! The integral alone is a plain gradient ascent on λ at step `k_i`; the proportional term
//! answers a cost over the target at once, and the derivative term only pushes (it is clipped at
//! 0), against a cost that is rising — both damp the overshoot and oscillation of the integral
//! multiplier.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The controller's gains and smoothing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Updates between the smoothed costs whose difference is the derivative.
    pub d_delay: usize,
    /// The moving average's weight on the old proportional error ...
    pub delta_p_ema_alpha: f64,
    /// ... and on the old smoothed cost.
    pub delta_d_ema_alpha: f64,
}

/// The PID controller's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PidLagrangian {
    pub gains: PidGains,
    integral: f64,
    delta_p: f64,
    cost_d: f64,
    /// The smoothed costs of the last `d_delay` updates, oldest first (starting `[0]`).
    history: VecDeque<f64>,
}

impl PidLagrangian {
    /// A controller whose integral starts at `init`.
    pub fn new(gains: PidGains, init: f64) -> Self {
        let mut history = VecDeque::with_capacity(gains.d_delay.max(1));
        history.push_back(0.0);
        PidLagrangian { gains, integral: init.max(0.0), delta_p: 0.0, cost_d: 0.0, history }
    }

    /// One update from the mean episode cost against `target`; the new multiplier.
    pub fn update(&mut self, mean_episode_cost: f64, target: f64) -> f64 {
        let g = self.gains;
        let delta = mean_episode_cost - target;
        self.integral = (self.integral + delta * g.ki).max(0.0);
        self.delta_p = g.delta_p_ema_alpha * self.delta_p + (1.0 - g.delta_p_ema_alpha) * delta;
        self.cost_d = g.delta_d_ema_alpha * self.cost_d + (1.0 - g.delta_d_ema_alpha) * mean_episode_cost;
        let oldest = self.history.front().copied().unwrap_or(0.0);
        let derivative = (self.cost_d - oldest).max(0.0);
        if self.history.len() >= g.d_delay.max(1) {
            self.history.pop_front();
        }
        self.history.push_back(self.cost_d);
        (g.kp * self.delta_p + self.integral + g.kd * derivative).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_multiplier_follows_the_pid_law_worked_by_hand() {
        let gains =
            PidGains { kp: 0.1, ki: 0.01, kd: 0.01, d_delay: 2, delta_p_ema_alpha: 0.5, delta_d_ema_alpha: 0.5 };
        let mut pid = PidLagrangian::new(gains, 0.001);
        // J = 35 (δ = 10): I = 0.101, P = 5, C = 17.5 against 0: D = 17.5;
        // λ = 0.5 + 0.101 + 0.175
        // J = 15 (δ = −10): I = 0.001, P = −2.5, C = 16.25 against 0: D = 16.25;
        // λ = max(0, −0.25 + 0.001 + 0.1625) = 0
        // J = 15: I = 0 (clamped), P = −6.25, C = 15.625 against 17.5: D = 0; λ = 0
        // J = 45 (δ = 20): I = 0.2, P = 6.875, C = 30.3125 against 16.25 (two updates ago, not
        // the last one's 15.625): D = 14.0625; λ = 0.6875 + 0.2 + 0.140625
        let want = [0.776, 0.0, 0.0, 1.028125];
        for (j, w) in [35.0, 15.0, 15.0, 45.0].into_iter().zip(want) {
            let got = pid.update(j, 25.0);
            assert!((got - w).abs() < 1e-12, "J {j}: {got} != {w}");
        }
    }
}
