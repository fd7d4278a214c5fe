//! DAgger's outer loop (Ross, Gordon and Bagnell 2011), the one every imitation here runs:
//! the student's MLP (`imitate`), VIPER's trees and PIRL's programs (`baselines/`), and the
//! MAGNets' fits (`stages/distill.rs`). What varies between them — how a round gathers its
//! episodes and what it fits — is the closure; the loop owns the rest:
//!
//! - round 0 fits on the data as given (a teacher's episodes, the distillation dataset);
//! - round r ≥ 1 is driven by round r − 1's candidate (the latest, not the kept one: DAgger
//!   gathers the states its current student visits), its episodes from
//!   [`seeds::dagger_round_seed`](crate::seeds::dagger_round_seed);
//! - every round's candidate is scored on the selection episodes, and the kept candidate is
//!   the best by [`Score::beats`] under the cost limit: the higher return, with a limit the
//!   feasible first. **Ties keep the earlier round** — rounds do not improve monotonically,
//!   and an equal score bought with more data buys nothing (CartPole's students tie at 500
//!   from round 0 on).

use crate::policy::Score;
use crate::seeds::{dagger_round_room, dagger_round_seed};

/// Which rounds run and from which episode seeds.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    /// Rounds after round 0.
    pub rounds: usize,
    /// The run's seed.
    pub seed: u64,
    /// Episodes round 0 gathers (0 where its data is given), and each later round.
    pub first_episodes: usize,
    pub round_episodes: usize,
}

/// A schedule whose episodes would not fit in the training seed range.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ScheduleError(String);

/// The episodes one round runs: `count` of them, reset with `first_seed`, `first_seed + 1`, ...
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RoundEpisodes {
    pub first_seed: u64,
    pub count: usize,
}

impl Schedule {
    /// Episodes round `r` runs.
    pub fn episodes(&self, r: usize) -> usize {
        if r == 0 {
            self.first_episodes
        } else {
            self.round_episodes
        }
    }

    /// Every round's episodes (their first seed from `seeds::dagger_round_seed`), or the first
    /// round that does not fit.
    pub fn round_episodes(&self) -> Result<Vec<RoundEpisodes>, ScheduleError> {
        (0..=self.rounds)
            .map(|r| {
                let first_seed = dagger_round_seed(self.seed, r, self.episodes(r)).map_err(|why| {
                    // the largest seed the whole schedule fits, where one does
                    let rooms: Result<Vec<u64>, String> =
                        (0..=self.rounds).map(|r| dagger_round_room(r, self.episodes(r))).collect();
                    match rooms.ok().and_then(|rooms| rooms.into_iter().min()) {
                        Some(room) => {
                            ScheduleError(format!("{why}; all {} rounds fit seeds up to {room}", self.rounds))
                        }
                        None => ScheduleError(why),
                    }
                })?;
                Ok(RoundEpisodes { first_seed, count: self.episodes(r) })
            })
            .collect()
    }
}

/// The loop's outcome: the kept candidate, its round, and every round's selection score.
#[derive(Clone, Debug)]
pub struct Kept<C> {
    pub candidate: C,
    pub round: usize,
    pub scores: Vec<Score>,
}

/// Rounds `0..=schedule.rounds`: `round(r, episodes, driver)` gathers round r's `episodes` —
/// driven by `driver`, round r − 1's candidate (`None` in round 0) —, fits on everything
/// gathered so far, and returns its candidate with its selection score. The best candidate by
/// `Score::beats` under `cost_limit` is kept; ties keep the earlier round. A schedule that does
/// not fit is refused before round 0 runs.
pub fn dagger<C: Clone, E: From<ScheduleError>>(
    schedule: &Schedule,
    cost_limit: Option<f64>,
    mut round: impl FnMut(usize, RoundEpisodes, Option<&C>) -> Result<(C, Score), E>,
) -> Result<Kept<C>, E> {
    let episodes = schedule.round_episodes()?;
    let (first, score) = round(0, episodes[0], None)?;
    let mut kept = Kept { candidate: first.clone(), round: 0, scores: vec![score] };
    let mut driver = first;
    for (r, eps) in episodes.iter().enumerate().skip(1) {
        let (next, score) = round(r, *eps, Some(&driver))?;
        if score.beats(&kept.scores[kept.round], cost_limit) {
            (kept.candidate, kept.round) = (next.clone(), r);
        }
        kept.scores.push(score);
        driver = next;
    }
    Ok(kept)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(mean: f64) -> Score {
        Score { mean, cost: None, cost_se: None }
    }

    fn schedule(rounds: usize) -> Schedule {
        Schedule { rounds, seed: 4, first_episodes: 10, round_episodes: 20 }
    }

    /// Runs the loop over fixed scores; candidate r is r. Returns the kept round and the
    /// driver each round saw.
    fn run(scores: &[Score], cost_limit: Option<f64>) -> (usize, Vec<Option<usize>>) {
        let mut drivers = Vec::new();
        let kept = dagger::<usize, ScheduleError>(&schedule(scores.len() - 1), cost_limit, |r, eps, d| {
            let count = if r == 0 { 10 } else { 20 };
            assert_eq!(eps, RoundEpisodes { first_seed: crate::seeds::dagger_round_seed(4, r, count).unwrap(), count });
            drivers.push(d.copied());
            Ok((r, scores[r]))
        })
        .unwrap();
        assert_eq!(kept.candidate, kept.round);
        assert_eq!(kept.scores, scores);
        (kept.round, drivers)
    }

    #[test]
    fn ties_keep_the_earlier_round() {
        let (kept, _) = run(&[plain(500.0), plain(500.0), plain(499.0), plain(500.0)], None);
        assert_eq!(kept, 0);
        let (kept, _) = run(&[plain(10.0), plain(30.0), plain(20.0), plain(30.0)], None);
        assert_eq!(kept, 1, "the best, not the last");
    }

    #[test]
    fn each_round_is_driven_by_the_latest_candidate_not_the_kept_one() {
        let (kept, drivers) = run(&[plain(5.0), plain(1.0), plain(2.0)], None);
        assert_eq!(kept, 0);
        assert_eq!(drivers, vec![None, Some(0), Some(1)]);
    }

    #[test]
    fn with_a_cost_limit_the_feasible_round_is_kept() {
        let s = |mean, cost| Score { mean, cost: Some(cost), cost_se: None };
        let scores = [s(30.0, 40.0), s(20.0, 24.0), s(25.0, 26.0)];
        assert_eq!(run(&scores, Some(25.0)).0, 1);
        assert_eq!(run(&scores, None).0, 0);
    }

    #[test]
    fn an_error_in_a_round_stops_the_loop() {
        let mut ran = 0;
        let out = dagger::<usize, ScheduleError>(&schedule(5), None, |r, _, _| {
            ran += 1;
            if r == 2 {
                Err(ScheduleError("round 2 failed".into()))
            } else {
                Ok((r, plain(r as f64)))
            }
        });
        assert_eq!(out.unwrap_err().to_string(), "round 2 failed");
        assert_eq!(ran, 3);
    }

    #[test]
    fn a_schedule_that_reaches_the_report_seeds_is_refused_before_round_0() {
        let mut ran = 0;
        let late = Schedule { rounds: 3, seed: 800_000, first_episodes: 10, round_episodes: 20 };
        let out = dagger::<usize, ScheduleError>(&late, None, |r, _, _| {
            ran += 1;
            Ok((r, plain(0.0)))
        });
        let err = out.unwrap_err().to_string();
        assert!(err.contains("round 2 of seed 800000"), "{err}");
        assert_eq!(ran, 0);
    }
}
