//! Env contract: errors for bad input, reset distributions and determinism, time limits,
//! observations inside the declared spaces.

use magnets::envs::{make, registered, Action, BoxSpace, EnvError};
use rand::SeedableRng;

#[test]
fn unknown_env_lists_the_known_ones() {
    let err = make("cartpoel").err().expect("unknown id");
    let msg = err.to_string();
    assert!(msg.contains("cartpoel"), "{msg}");
    for e in registered() {
        assert!(msg.contains(e.id) && msg.contains(e.alias), "{msg} misses {}", e.id);
    }
}

#[test]
fn ids_and_aliases_resolve() {
    for (name, id) in [
        ("cartpole", "CartPole-v1"),
        ("CartPole-v1", "CartPole-v1"),
        ("mountaincar", "MountainCar-v0"),
        ("mountaincar-continuous", "MountainCarContinuous-v0"),
        ("acrobot", "Acrobot-v1"),
        ("pendulum", "Pendulum-v1"),
    ] {
        assert_eq!(make(name).unwrap().spec().id, id);
    }
}

#[test]
fn bad_actions_are_errors_not_panics() {
    let mut cp = make("cartpole").unwrap();
    assert!(matches!(cp.step(Action::Discrete(0)), Err(EnvError::NotReset { .. })));
    cp.reset(Some(0));
    let before = cp.state();
    assert!(matches!(cp.step(Action::Discrete(2)), Err(EnvError::ActionOutOfRange { action: 2, n: 2, .. })));
    assert!(matches!(cp.step(Action::Discrete(-1)), Err(EnvError::ActionOutOfRange { .. })));
    assert!(matches!(cp.step(Action::Continuous(&[0.0])), Err(EnvError::ActionKind { .. })));
    // rejected actions leave the episode untouched
    assert_eq!(cp.state(), before);
    assert!(cp.step(Action::Discrete(1)).is_ok());
    assert_ne!(cp.state(), before);

    let mut pe = make("pendulum").unwrap();
    pe.reset(Some(0));
    assert!(matches!(pe.step(Action::Continuous(&[f32::NAN])), Err(EnvError::ActionNotFinite { .. })));
    assert!(matches!(pe.step(Action::Continuous(&[0.0, 1.0])), Err(EnvError::ActionDim { got: 2, expected: 1, .. })));
    assert!(matches!(pe.step(Action::Discrete(0)), Err(EnvError::ActionKind { .. })));
}

#[test]
fn bad_states_are_errors() {
    let mut ac = make("acrobot").unwrap();
    let e = ac.set_state(&[0.0; 3]).unwrap_err();
    assert!(e.to_string().contains("theta1, theta2, dtheta1, dtheta2"), "{e}");
    assert!(matches!(ac.set_state(&[0.0, f64::NAN, 0.0, 0.0]), Err(EnvError::StateNotFinite { index: 1, .. })));
}

#[test]
fn stepping_after_the_episode_ended_asks_for_reset() {
    let mut cp = make("cartpole").unwrap();
    cp.set_state(&[2.39, 1.0, 0.0, 0.0]).unwrap();
    let s = cp.step(Action::Discrete(1)).unwrap();
    assert!(s.terminated && !s.truncated);
    assert!(matches!(cp.step(Action::Discrete(1)), Err(EnvError::EpisodeOver { .. })));
    cp.reset(None);
    assert!(cp.step(Action::Discrete(1)).is_ok());
}

#[test]
fn time_limit_truncates_at_max_episode_steps_and_set_state_restarts_the_count() {
    // Pendulum never terminates: truncation comes exactly at step 200.
    let mut pe = make("pendulum").unwrap();
    pe.reset(Some(3));
    for t in 1..=200 {
        let s = pe.step(Action::Continuous(&[0.0])).unwrap();
        assert!(!s.terminated);
        assert_eq!(s.truncated, t == 200, "step {t}");
    }
    pe.set_state(&[0.5, 0.0]).unwrap();
    for _ in 0..199 {
        assert!(!pe.step(Action::Continuous(&[0.0])).unwrap().truncated);
    }
    assert!(pe.step(Action::Continuous(&[0.0])).unwrap().truncated);
}

#[test]
fn reset_is_deterministic_per_seed() {
    for e in registered().iter().filter(|e| !e.is_bridged()) {
        let mut a = e.make().unwrap();
        let mut b = e.make().unwrap();
        let first = a.reset(Some(7));
        assert_eq!(first, b.reset(Some(7)), "{}", e.id);
        assert_ne!(first, b.reset(Some(8)), "{}", e.id);
        // an unseeded reset continues the stream: the same for two envs seeded alike
        a.reset(Some(11));
        b.reset(Some(11));
        let (na, nb) = (a.reset(None), b.reset(None));
        assert_eq!(na, nb, "{}", e.id);
        let mut c = e.make().unwrap();
        assert_ne!(na, c.reset(Some(11)), "{}: reset(None) must not repeat the seeded start", e.id);
    }
}

