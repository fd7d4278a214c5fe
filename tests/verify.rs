//! The exact verifier against an independent big-M MILP (tests/fixtures/make_verify_milp.py),
//! and soundness under dense sampling.

use magnets::nn::ReluNet;
use magnets::verify::bayesopt::{bayesopt_ranges, BayesOptOptions};
use magnets::verify::{eval_f64, exact_range, random_ranges, ExactOptions, InputBox};
use rand::{RngExt, SeedableRng};
use serde_json::Value;

fn cases() -> Vec<(ReluNet, InputBox, Vec<(f64, f64)>)> {
    let path = format!("{}/tests/fixtures/verify_milp.json", env!("CARGO_MANIFEST_DIR"));
    let data: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    data["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let net: ReluNet = serde_json::from_value(c["net"].clone()).unwrap();
            let bx =
                c["box"].as_array().unwrap().iter().map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())).collect();
            let outs = c["outputs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|o| (o["min"].as_f64().unwrap(), o["max"].as_f64().unwrap()))
                .collect();
            (net, bx, outs)
        })
        .collect()
}

fn tol(v: f64) -> f64 {
    1e-5 * (1.0 + v.abs())
}

/// Every range is sound (never narrower than the MILP's), exact, and equal to the MILP's within
/// tolerance. With 20,000 boxes per extreme, input splitting alone closed 380 of 421 outputs;
/// enumerating the activation regions of boxes with at most 10 unstable ReLUs, 416; ReLU
/// branch and bound with LPs closes all 421.
#[test]
fn exact_ranges_agree_with_the_milp_reference_and_contain_sampled_ranges() {
    let cases = cases();
    assert!(cases.len() >= 200);
    let opts = ExactOptions { max_boxes: 20_000, ..ExactOptions::default() };
    let (mut outputs, mut closed) = (0, 0);
    let mut open_by_dim = std::collections::BTreeMap::new();
    for (k, (net, bx, want)) in cases.iter().enumerate() {
        let sampled = random_ranges(net, bx, 500, k as u64);
        let searched =
            bayesopt_ranges(net, bx, &BayesOptOptions { budget: 20, ..BayesOptOptions::default() }, k as u64);
        for (j, (wmin, wmax)) in want.iter().enumerate() {
            let r = exact_range(net, bx, j, &opts);
            // sound: never narrower than the truth
            assert!(r.max >= wmax - tol(*wmax), "case {k} output {j}: max {} below the MILP's {wmax}", r.max);
            assert!(r.min <= wmin + tol(*wmin), "case {k} output {j}: min {} above the MILP's {wmin}", r.min);
            if r.exact {
                closed += 1;
                assert!((r.max - wmax).abs() <= tol(*wmax), "case {k} output {j}: max {} vs MILP {wmax}", r.max);
                assert!((r.min - wmin).abs() <= tol(*wmin), "case {k} output {j}: min {} vs MILP {wmin}", r.min);
            } else {
                *open_by_dim.entry(bx.len()).or_insert(0) += 1;
            }
            // the witnesses attain the extremes (when exact) and lie within the range
            let (at_max, at_min) = (eval_f64(net, &r.argmax)[j], eval_f64(net, &r.argmin)[j]);
            assert!(at_max <= r.max && at_min >= r.min, "case {k}: witnesses outside the range");
            if r.exact {
                assert!(
                    (at_max - r.max).abs() <= tol(r.max) && (at_min - r.min).abs() <= tol(r.min),
                    "case {k}: witnesses"
                );
            }
            assert!(r.argmax.iter().zip(bx).all(|(x, (lo, hi))| x >= lo && x <= hi));
            // sampling and BayesOpt never find more than the exact range, and what they report
            // they saw: the value at their witness
            assert!(sampled[j].max <= r.max && sampled[j].min >= r.min, "case {k} output {j}: samples outside");
            let b = &searched[j];
            assert!(b.max <= r.max && b.min >= r.min, "case {k} output {j}: bayesopt [{}, {}] outside", b.min, b.max);
            assert_eq!(eval_f64(net, &b.argmax)[j], b.max, "case {k} output {j}: bayesopt's argmax");
            assert_eq!(eval_f64(net, &b.argmin)[j], b.min, "case {k} output {j}: bayesopt's argmin");
            assert!(b.argmax.iter().chain(&b.argmin).zip(bx.iter().chain(bx)).all(|(x, (lo, hi))| x >= lo && x <= hi));
            outputs += 1;
        }
    }
    eprintln!("{} cases, {outputs} outputs: all sound, {closed} exact and equal to the MILP; not closed by input dimension: {open_by_dim:?}", cases.len());
    assert_eq!(closed, outputs, "only {closed} of {outputs} ranges closed: {open_by_dim:?}");
}

