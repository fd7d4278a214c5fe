//! Which of two scored policies to keep when choosing among candidates (model selection during
//! training, DAgger's rounds in distillation): by return, or on a task with a cost limit, by
//! feasibility first. A constrained RL policy is only as good as its cost on the episodes it is
//! judged on, and PPO-Lagrangian holds the *stochastic* training policy at the limit, not the
//! deterministic one that is kept and reported: picking by return alone keeps the policies whose
//! deterministic cost overshoots the limit most.

use super::EvalResult;

/// A candidate's selection score: its mean return and, on a task with costs, its mean cost.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Score {
    pub mean: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
}

impl From<&EvalResult> for Score {
    fn from(r: &EvalResult) -> Self {
        Score { mean: r.mean, cost: r.cost_mean }
    }
}

impl Score {
    /// Whether this score meets `cost_limit` (always, without a limit or a cost).
    pub fn feasible(&self, cost_limit: Option<f64>) -> bool {
        match (cost_limit, self.cost) {
            (Some(limit), Some(cost)) => cost <= limit,
            _ => true,
        }
    }

    /// Whether a candidate scoring `self` should replace one scoring `kept`. Without a cost
    /// limit: a higher return. With one: a candidate within the limit beats one over it; of two
    /// within it, the higher return; of two over it, the lower cost (the nearest to feasible).
    /// Ties keep the incumbent.
    pub fn beats(&self, kept: &Score, cost_limit: Option<f64>) -> bool {
        match (self.feasible(cost_limit), kept.feasible(cost_limit)) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.mean > kept.mean,
            (false, false) => self.cost.unwrap_or(f64::INFINITY) < kept.cost.unwrap_or(f64::INFINITY),
        }
    }

    /// "return 24.10" or "return 24.10, cost 21.30".
    pub fn describe(&self) -> String {
        match self.cost {
            Some(c) => format!("return {:.2}, cost {c:.2}", self.mean),
            None => format!("return {:.2}", self.mean),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(mean: f64, cost: f64) -> Score {
        Score { mean, cost: Some(cost) }
    }

    #[test]
    fn without_a_limit_the_higher_return_wins() {
        assert!(s(25.0, 40.0).beats(&s(24.0, 10.0), None));
        assert!(!s(24.0, 10.0).beats(&s(25.0, 40.0), None));
        let plain = |mean| Score { mean, cost: None };
        assert!(plain(2.0).beats(&plain(1.0), Some(25.0)));
        assert!(!plain(1.0).beats(&plain(1.0), Some(25.0)), "a tie keeps the incumbent");
    }

    #[test]
    fn with_a_limit_feasibility_comes_first() {
        let limit = Some(25.0);
        // within the limit beats over it, whatever the returns
        assert!(s(10.0, 25.0).beats(&s(30.0, 25.5), limit));
        assert!(!s(30.0, 25.5).beats(&s(10.0, 25.0), limit));
        // both within: the higher return
        assert!(s(24.0, 24.0).beats(&s(23.0, 5.0), limit));
        assert!(!s(23.0, 5.0).beats(&s(24.0, 24.0), limit));
        // both over: the lower cost, whatever the returns
        assert!(s(10.0, 26.0).beats(&s(30.0, 40.0), limit));
        assert!(!s(30.0, 40.0).beats(&s(10.0, 26.0), limit));
    }
}