/// Reset distributions as Gymnasium's: support and (roughly) centre, over many seeds.
#[test]
fn reset_distributions_match_gymnasium() {
    let n = 4000;
    let stats = |id: &str| -> Vec<Vec<f64>> {
        let mut env = make(id).unwrap();
        (0..n)
            .map(|s| {
                env.reset(Some(s));
                env.state()
            })
            .collect()
    };
    let check = |id: &str, lo: &[f64], hi: &[f64]| {
        let states = stats(id);
        for d in 0..lo.len() {
            let xs: Vec<f64> = states.iter().map(|s| s[d]).collect();
            let (mn, mx) = xs.iter().fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
            assert!(mn >= lo[d] && mx <= hi[d], "{id} dim {d}: [{mn}, {mx}] outside [{}, {}]", lo[d], hi[d]);
            if hi[d] > lo[d] {
                // uniform: the sample fills the support and centres on its middle
                let w = hi[d] - lo[d];
                assert!(mn < lo[d] + 0.01 * w && mx > hi[d] - 0.01 * w, "{id} dim {d} does not fill its support");
                let mean = xs.iter().sum::<f64>() / n as f64;
                assert!((mean - (lo[d] + hi[d]) / 2.0).abs() < 0.03 * w, "{id} dim {d}: mean {mean}");
            }
        }
        states
    };
    check("cartpole", &[-0.05; 4], &[0.05; 4]);
    check("mountaincar", &[-0.6, 0.0], &[-0.4, 0.0]);
    check("mountaincar-continuous", &[-0.6, 0.0], &[-0.4, 0.0]);
    let pi = std::f64::consts::PI;
    check("pendulum", &[-pi, -1.0], &[pi, 1.0]);
    let ac = check("acrobot", &[-0.1; 4], &[0.1; 4]);
    // Gymnasium stores Acrobot's reset state as float32
    assert!(ac.iter().flatten().all(|v| (*v as f32) as f64 == *v));
}

#[test]
fn observations_stay_inside_the_declared_space() {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
    for e in registered().iter().filter(|e| !e.is_bridged()) {
        let mut env = e.make().unwrap();
        let spec = env.spec().clone();
        let mut buf = vec![0.0f32; spec.action_space.num_outputs()];
        let obs_space: &BoxSpace = &spec.observation_space;
        let mut obs = env.reset(Some(1));
        for _ in 0..20_000 {
            assert!(obs_space.contains(&obs), "{}: {obs:?} outside the observation space", e.id);
            let d = magnets::policy::random_action(&spec.action_space, &mut rng, &mut buf);
            let action = match d {
                Some(a) => Action::Discrete(a),
                None => Action::Continuous(&buf),
            };
            let s = env.step(action).unwrap();
            obs = if s.terminated || s.truncated { env.reset(None) } else { s.obs };
        }
    }
}

#[test]
fn mountain_car_continuous_penalises_the_unclipped_action() {
    // Gymnasium: force is clipped to [-1, 1], the penalty uses the raw action.
    let mut a = make("mountaincar-continuous").unwrap();
    let mut b = make("mountaincar-continuous").unwrap();
    a.set_state(&[-0.5, 0.0]).unwrap();
    b.set_state(&[-0.5, 0.0]).unwrap();
    let sa = a.step(Action::Continuous(&[3.0])).unwrap();
    let sb = b.step(Action::Continuous(&[1.0])).unwrap();
    assert_eq!(sa.obs, sb.obs);
    assert!((sa.reward - (-0.9)).abs() < 1e-12 && (sb.reward - (-0.1)).abs() < 1e-12);
}

#[test]
fn a_random_policy_on_cartpole_lasts_as_long_as_gymnasiums() {
    // Gymnasium's CartPole-v1 under uniform-random actions, 2000 episodes
    // (tests/fixtures/make_random_fixtures.py); ours through `eval --policy random`'s function
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/gym_random.json");
    let gym: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let gym = &gym["CartPole-v1"];
    let (n, mean, std) = (
        gym["episodes"].as_u64().unwrap() as usize,
        gym["mean_length"].as_f64().unwrap(),
        gym["std_length"].as_f64().unwrap(),
    );
    let ours = magnets::policy::evaluate_random("cartpole", n, 0).unwrap();
    // the two means differ by chance with a standard error of sqrt(2) std / sqrt(n)
    let se = (2.0f64).sqrt() * std / (n as f64).sqrt();
    eprintln!("random CartPole: ours {:.2} steps, Gymnasium {mean:.2} (standard error {se:.2})", ours.mean_length);
    assert!((ours.mean_length - mean).abs() <= 3.0 * se, "mean length {} vs Gymnasium's {mean}", ours.mean_length);
    assert_eq!(ours.mean, ours.mean_length, "CartPole pays 1 a step");
    // a stream per episode: the same numbers again
    assert_eq!(
        magnets::policy::evaluate_random("cartpole", 50, 7).unwrap().returns,
        magnets::policy::evaluate_random("cartpole", 50, 7).unwrap().returns
    );
}
