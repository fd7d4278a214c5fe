//! VecEnv: same-step autoreset with the final observation kept, per-env seeding, errors,
//! and bit-identical results for 1 and 2 rayon threads.

use magnets::envs::{make, Action, ActionBatch, Env, EnvError, VecEnv};
use rand::{RngExt, SeedableRng};

/// Everything a VecEnv run produces, step by step.
#[derive(PartialEq, Debug)]
struct Trace {
    obs: Vec<Vec<f32>>,
    final_obs: Vec<Vec<f32>>,
    rewards: Vec<Vec<f64>>,
    flags: Vec<Vec<(bool, bool)>>,
}

fn run(id: &str, n: usize, steps: usize, threads: usize) -> Trace {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut venv = VecEnv::new(id, n).unwrap();
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(42);
        venv.reset(9);
        let mut t = Trace { obs: vec![], final_obs: vec![], rewards: vec![], flags: vec![] };
        let k = venv.spec().action_space.num_outputs() as i64;
        for _ in 0..steps {
            let actions: Vec<i64> = (0..n).map(|_| rng.random_range(0..k)).collect();
            venv.step(ActionBatch::Discrete(&actions)).unwrap();
            t.obs.push(venv.obs().to_vec());
            t.final_obs.push(venv.final_obs().to_vec());
            t.rewards.push(venv.rewards().to_vec());
            t.flags.push(venv.terminated().iter().zip(venv.truncated()).map(|(a, b)| (*a, *b)).collect());
        }
        t
    })
}

#[test]
fn results_are_bit_identical_for_one_and_two_threads() {
    for id in ["cartpole", "acrobot"] {
        let one = run(id, 150, 520, 1);
        let two = run(id, 150, 520, 2);
        assert!(
            one.flags.iter().flatten().any(|(te, tr)| *te || *tr),
            "{id}: no episode ended; the test would be weak"
        );
        assert_eq!(one, two, "{id}");
    }
}

/// The reference: N separate envs, seeded as VecEnv documents, reset by hand when done.
#[test]
fn autoreset_matches_envs_stepped_by_hand() {
    let (n, seed) = (37, 5u64);
    let mut venv = VecEnv::new("cartpole", n).unwrap();
    venv.reset(seed);
    let mut singles: Vec<Box<dyn Env>> = (0..n).map(|_| make("cartpole").unwrap()).collect();
    for (i, e) in singles.iter_mut().enumerate() {
        let o = e.reset(Some(magnets::seeds::mix(seed, i as u64)));
        assert_eq!(&venv.obs()[i * 4..(i + 1) * 4], &o[..]);
    }
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
    let mut ended = 0;
    for _ in 0..400 {
        let actions: Vec<i64> = (0..n).map(|_| rng.random_range(0..2)).collect();
        venv.step(ActionBatch::Discrete(&actions)).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            let s = e.step(Action::Discrete(actions[i])).unwrap();
            assert_eq!(venv.rewards()[i], s.reward);
            assert_eq!((venv.terminated()[i], venv.truncated()[i]), (s.terminated, s.truncated));
            if s.terminated || s.truncated {
                ended += 1;
                assert_eq!(&venv.final_obs()[i * 4..(i + 1) * 4], &s.obs[..], "final obs of env {i}");
                let first = e.reset(None);
                assert_eq!(&venv.obs()[i * 4..(i + 1) * 4], &first[..], "autoreset obs of env {i}");
            } else {
                assert_eq!(&venv.obs()[i * 4..(i + 1) * 4], &s.obs[..]);
            }
        }
    }
    assert!(ended > 100, "only {ended} episodes ended");
}

#[test]
fn truncated_episodes_keep_their_final_observation() {
    // Pendulum only truncates (200 steps): every env ends on the same step.
    let n = 8;
    let mut venv = VecEnv::new("pendulum", n).unwrap();
    venv.reset(0);
    let zeros = vec![0.0f32; n];
    for t in 1..=200 {
        let before: Vec<f32> = venv.obs().to_vec();
        venv.step(ActionBatch::Continuous(&zeros)).unwrap();
        assert!(venv.terminated().iter().all(|x| !x));
        assert_eq!(venv.truncated().iter().all(|x| *x), t == 200);
        if t == 200 {
            // the final obs continues the old episode; the new obs starts a fresh one
            for i in 0..n {
                let fin = &venv.final_obs()[i * 3..(i + 1) * 3];
                let dtheta = (fin[2] - before[i * 3 + 2]).abs();
                assert!(dtheta < 8.0 * 0.05 * 15.0 + 1e-3, "final obs is not the next state of the old episode");
                assert!(venv.obs()[i * 3 + 2].abs() <= 1.0, "new episode starts with |theta_dot| <= 1");
            }
            assert_ne!(venv.final_obs(), venv.obs());
        }
    }
}

#[test]
fn a_bad_batch_is_rejected_whole() {
    let mut venv = VecEnv::new("cartpole", 4).unwrap();
    assert!(matches!(venv.step(ActionBatch::Discrete(&[0; 4])), Err(EnvError::NotReset { .. })));
    venv.reset(0);
    let before = venv.obs().to_vec();
    assert!(matches!(venv.step(ActionBatch::Discrete(&[0, 1, 5, 0])), Err(EnvError::ActionOutOfRange { .. })));
    assert!(matches!(venv.step(ActionBatch::Discrete(&[0, 1])), Err(EnvError::BatchSize { got: 2, expected: 4 })));
    assert!(matches!(venv.step(ActionBatch::Continuous(&[0.0; 4])), Err(EnvError::ActionKind { .. })));
    assert_eq!(venv.obs(), &before[..]);
    let mut p = VecEnv::new("pendulum", 2).unwrap();
    p.reset(0);
    assert!(matches!(p.step(ActionBatch::Continuous(&[0.0, f32::NAN])), Err(EnvError::ActionNotFinite { .. })));
    assert!(matches!(p.step(ActionBatch::Continuous(&[0.0])), Err(EnvError::ActionDim { .. })));
}
