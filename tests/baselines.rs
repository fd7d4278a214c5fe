//! The interpretable baselines against references of their own: VIPER and PIRL fitted to
//! hand-written controllers (whose returns Gymnasium confirms, see each test) keep their
//! return; the exact verification of a decision tree against hand-derived action sets and
//! ranges (including regions only a linear program rules out) and against dense sampling.

use magnets::baselines::pirl::pirl;
use magnets::baselines::viper::viper;
use magnets::baselines::{PirlConfig, ViperConfig};
use magnets::envs::{BoxSpace, Space};
use magnets::nn::{DecisionTree, Guard, Leaf, Node};
use magnets::policy::{evaluate, PolicyFile, PolicyKind, PolicyNet};
use magnets::seeds::REPORT_SEED;
use magnets::verify::tree_sets::tree_cube;
use rand::{RngExt, SeedableRng};
use std::path::PathBuf;

/// A one-layer linear network file (rows `w`, zero bias) in a fresh temporary directory.
fn linear_net(name: &str, w: &[&[f32]]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("magnets-baselines-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("teacher.json");
    let layer = serde_json::json!({ "w": w, "b": vec![0.0f32; w.len()], "relu": false });
    std::fs::write(&path, serde_json::json!({ "layers": [layer] }).to_string()).unwrap();
    path
}

/// Push right when 0.1 x + 0.5 x' + theta + 0.5 theta' > 0: 500 on every one of 20 Gymnasium
/// CartPole-v1 episodes (seeds 0..19), as checked with gymnasium itself (tests/imitate.rs).
fn cartpole_teacher() -> PolicyFile {
    let path = linear_net("cartpole", &[&[0.0, 0.0, 0.0, 0.0], &[0.1, 0.5, 1.0, 0.5]]);
    PolicyFile::load_for(&path, "cartpole").unwrap().0
}

#[test]
fn viper_keeps_a_cartpole_controllers_return() {
    let teacher = cartpole_teacher();
    let cfg = ViperConfig::default();
    let fitted = viper(&teacher, "CartPole-v1", &cfg, 0, |_, _| {}).unwrap();
    assert_eq!(fitted.policy.kind, PolicyKind::Viper);
    let PolicyNet::Tree(tree) = &fitted.policy.net else { panic!("VIPER fits a tree") };
    assert!(tree.depth() <= cfg.max_depth);
    let r = evaluate(&fitted.policy, "CartPole-v1", 20, REPORT_SEED).unwrap();
    assert!(r.mean >= 475.0, "VIPER tree returns {}", r.mean);
    assert_kept_is_the_first_best(&fitted);
    // measured 0.846: the kept tree is round 0's (every round returns 500 on the selection
    // episodes, and ties keep the earlier round, as VIPER's own `identify_best_policy` does),
    // fitted on the teacher's states alone and scored on all 21 rounds' states
    assert!(fitted.fidelity > 0.8, "agreement with the teacher {}", fitted.fidelity);
}

/// The DAgger loop's rule: the kept round is the first of those that return most on the
/// selection episodes.
fn assert_kept_is_the_first_best(fitted: &magnets::baselines::Fitted) {
    let returns: Vec<f64> = fitted.rounds.iter().map(|r| r.selection_return).collect();
    let best = returns.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let first = returns.iter().position(|r| *r == best).unwrap();
    assert_eq!(fitted.kept, first, "selection returns {returns:?}");
}

#[test]
fn pirl_recovers_a_linear_guard_from_a_linear_teacher() {
    // the teacher is one linear guard: a depth-1 program of the grammar is the teacher itself
    let teacher = cartpole_teacher();
    let cfg =
        PirlConfig { rounds: 1, teacher_episodes: 5, round_episodes: 5, select_episodes: 5, ..Default::default() };
    let fitted = pirl(&teacher, "CartPole-v1", &cfg, 0, |_, _| {}).unwrap();
    let r = evaluate(&fitted.policy, "CartPole-v1", 20, REPORT_SEED).unwrap();
    assert!(r.mean >= 475.0, "PIRL program returns {}", r.mean);
    assert_kept_is_the_first_best(&fitted);
    // measured 0.965 with round 0's program kept (both rounds return 500 on the selection
    // episodes; ties keep the earlier round), 0.97+ when round 1's closer fit won the tie
    assert!(fitted.fidelity > 0.95, "agreement with the teacher {}", fitted.fidelity);
}

#[test]
fn pirl_fits_affine_leaves_for_continuous_actions() {
    // push with the velocity, a = clip(100 v): MountainCarContinuous-v0's energy pumping, which
    // reaches the flag on every one of 20 Gymnasium episodes (seeds 0..19) with a mean return
    // above 90, as checked with gymnasium itself (min 90.6, mean 92.6)
    let path = linear_net("mcc", &[&[0.0, 100.0]]);
    let (teacher, _) = PolicyFile::load_for(&path, "mountaincar-continuous").unwrap();
    let t = evaluate(&teacher, "MountainCarContinuous-v0", 20, REPORT_SEED).unwrap();
    assert!(t.mean > 85.0, "the teacher returns {}", t.mean);
    let cfg =
        PirlConfig { rounds: 1, teacher_episodes: 5, round_episodes: 5, select_episodes: 5, ..Default::default() };
    let fitted = pirl(&teacher, "MountainCarContinuous-v0", &cfg, 0, |_, _| {}).unwrap();
    let r = evaluate(&fitted.policy, "MountainCarContinuous-v0", 20, REPORT_SEED).unwrap();
    assert!(r.mean >= 85.0, "PIRL program returns {} (teacher {})", r.mean, t.mean);
}

fn split(guard: Guard, then: usize, otherwise: usize) -> Node {
    Node::Split { guard, then, otherwise }
}
fn act(a: usize) -> Node {
    Node::Leaf(Leaf::Action(a))
}

/// if x0 - x1 <= -0.5 { if x0 + x1 <= 1.6 { 0 } else { 1 } } else { 2 }
fn oblique_tree() -> DecisionTree {
    let g1 = Guard { terms: vec![(0, 1.0), (1, -1.0)], threshold: -0.5 };
    let g2 = Guard { terms: vec![(0, 1.0), (1, 1.0)], threshold: 1.6 };
    DecisionTree::new(2, 3, vec![split(g1, 1, 4), split(g2, 2, 3), act(0), act(1), act(2)]).unwrap()
}

#[test]
fn a_leaf_only_a_linear_program_rules_out_is_out() {
    // on [0,1]^2, x1 >= x0 + 0.5 and x0 + x1 > 1.6 would need x0 > 0.55, so x1 > 1.05: action 1
    // is unreachable, though each guard alone cuts the box (x0 - x1 spans [-1, 1], x0 + x1 [0, 2])
    let t = oblique_tree();
    let c = tree_cube(&t, &Space::Discrete(3), &vec![(0.0, 1.0), (0.0, 1.0)], 0);
    assert_eq!(c.actions, vec![0, 2]);
    assert!(c.argmax_exact, "both reachable leaves shown by witnesses");
    // on [0,1] x [0,1.2] the corner x0 ≈ 0.6, x1 ≈ 1.15 reaches it
    let c = tree_cube(&t, &Space::Discrete(3), &vec![(0.0, 1.0), (0.0, 1.2)], 0);
    assert_eq!(c.actions, vec![0, 1, 2]);
}

#[test]
fn a_state_on_a_threshold_goes_where_the_tree_sends_it() {
    // x0 <= 0.5 -> 0, else 1; the cube [0.5, 0.5] x ... holds only states that take `then`,
    // the cube [0.5, 0.9] both; a second guard x0 <= 0.5 under `else` is never reached
    let nodes = vec![split(Guard::axis(0, 0.5), 1, 2), act(0), split(Guard::axis(0, 0.5), 3, 4), act(2), act(1)];
    let t = DecisionTree::new(1, 3, nodes).unwrap();
    let d = Space::Discrete(3);
    assert_eq!(tree_cube(&t, &d, &vec![(0.5, 0.5)], 0).actions, vec![0]);
    assert_eq!(tree_cube(&t, &d, &vec![(0.5, 0.9)], 0).actions, vec![0, 1]);
    assert_eq!(tree_cube(&t, &d, &vec![(0.6, 0.9)], 0).actions, vec![1]);
}

#[test]
fn affine_leaf_ranges_are_the_hand_derived_ones() {
    // x0 <= 0 -> 1 + 2 x0 - x1; else -> 3 (constant); on [-1, 1] x [0, 2]:
    // left: 1 + 2 [-1, 0] - [0, 2] = [-3, 1]; right: 3; the union [-3, 3]
    let nodes = vec![
        split(Guard::axis(0, 0.0), 1, 2),
        Node::Leaf(Leaf::Affine { bias: vec![1.0], terms: vec![vec![(0, 2.0), (1, -1.0)]] }),
        Node::Leaf(Leaf::Affine { bias: vec![3.0], terms: vec![vec![]] }),
    ];
    let t = DecisionTree::new(2, 1, nodes).unwrap();
    let space = Space::Box(BoxSpace::new(vec![-1.0], vec![1.0]));
    let c = tree_cube(&t, &space, &vec![(-1.0, 1.0), (0.0, 2.0)], 0);
    assert_eq!((c.ranges[0].min, c.ranges[0].max), (-3.0, 3.0));
    assert!(c.ranges[0].exact);
    // the same with the guard tilted (x0 + 0 x1 <= 0, oblique form): the LP gives it within its margin
    let nodes = vec![
        split(Guard { terms: vec![(0, 1.0), (1, 0.0)], threshold: 0.0 }, 1, 2),
        Node::Leaf(Leaf::Affine { bias: vec![1.0], terms: vec![vec![(0, 2.0), (1, -1.0)]] }),
        Node::Leaf(Leaf::Affine { bias: vec![3.0], terms: vec![vec![]] }),
    ];
    let t = DecisionTree::new(2, 1, nodes).unwrap();
    let c = tree_cube(&t, &space, &vec![(-1.0, 1.0), (0.0, 2.0)], 0);
    assert!((c.ranges[0].min + 3.0).abs() < 1e-6 && (c.ranges[0].max - 3.0).abs() < 1e-6, "{:?}", c.ranges[0]);
}

#[test]
fn action_sets_hold_every_sampled_action_and_witness_each_claim() {
    // random oblique trees of depth 3 over 3 inputs: every action seen on 2000 samples of a
    // cube is in its set, and (the cube being shown) each action of the set is the one the
    // tree takes at some sampled or witness state
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for trial in 0..40 {
        let mut nodes = Vec::new();
        for g in 0..7 {
            let mut terms = Vec::new();
            for i in 0..3 {
                if rng.random::<f32>() < 0.7 {
                    terms.push((i, rng.random::<f32>() * 2.0 - 1.0));
                }
            }
            let terms = if terms.is_empty() { vec![(0, 1.0)] } else { terms };
            nodes.push(split(Guard { terms, threshold: rng.random::<f32>() - 0.5 }, 2 * g + 1, 2 * g + 2));
        }
        for _ in 0..8 {
            nodes.push(act(rng.random_range(0..4)));
        }
        // full binary tree in heap order is parents-first
        let t = DecisionTree::new(3, 4, nodes).unwrap();
        let bx: Vec<(f64, f64)> = (0..3)
            .map(|_| {
                let lo = rng.random::<f64>() * 2.0 - 1.0;
                (lo, lo + rng.random::<f64>() * 0.8)
            })
            .collect();
        let c = tree_cube(&t, &Space::Discrete(4), &bx, trial);
        let mut out = [0.0f32; 4];
        for _ in 0..2000 {
            let x: Vec<f32> = bx.iter().map(|(l, h)| (l + (h - l) * rng.random::<f64>()) as f32).collect();
            if x.iter().zip(&bx).any(|(v, (l, h))| (*v as f64) < *l || (*v as f64) > *h) {
                continue;
            }
            t.forward(&x, &mut out);
            let a = magnets::policy::argmax(&out);
            assert!(c.actions.contains(&a), "trial {trial}: action {a} at {x:?} missing from {:?}", c.actions);
        }
        if c.argmax_exact {
            for (a, r) in c.ranges.iter().enumerate() {
                if r.max == 1.0 {
                    let x: Vec<f32> = r.argmax.iter().map(|v| *v as f32).collect();
                    t.forward(&x, &mut out);
                    assert_eq!(magnets::policy::argmax(&out), a, "trial {trial}: witness of action {a}");
                }
            }
        }
    }
}