#[test]
fn dense_sampling_never_leaves_the_exact_range() {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(9);
    for (k, (net, bx, _)) in cases().iter().enumerate().take(60) {
        let ranges: Vec<_> = (0..net.out_dim()).map(|j| exact_range(net, bx, j, &ExactOptions::default())).collect();
        let mut ws = net.workspace();
        let mut y32 = vec![0.0f32; net.out_dim()];
        for s in 0..4000 {
            // uniform points, plus the box's corners (where linear pieces peak)
            let x: Vec<f64> = bx
                .iter()
                .enumerate()
                .map(|(d, (lo, hi))| {
                    if s < 64 {
                        if (s >> d) & 1 == 1 {
                            *hi
                        } else {
                            *lo
                        }
                    } else {
                        lo + (hi - lo) * rng.random::<f64>()
                    }
                })
                .collect();
            let y = eval_f64(net, &x);
            let x32: Vec<f32> = x.iter().map(|v| *v as f32).collect();
            net.forward(&x32, &mut ws, &mut y32);
            for (j, r) in ranges.iter().enumerate() {
                assert!(
                    y[j] <= r.max && y[j] >= r.min,
                    "case {k}: f({x:?})[{j}] = {} outside [{}, {}]",
                    y[j],
                    r.min,
                    r.max
                );
                // the f32 network agrees with its real-valued function to f32 rounding
                assert!((y32[j] as f64 - y[j]).abs() <= 1e-4 * (1.0 + y[j].abs()));
            }
        }
    }
}

#[test]
fn grids_enumerate_hypercubes_and_action_sets_follow_the_overlap_rule() {
    use magnets::verify::grid::{action_set, Grid};
    use magnets::verify::Range;
    let cfg = magnets::config::RunConfig::load("cartpole", None).unwrap();
    let g: &Grid = &cfg.verify.grid;
    assert_eq!(g.len(), 1024, "the paper's CartPole grid");
    let close = |a: &[(f64, f64)], b: &[(f64, f64)]| {
        a.iter().zip(b).all(|(x, y)| (x.0 - y.0).abs() < 1e-12 && (x.1 - y.1).abs() < 1e-12)
    };
    assert!(close(&g.cube(0), &[(-2.4, -1.8), (-2.0, -1.5), (-0.2, -0.1), (-2.0, -1.0)]));
    assert!(close(&g.cube(1), &[(-1.8, -1.2), (-2.0, -1.5), (-0.2, -0.1), (-2.0, -1.0)]));
    assert!(close(&g.cube(1023), &[(1.8, 2.4), (1.5, 2.0), (0.1, 0.2), (1.0, 2.0)]));
    let mc = magnets::config::RunConfig::load("mountaincar", None).unwrap();
    assert_eq!(mc.verify.grid.len(), 252, "the paper's MountainCar grid");
    let r = |min: f64, max: f64| Range { min, max, argmin: vec![], argmax: vec![], exact: true };
    // best max is action 1 ([0.5, 2]); action 0 reaches 1 >= 0.5 and overlaps; action 2 tops out at 0.4
    assert_eq!(action_set(&[r(0.0, 1.0), r(0.5, 2.0), r(-1.0, 0.4)]), vec![0, 1]);
    assert_eq!(action_set(&[r(3.0, 4.0), r(0.0, 1.0)]), vec![0]);
}

