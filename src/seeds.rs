//! Every seed range and RNG stream of the program, named once.
//!
//! Randomness comes from one generator type, [`Rng`], seeded by [`stream`] from a seed and a
//! stream tag, so that two consumers of the same seed never share random numbers and results
//! do not depend on the order in which threads draw. The tags and the first seeds of the
//! episode ranges below are part of what makes a run reproducible: changing one changes
//! results.
//!
//! Episode seeds: episode `e` of an evaluation that starts at seed `s` resets with `s + e`.
//! Seed ranges that *select or stop* (model selection, `--stop-when-solved`) and ranges that
//! *report* (the pipeline's returns) are named here side by side so that their overlap is
//! visible in one place.

use rand::SeedableRng;

/// The generator every consumer owns; a named algorithm, so that streams stay the same
/// across rand releases.
pub type Rng = rand::rngs::Xoshiro256PlusPlus;

/// The generator of stream `tag` of `seed`: independent streams per tag.
pub fn stream(seed: u64, tag: u64) -> Rng {
    Rng::seed_from_u64(mix(seed, tag))
}

/// Combine a seed and an index into one well-mixed 64-bit seed (SplitMix64 finalizer).
pub fn mix(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

// ---- episode seed ranges ----
//
// Ranges that *report* a return: `REPORT_SEED..` (the pipeline, export's rounded check, the
// rendered episode) and `EVAL_DEFAULT_SEED..` (`magnets eval` without `--seed`). Ranges that
// *select or stop*: `SELECTION_SEED..` (model selection) and `PERIODIC_EVAL_SEED..`
// (`--eval-every`, `--stop-when-solved`). Each range is `RANGE` seeds long and no two overlap,
// so a reported return is never measured on the episodes a policy was picked or stopped on.
// (The distillation dataset's episodes start at the run's seed, DAgger round r's at
// `dagger_round_seed(seed, r, _)`: they train, they do not report;
// `magnets eval` of a MAGNets policy without `--seed` can share a few of them.)

/// Seeds per range: more episodes than any evaluation runs.
pub const RANGE: u64 = 1_000_000;

/// First reset seed of `magnets eval` when `--seed` is not given.
pub const EVAL_DEFAULT_SEED: u64 = 0;

/// First reset seed of the episodes the pipeline reports (original, modified and MAGNets
/// returns over `report.episodes` episodes, 100 by default), of the rounded programs' return check and of the rendered
/// episode.
pub const REPORT_SEED: u64 = RANGE;

/// First reset seed of model selection's evaluations during training (`ppo.select_every`) and
/// of DAgger's choice among its fits (`magnets.dagger_rounds`).
pub const SELECTION_SEED: u64 = 2 * RANGE;

/// First reset seed of the second look at model selection's finalists (`ppo.select_finalists`):
/// the second half of the selection range, apart from the screening episodes and DAgger's.
pub const FINALIST_SEED: u64 = SELECTION_SEED + RANGE / 2;

/// First reset seed of `train --eval-every`'s evaluations, which `--stop-when-solved` stops on
/// (`eval --seed 3000000` scores the same episodes as a row of `eval.csv`).
pub const PERIODIC_EVAL_SEED: u64 = 3 * RANGE;

/// Seeds between the first episodes of consecutive DAgger rounds (round 0: the dataset's own
/// episodes, from the run's seed); see [`dagger_round_seed`].
pub const DAGGER_ROUND_SEEDS: u64 = 100_000;

/// Seeds between a DAgger round and the round ten later ([`dagger_round_seed`]), and the most
/// episodes one round may run.
pub const DAGGER_LAP_SEEDS: u64 = 10_000;

/// DAgger rounds whose first seeds are `DAGGER_ROUND_SEEDS` apart before they wrap.
const DAGGER_ROUNDS_PER_LAP: usize = (RANGE / DAGGER_ROUND_SEEDS) as usize;

/// The first episode seed of DAgger round `round` (its `episodes` episodes reset with that
/// seed and the next ones) in a run seeded `seed`:
/// `seed + (round mod 10) · DAGGER_ROUND_SEEDS + ⌊round / 10⌋ · DAGGER_LAP_SEEDS`: rounds 0–9
/// start 100 000 apart and each later lap of ten 10 000 further on, so that no two rounds
/// share an episode and every round stays below the report seeds. (Rounds 10 and later once went on at `seed + round · 100 000`, into the
/// report and selection ranges: VIPER's 20 rounds fitted on states of the episodes it was
/// reported and selected on.) A round that would not fit is an error naming it.
pub fn dagger_round_seed(seed: u64, round: usize, episodes: usize) -> Result<u64, String> {
    let room = dagger_round_room(round, episodes)?;
    if seed > room {
        return Err(format!(
            "DAgger round {round} of seed {seed} ({episodes} episodes) would run into the report seeds \
             (from {REPORT_SEED}): the round fits seeds up to {room}"
        ));
    }
    Ok(seed + dagger_round_offset(round))
}

/// The largest run seed whose DAgger round `round` of `episodes` episodes stays below the
/// report seeds, or why no seed does.
pub fn dagger_round_room(round: usize, episodes: usize) -> Result<u64, String> {
    let laps = DAGGER_ROUND_SEEDS / DAGGER_LAP_SEEDS;
    if episodes as u64 > DAGGER_LAP_SEEDS {
        return Err(format!("a DAgger round runs at most {DAGGER_LAP_SEEDS} episodes, not {episodes}"));
    }
    if round as u64 >= DAGGER_ROUNDS_PER_LAP as u64 * laps {
        return Err(format!("DAgger runs at most {} rounds, not {round}", DAGGER_ROUNDS_PER_LAP as u64 * laps - 1));
    }
    REPORT_SEED
        .checked_sub(dagger_round_offset(round) + episodes as u64)
        .ok_or_else(|| format!("DAgger round {round} ({episodes} episodes) does not fit below {REPORT_SEED}"))
}

/// The seed of the distillation dataset's episode `episode` in a run seeded `seed` (round 0's
/// data): `seed + episode`, while that stays below DAgger round 10's first seed and the report
/// seeds; `None` past them.
pub fn dataset_episode_seed(seed: u64, episode: usize) -> Option<u64> {
    let s = seed.checked_add(episode as u64)?;
    ((episode as u64) < DAGGER_LAP_SEEDS && s < REPORT_SEED).then_some(s)
}

fn dagger_round_offset(round: usize) -> u64 {
    let (slot, lap) = ((round % DAGGER_ROUNDS_PER_LAP) as u64, (round / DAGGER_ROUNDS_PER_LAP) as u64);
    slot * DAGGER_ROUND_SEEDS + lap * DAGGER_LAP_SEEDS
}

/// What a `VecEnv`'s env `i` is seeded with on `reset(seed)`: `mix(seed, i)`. A resumed
/// training run restarts its envs with `reset(mix(run seed, updates + 1))`.
pub fn vec_env_seed(seed: u64, index: u64) -> u64 {
    mix(seed, index)
}

/// The seed of the attempt after the one seeded with `seed`, when a training run restarts
/// (`ppo.restart_at`): attempt 0 has the run's own seed, each later one is mixed from the one
/// before, far from any seed a user types.
pub fn restart_seed(seed: u64) -> u64 {
    mix(seed ^ RESTARTS, 1)
}

// ---- RNG stream tags ----

// (An env's own generator is not one of these streams: it is numpy's, `envs::NpRandom`, seeded
// as Gymnasium's `np_random(seed)`, so that native envs start where Gymnasium's start.)
/// The PPO trainer's sampling, initialization and minibatch shuffling.
pub const TRAINER: u64 = 0xACE;
/// Mixed into the seeds of a restarted training run's later attempts.
pub const RESTARTS: u64 = 0x2E57;
/// The sampled actions of the distillation dataset's stochastic episodes.
pub const DATASET: u64 = 0xDA7A;
/// MAGNets initialization, the train/validation split and minibatch shuffling.
pub const DISTILL: u64 = 0xD15;
/// The imitating student's initialization and minibatch shuffling (`pipeline --teacher`).
pub const IMITATION: u64 = 0x1317;
/// VIPER's weighted resampling of its dataset before each tree fit.
pub const VIPER: u64 = 0x71BE;
/// PIRL's CMA-ES samples and the subsets its tuning loss is measured on.
pub const PIRL: u64 = 0x9141;
/// Uniform-random actions (`eval` and `render` with `--policy random`): the episode that
/// resets with seed `s` draws from `stream(s, RANDOM_ACTIONS)`, so a rendered random episode
/// is the one `eval` scores.
pub const RANDOM_ACTIONS: u64 = 0x7A4D;
/// Random states the exporters and the AVR profile check programs on.
pub const EXPORT_STATES: u64 = 0xE4B0;
/// Uniform samples of the `random` verification method (cube `i` uses seed `i`).
pub const RANDOM_RANGES: u64 = 0x5A3;
/// Samples and gradient restarts of a VNN-LIB property's falsification (disjunct `k` uses
/// seed `k`).
pub const FALSIFY: u64 = 0xFA15;
/// The `bayesopt` verification method's initial design and candidates.
pub const BAYESOPT: u64 = 0xB0;
/// Initial states simulated by `reach` (counterexample search, drawn trajectories).
pub const REACH_SAMPLES: u64 = 0x4EAC;
/// `bench search`'s BayesOpt runs.
pub const SEARCH_BENCH: u64 = 0xB1;
/// `bench envs`' table of random actions.
pub const BENCH_ACTIONS: u64 = u64::MAX;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_that_select_or_stop_are_apart_from_ranges_that_report() {
        let report = [EVAL_DEFAULT_SEED, REPORT_SEED];
        let choose = [SELECTION_SEED, PERIODIC_EVAL_SEED];
        let overlap = |a: u64, b: u64| a < b + RANGE && b < a + RANGE;
        for r in report {
            for c in choose {
                assert!(!overlap(r, c), "{r}.. and {c}.. overlap");
            }
        }
        assert!(!overlap(SELECTION_SEED, PERIODIC_EVAL_SEED));
    }

    #[test]
    fn dagger_rounds_share_no_episode_and_stay_below_the_report_seeds() {
        let (seed, episodes) = (3, 200);
        let starts: Vec<u64> = (0..=40).map(|r| dagger_round_seed(seed, r, episodes).unwrap()).collect();
        // rounds 0-9 as they always were: committed runs keep their episodes
        assert_eq!(starts[2], 3 + 2 * DAGGER_ROUND_SEEDS);
        assert_eq!(starts[10], 3 + DAGGER_LAP_SEEDS);
        for (i, a) in starts.iter().enumerate() {
            assert!(a + episodes as u64 <= REPORT_SEED, "round {i} reaches the report seeds");
            for b in &starts[i + 1..] {
                assert!(a + (episodes as u64) <= *b || b + (episodes as u64) <= *a, "rounds at {a} and {b} overlap");
            }
        }
        let err = dagger_round_seed(999_990, 0, 20).unwrap_err();
        assert!(err.contains("round 0 of seed 999990") && err.contains("seeds up to 999980"), "{err}");
        assert_eq!(dagger_round_room(2, 20), Ok(REPORT_SEED - 2 * DAGGER_ROUND_SEEDS - 20));
        assert!(dagger_round_seed(799_980, 2, 20).is_ok() && dagger_round_seed(799_981, 2, 20).is_err());
        assert!(dagger_round_seed(0, 1, 10_001).is_err(), "a round longer than a lap");
        assert!(dagger_round_seed(0, 100, 1).is_err(), "more rounds than the range holds");
        assert!(dagger_round_seed(0, 99, 1).is_ok());
    }
}
