//! Which of two scored policies to keep when choosing among candidates (model selection during
//! training, DAgger's rounds in distillation): by return, or on a task with a cost limit, by
//! feasibility first. A constrained RL policy is only as good as its cost on the episodes it is
//! judged on, and PPO-Lagrangian holds the *stochastic* training policy at the limit, not the
//! deterministic one that is kept and reported: picking by return alone keeps the policies whose
//! deterministic cost overshoots the limit most. An episode's cost is noisy (on PointGoal1 its
//! standard deviation is about the limit itself), and the best of many candidates that look
//! within the limit is the one whose cost was most underestimated, so a candidate counts as
//! within the limit when its mean cost *plus one standard error* is.

use super::EvalResult;

/// A candidate's selection score: its mean return and, on a task with costs, its mean episode
/// cost and that mean's standard error.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Score {
    pub mean: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_se: Option<f64>,
}

impl From<&EvalResult> for Score {
    fn from(r: &EvalResult) -> Self {
        let se = r.cost_std.map(|s| s / (r.episodes.max(1) as f64).sqrt());
        Score { mean: r.mean, cost: r.cost_mean, cost_se: se }
    }
}

impl Score {
    /// The mean cost plus one standard error (infinite without a cost).
    pub fn cost_bound(&self) -> f64 {
        self.cost.map_or(f64::INFINITY, |c| c + self.cost_se.unwrap_or(0.0))
    }

    /// Whether this score meets `cost_limit`: its cost bound within it (always, without a
    /// limit or a cost).
    pub fn feasible(&self, cost_limit: Option<f64>) -> bool {
        match (cost_limit, self.cost) {
            (Some(limit), Some(_)) => self.cost_bound() <= limit,
            _ => true,
        }
    }

    /// Whether a candidate scoring `self` should replace one scoring `kept`. Without a cost
    /// limit: a higher return. With one: a candidate within the limit beats one over it; of two
    /// within it, the higher return; of two over it, the lower cost bound (the nearest to
    /// feasible). Ties keep the incumbent.
    pub fn beats(&self, kept: &Score, cost_limit: Option<f64>) -> bool {
        self.ranks_above(kept, |s| s.feasible(cost_limit))
    }

    /// Whether this score ranks above `other` when the scores that pass `within` come first:
    /// of two that pass, the higher return; of two that do not, the lower cost bound.
    fn ranks_above(&self, other: &Score, within: impl Fn(&Score) -> bool) -> bool {
        match (within(self), within(other)) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.mean > other.mean,
            (false, false) => self.cost_bound() < other.cost_bound(),
        }
    }

    /// Whether this score's cost could be within `cost_limit`: its mean cost *minus* one
    /// standard error within it (always, without a limit or a cost). What makes a training
    /// candidate worth scoring again on more episodes (`ppo.select_finalists`).
    pub fn plausibly_feasible(&self, cost_limit: Option<f64>) -> bool {
        match (cost_limit, self.cost) {
            (Some(limit), Some(c)) => c - self.cost_se.unwrap_or(0.0) <= limit,
            _ => true,
        }
    }

    /// Whether this candidate ranks above `other` for a place among the finalists: plausibly
    /// within the limit before not; of two plausibly within it, the higher return; of two not,
    /// the lower cost bound. Looser than [`Score::beats`] on purpose: a candidate whose few
    /// screening episodes read a little over the limit gets its second look.
    pub fn outranks_as_finalist(&self, other: &Score, cost_limit: Option<f64>) -> bool {
        self.ranks_above(other, |s| s.plausibly_feasible(cost_limit))
    }

    /// "return 24.10" or "return 24.10, cost 21.30 ± 2.20" (± one standard error).
    pub fn describe(&self) -> String {
        match self.cost {
            Some(c) => format!("return {:.2}, cost {c:.2} ± {:.2}", self.mean, self.cost_se.unwrap_or(0.0)),
            None => format!("return {:.2}", self.mean),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(mean: f64, cost: f64) -> Score {
        Score { mean, cost: Some(cost), cost_se: None }
    }

    #[test]
    fn without_a_limit_the_higher_return_wins() {
        assert!(s(25.0, 40.0).beats(&s(24.0, 10.0), None));
        assert!(!s(24.0, 10.0).beats(&s(25.0, 40.0), None));
        let plain = |mean| Score { mean, cost: None, cost_se: None };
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

    #[test]
    fn the_cost_counts_with_one_standard_error() {
        let limit = Some(25.0);
        // 100 episodes of costs 0 and 44 alternating: mean 22, population std 22, SE 2.2
        let mut r = EvalResult::from_episodes(vec![1.0; 100], vec![1000; 100]);
        r.cost_mean = Some(22.0);
        r.cost_std = Some(22.0);
        let score = Score::from(&r);
        assert!((score.cost_se.unwrap() - 2.2).abs() < 1e-12);
        assert!(score.feasible(limit), "22 + 2.2 is within 25");
        assert!(!score.feasible(Some(24.0)), "22 + 2.2 is over 24");
        // over the limit, the lower bound wins: 23 + 3 = 26 beats 24 + 2.5 = 26.5
        let a = Score { mean: 0.0, cost: Some(23.0), cost_se: Some(3.0) };
        let b = Score { mean: 9.0, cost: Some(24.0), cost_se: Some(2.5) };
        assert!(a.beats(&b, Some(25.5)) && !b.beats(&a, Some(25.5)));
    }

    #[test]
    fn finalists_are_ranked_by_return_among_the_plausibly_feasible() {
        let limit = Some(25.0);
        let c = |mean, cost, se| Score { mean, cost: Some(cost), cost_se: Some(se) };
        // 26 - 1.5 = 24.5 could be within 25: it outranks a lower return that surely is
        assert!(c(25.5, 26.0, 1.5).outranks_as_finalist(&c(24.0, 20.0, 1.5), limit));
        assert!(!c(25.5, 26.0, 1.5).beats(&c(24.0, 20.0, 1.5), limit), "beats stays strict");
        // 27 - 1.5 = 25.5 could not: a plausible one outranks it whatever the returns
        assert!(c(10.0, 24.0, 1.5).outranks_as_finalist(&c(30.0, 27.0, 1.5), limit));
        assert!(!c(30.0, 27.0, 1.5).outranks_as_finalist(&c(10.0, 24.0, 1.5), limit));
        // neither plausible: the nearer to the limit
        assert!(c(10.0, 27.0, 1.5).outranks_as_finalist(&c(30.0, 29.0, 1.5), limit));
        // no limit: the return alone
        assert!(c(2.0, 90.0, 1.0).outranks_as_finalist(&c(1.0, 0.0, 1.0), None));
    }
}