/// The exact argmax set on the reference networks with several outputs: every action that
/// dense sampling sees as the argmax is in it (it never misses one), and it lies inside the
/// paper's overlap set (it is never looser).
#[test]
fn argmax_sets_contain_every_sampled_argmax_and_sit_inside_the_overlap_set() {
    use magnets::verify::grid::{action_set, argmax_set};
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(21);
    let opts = ExactOptions { max_boxes: 20_000, ..Default::default() };
    let (mut checked, mut tighter) = (0, 0);
    for (k, (net, bx, _)) in cases().iter().enumerate().filter(|(_, (n, _, _))| n.out_dim() >= 2).take(60) {
        let (set, _shown) = argmax_set(net, bx, &opts);
        let ranges: Vec<_> = (0..net.out_dim()).map(|j| exact_range(net, bx, j, &opts)).collect();
        let overlap = action_set(&ranges);
        assert!(set.iter().all(|a| overlap.contains(a)), "case {k}: {set:?} not inside {overlap:?}");
        tighter += (set.len() < overlap.len()) as usize;
        for _ in 0..3000 {
            let x: Vec<f64> = bx.iter().map(|(lo, hi)| lo + (hi - lo) * rng.random::<f64>()).collect();
            let y = eval_f64(net, &x);
            let best = (0..y.len()).max_by(|a, b| y[*a].total_cmp(&y[*b])).unwrap();
            assert!(set.contains(&best), "case {k}: action {best} is the argmax at {x:?} but not in {set:?}");
        }
        checked += 1;
    }
    assert!(checked >= 30, "only {checked} multi-output cases");
    eprintln!("{checked} boxes: the exact argmax set is smaller than the overlap set in {tighter}");
}

/// Input splitting on one constraint `y_j <= t`, with `t` just below and just above the MILP's
/// minimum of `y_j`: never a wrong answer — a proof only where no input reaches `t`, a witness
/// (inside the box, below `t`) only where one does — and two constraints, one of which alone
/// rules the box out, proved. The three split rules take the cases in turn, 200,000 boxes each.
/// Input splitting alone may run out of boxes where a threshold sits 1e-3 below a minimum (case
/// 210 needs 17,682,418 with the adaptive rule; `property.rs` then hands the disjunct to the
/// engine with ReLU branch and bound): at most 3 of the 1,263 queries stay open.
#[test]
fn input_splitting_decides_thresholds_either_side_of_the_milp_minimum() {
    use magnets::verify::bounds::NetF64;
    use magnets::verify::input_split::{decide_conjunction, Search, SplitRule};
    use magnets::verify::vnnlib::Constraint;
    use std::sync::atomic::AtomicBool;
    let stop = AtomicBool::new(false);
    let (mut proved, mut found, mut open, mut queries) = (0, 0, Vec::new(), 0);
    for (k, (net, bx, want)) in cases().iter().enumerate() {
        let f = NetF64::from_net(net);
        let n_out = want.len();
        for (j, (wmin, wmax)) in want.iter().enumerate() {
            // a gap of 1e-3 relative: the MILP's optimum is exact to its own 1e-9 or so
            let gap = 1e-3 * (1.0 + wmin.abs().max(wmax.abs()));
            let below = |t: f64| {
                let mut coef = vec![0.0; n_out];
                coef[j] = 1.0;
                Constraint { coef, constant: -t }
            };
            let above = |t: f64| {
                let mut coef = vec![0.0; n_out];
                coef[j] = -1.0;
                Constraint { coef, constant: t }
            };
            // every rule, in turn over the cases
            let rule = [SplitRule::Adaptive, SplitRule::LookAhead, SplitRule::Smear][(k + j) % 3];
            let run = |cons: &[Constraint]| {
                decide_conjunction(&f, cons, bx, rule, 200_000, None, &stop, |x| Some(x.to_vec())).0
            };
            for (what, cons, holds) in [
                ("y <= min - gap", vec![below(wmin - gap)], false),
                ("y <= min + gap", vec![below(wmin + gap)], true),
                ("y <= min + gap and y >= max + gap", vec![below(wmin + gap), above(wmax + gap)], false),
            ] {
                queries += 1;
                match run(&cons) {
                    Search::Proved if !holds => proved += 1,
                    Search::Witness(x) if holds => {
                        assert!(
                            x.iter().zip(bx).all(|(v, (l, h))| v >= l && v <= h),
                            "case {k}: witness outside the box"
                        );
                        assert!(eval_f64(net, &x)[j] <= wmin + gap, "case {k} output {j}: not a witness");
                        found += 1;
                    }
                    Search::Open { timed_out: false } => open.push((k, j, what)),
                    other => panic!("case {k} output {j} ({rule:?}): {what} is {holds} by the MILP, got {other:?}"),
                }
            }
        }
    }
    eprintln!("input splitting: {queries} queries: {proved} proved, {found} witnesses, as the MILP's ranges say; open: {open:?}");
    assert!(found >= 200);
    assert!(open.len() <= 3, "{} of {queries} open: {open:?}", open.len());
}
