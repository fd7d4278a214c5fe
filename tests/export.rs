//! Exported programs against the IR: the C program (built with the host `cc`), the Python
//! program (run with `python3`) and the Rust module (built with `rustc`) on 10,000 random
//! states; ONNX in onnxruntime; the NNet and ONNX files read back; VNN-LIB claims against
//! samples; and, where avr-gcc and simavr are installed, the AVR build on simavr.

use magnets::envs::{BoxSpace, Space};
use magnets::export::{self, ExportInput, Format};
use magnets::nn::{DecisionTree, Dense, Guard, Leaf, Magnets, Node, ReluNet};
use magnets::policy::{PolicyFile, PolicyKind, PolicyNet};
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;

const STATES: usize = 10_000;
const TOL: f64 = 1e-5;
const ARGMAX_MARGIN: f32 = 1e-4;

fn dense(rng: &mut rand::rngs::StdRng, n_in: usize, n_out: usize, relu: bool) -> Dense {
    let scale = 1.5 / (n_in as f32).sqrt();
    let w = (0..n_out).map(|_| (0..n_in).map(|_| scale * (2.0 * rng.random::<f32>() - 1.0)).collect()).collect();
    let b = (0..n_out).map(|_| 0.5 * (2.0 * rng.random::<f32>() - 1.0)).collect();
    Dense::new(w, b, relu).unwrap()
}

fn cartpole_space() -> (Vec<String>, BoxSpace) {
    let spec = magnets::envs::make("cartpole").unwrap().spec().clone();
    (spec.observation_names, spec.observation_space)
}

/// A MAGNets CartPole policy with random weights: Layer-M 4 with neuron 2 dead, k = 8, and one
/// hidden unit that is zero everywhere (so pruning is exercised).
fn magnets_cartpole() -> PolicyFile {
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut nets = Vec::new();
    for k in 0..3 {
        let mut first = dense(&mut rng, 4, 8, true);
        if k == 1 {
            let mut rows = first.rows();
            rows[3] = vec![0.0; 4];
            let mut b = first.biases().to_vec();
            b[3] = -0.2;
            first = Dense::new(rows, b, true).unwrap();
        }
        nets.push(ReluNet::new(vec![first, dense(&mut rng, 8, 8, true), dense(&mut rng, 8, 1, true)]).unwrap());
    }
    let head = dense(&mut rng, 3, 2, false);
    PolicyFile {
        env: "CartPole-v1".into(),
        kind: PolicyKind::Magnets,
        action_space: Space::Discrete(2),
        layer_m: Some(4),
        net: PolicyNet::Magnets(Magnets::new(nets, head).unwrap()),
        log_std: None,
        live_neurons: Some(vec![0, 1, 3]),
    }
}

/// An original-sized CartPole policy (64 x 64 tanh-free ReLU MLP) with random weights.
fn original_cartpole() -> PolicyFile {
    let mut rng = rand::rngs::StdRng::seed_from_u64(8);
    let net =
        ReluNet::new(vec![dense(&mut rng, 4, 64, true), dense(&mut rng, 64, 64, true), dense(&mut rng, 64, 2, false)])
            .unwrap();
    PolicyFile {
        env: "CartPole-v1".into(),
        kind: PolicyKind::Original,
        action_space: Space::Discrete(2),
        layer_m: None,
        net: PolicyNet::Relu(net),
        log_std: None,
        live_neurons: None,
    }
}

/// A continuous MAGNets Pendulum policy (Layer-M 2, k = 4): outputs the torque mean.
fn magnets_pendulum() -> PolicyFile {
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let nets = (0..2)
        .map(|_| {
            ReluNet::new(vec![dense(&mut rng, 3, 4, true), dense(&mut rng, 4, 4, true), dense(&mut rng, 4, 1, true)])
                .unwrap()
        })
        .collect();
    let head = Dense::new(vec![vec![2.5, -3.0]], vec![0.1], false).unwrap();
    PolicyFile {
        env: "Pendulum-v1".into(),
        kind: PolicyKind::Magnets,
        action_space: Space::Box(BoxSpace::new(vec![-2.0], vec![2.0])),
        layer_m: Some(2),
        net: PolicyNet::Magnets(Magnets::new(nets, head).unwrap()),
        log_std: Some(vec![-0.5]),
        live_neurons: Some(vec![0, 1]),
    }
}

/// A full decision tree of `depth` over `space`'s states, alternating axis and oblique guards
/// whose thresholds split sampled states, with action leaves (`actions`) or affine ones.
fn random_tree(space: &BoxSpace, depth: usize, actions: Option<usize>, out_dim: usize, seed: u64) -> DecisionTree {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let n = space.low.len();
    let samples = export::sample_states(space, 64, seed);
    let mut nodes = Vec::new();
    let guards = (1 << depth) - 1;
    for g in 0..guards {
        let terms = if g % 2 == 0 {
            vec![(rng.random_range(0..n), 1.0)]
        } else {
            (0..n).map(|i| (i, 2.0 * rng.random::<f32>() - 1.0)).collect()
        };
        let guard = Guard { terms, threshold: 0.0 };
        let s = &samples[rng.random_range(0..samples.len())];
        let threshold = guard.value(s);
        nodes.push(Node::Split { guard: Guard { threshold, ..guard }, then: 2 * g + 1, otherwise: 2 * g + 2 });
    }
    for l in 0..(1 << depth) {
        nodes.push(Node::Leaf(match actions {
            Some(a) => Leaf::Action(l % a),
            None => Leaf::Affine {
                bias: (0..out_dim).map(|_| 2.0 * rng.random::<f32>() - 1.0).collect(),
                terms: (0..out_dim).map(|_| (0..n).map(|i| (i, 2.0 * rng.random::<f32>() - 1.0)).collect()).collect(),
            },
        }));
    }
    DecisionTree::new(n, out_dim, nodes).unwrap()
}

fn tree_policy(env: &str, kind: PolicyKind, action_space: Space, tree: DecisionTree) -> PolicyFile {
    PolicyFile {
        env: env.into(),
        kind,
        action_space,
        layer_m: None,
        net: PolicyNet::Tree(tree),
        log_std: None,
        live_neurons: None,
    }
}

#[test]
fn decision_tree_programs_match_the_ir() {
    let (names, space) = cartpole_space();
    let tree = random_tree(&space, 4, Some(2), 2, 3);
    let policy = tree_policy("CartPole-v1", PolicyKind::Viper, Space::Discrete(2), tree);
    programs_match_ir("viper-cartpole", &policy, names, space);
}

#[test]
fn affine_leaf_programs_match_the_ir() {
    let spec = magnets::envs::make("pendulum").unwrap().spec().clone();
    let tree = random_tree(&spec.observation_space, 2, None, 1, 5);
    let policy = tree_policy("Pendulum-v1", PolicyKind::Pirl, spec.action_space.clone(), tree);
    programs_match_ir("pirl-pendulum", &policy, spec.observation_names, spec.observation_space);
}

#[test]
fn a_tree_is_not_written_as_a_network() {
    let (names, space) = cartpole_space();
    let policy =
        tree_policy("CartPole-v1", PolicyKind::Viper, Space::Discrete(2), random_tree(&space, 2, Some(2), 2, 1));
    let dir = scratch("tree-onnx");
    let err = export::export(&input_of(&policy, names, space), &[Format::Python, Format::Onnx], &dir).unwrap_err();
    assert!(err.to_string().contains("exports as python, c or rust"), "{err}");
    assert!(!dir.join("policy.py").exists(), "nothing written before the error");
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("magnets-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Per state: outputs and the action (index, or the clipped vector).
type Answers = Vec<(Vec<f64>, Vec<f64>)>;

fn parse_answers(text: &str) -> Answers {
    text.lines()
        .map(|l| {
            let (o, a) = l.split_once('|').unwrap_or((l, ""));
            let nums = |s: &str| s.split_whitespace().map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>();
            (nums(o), nums(a))
        })
        .collect()
}

/// Compare a program's answers with the IR's: outputs within TOL; the same discrete action
/// wherever the IR's top two logits differ by more than ARGMAX_MARGIN; the same clipped action.
fn check(what: &str, policy: &PolicyFile, states: &[Vec<f32>], got: &Answers) {
    assert_eq!(got.len(), states.len(), "{what}: one answer per state");
    let mut runner = policy.runner();
    let mut checked_actions = 0;
    let mut max_err = 0.0f64;
    for (s, (outs, act)) in states.iter().zip(got) {
        let ir = runner.outputs(s).to_vec();
        assert_eq!(outs.len(), ir.len(), "{what}: number of outputs");
        for (a, b) in outs.iter().zip(&ir) {
            let err = (a - *b as f64).abs();
            max_err = max_err.max(err);
            assert!(err <= TOL, "{what}: output {a} vs IR {b} on state {s:?}");
        }
        match runner.act(s) {
            magnets::policy::ActionOut::Discrete(a) => {
                let mut sorted = ir.clone();
                sorted.sort_by(|x, y| y.total_cmp(x));
                if sorted[0] - sorted[1] > ARGMAX_MARGIN {
                    assert_eq!(act, &vec![a as f64], "{what}: action on state {s:?}");
                    checked_actions += 1;
                }
            }
            magnets::policy::ActionOut::Continuous(c) => {
                for (x, y) in act.iter().zip(c) {
                    assert!((x - *y as f64).abs() <= TOL, "{what}: clipped action {x} vs {y}");
                }
                checked_actions += 1;
            }
        }
    }
    assert!(checked_actions > states.len() * 9 / 10, "{what}: only {checked_actions} actions compared");
    eprintln!("{what}: {} states, max |output - IR| = {max_err:.3e}, {checked_actions} actions equal", states.len());
}

fn input_of<'a>(policy: &'a PolicyFile, names: Vec<String>, space: BoxSpace) -> ExportInput<'a> {
    ExportInput { policy, names, observation_space: space, grid: None, report: None, decimals: None, c_tables: false }
}

fn write_states(dir: &Path, states: &[Vec<f32>]) -> PathBuf {
    let path = dir.join("states.json");
    std::fs::write(&path, serde_json::to_string(states).unwrap()).unwrap();
    path
}

const C_MAIN_DISCRETE: &str = r#"
#include <stdio.h>
#include "policy.h"
int main(void) {
    float s[MAGNETS_STATE_DIM], out[MAGNETS_OUTPUT_DIM];
    for (;;) {
        for (int i = 0; i < MAGNETS_STATE_DIM; i++) if (scanf("%f", &s[i]) != 1) return 0;
        magnets_outputs(s, out);
        for (int k = 0; k < MAGNETS_OUTPUT_DIM; k++) printf("%.9g ", out[k]);
        printf("| %d\n", magnets_act(s));
    }
}
"#;

const C_MAIN_CONTINUOUS: &str = r#"
#include <stdio.h>
#include "policy.h"
int main(void) {
    float s[MAGNETS_STATE_DIM], out[MAGNETS_OUTPUT_DIM], act[MAGNETS_OUTPUT_DIM];
    for (;;) {
        for (int i = 0; i < MAGNETS_STATE_DIM; i++) if (scanf("%f", &s[i]) != 1) return 0;
        magnets_outputs(s, out);
        magnets_act(s, act);
        for (int k = 0; k < MAGNETS_OUTPUT_DIM; k++) printf("%.9g ", out[k]);
        printf("|");
        for (int k = 0; k < MAGNETS_OUTPUT_DIM; k++) printf(" %.9g", act[k]);
        printf("\n");
    }
}
"#;

const RUST_MAIN_DISCRETE: &str = r#"
#[path = "policy.rs"]
mod policy;
use std::io::Read;
fn main() {
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).unwrap();
    let v: Vec<f32> = text.split_whitespace().map(|t| t.parse().unwrap()).collect();
    for s in v.chunks(policy::STATE_DIM) {
        let s: [f32; policy::STATE_DIM] = s.try_into().unwrap();
        let mut out = [0.0f32; policy::OUTPUT_DIM];
        policy::magnets_outputs(&s, &mut out);
        let o: Vec<String> = out.iter().map(|x| format!("{x:?}")).collect();
        println!("{} | {}", o.join(" "), policy::magnets_act(&s));
    }
}
"#;

const RUST_MAIN_CONTINUOUS: &str = r#"
#[path = "policy.rs"]
mod policy;
use std::io::Read;
fn main() {
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).unwrap();
    let v: Vec<f32> = text.split_whitespace().map(|t| t.parse().unwrap()).collect();
    for s in v.chunks(policy::STATE_DIM) {
        let s: [f32; policy::STATE_DIM] = s.try_into().unwrap();
        let (mut out, mut act) = ([0.0f32; policy::OUTPUT_DIM], [0.0f32; policy::OUTPUT_DIM]);
        policy::magnets_outputs(&s, &mut out);
        policy::magnets_act(&s, &mut act);
        let o: Vec<String> = out.iter().map(|x| format!("{x:?}")).collect();
        let a: Vec<String> = act.iter().map(|x| format!("{x:?}")).collect();
        println!("{} | {}", o.join(" "), a.join(" "));
    }
}
"#;

fn states_as_text(states: &[Vec<f32>]) -> String {
    states
        .iter()
        .map(|s| s.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join("\n")
}

fn run_with_stdin(cmd: &mut Command, input: &str) -> String {
    use std::io::Write;
    let mut child = cmd
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(out.status.success(), "{cmd:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// C, Python and Rust programs of `policy` against the IR on 10,000 states.
fn programs_match_ir(name: &str, policy: &PolicyFile, names: Vec<String>, space: BoxSpace) {
    let dir = scratch(name);
    let states = export::sample_states(&space, STATES, 11);
    let input = input_of(policy, names, space);
    export::export(&input, &[Format::Python, Format::Rust], &dir).unwrap();
    let continuous = matches!(policy.action_space, Space::Box(_));
    let text = states_as_text(&states);

    // C, with warnings as errors (the program must be clean C99): straight-line, then as tables
    let c_main = if continuous { C_MAIN_CONTINUOUS } else { C_MAIN_DISCRETE };
    for tables in [false, true] {
        let cdir = dir.join(if tables { "c_tables" } else { "c" });
        export::export(
            &ExportInput { c_tables: tables, ..input_of(policy, input.names.clone(), input.observation_space.clone()) },
            &[Format::C],
            &cdir,
        )
        .unwrap();
        std::fs::write(cdir.join("main.c"), c_main).unwrap();
        run(Command::new("cc").current_dir(&cdir).args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "policy.c",
            "main.c",
            "-o",
            "policy_c",
        ]));
        let c = parse_answers(&run_with_stdin(&mut Command::new(cdir.join("policy_c")), &text));
        check(&format!("{name}: C{}", if tables { " (tables)" } else { "" }), policy, &states, &c);
    }

    // Python, standard library only
    let states_file = write_states(&dir, &states);
    let helper = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/helpers/run_python_policy.py");
    let py = run(Command::new("python3").arg(&helper).arg(dir.join("policy.py")).arg(&states_file));
    check(&format!("{name}: Python"), policy, &states, &parse_answers(&py));

    // Rust: as a no_std library, then in a test binary
    std::fs::write(dir.join("lib.rs"), "#![no_std]\n#[path = \"policy.rs\"]\npub mod policy;\n").unwrap();
    run(Command::new("rustc").current_dir(&dir).args([
        "--edition",
        "2021",
        "--crate-type",
        "rlib",
        "-D",
        "warnings",
        "lib.rs",
        "-o",
        "libpolicy.rlib",
    ]));
    std::fs::write(dir.join("main.rs"), if continuous { RUST_MAIN_CONTINUOUS } else { RUST_MAIN_DISCRETE }).unwrap();
    run(Command::new("rustc").current_dir(&dir).args([
        "--edition",
        "2021",
        "-C",
        "opt-level=1",
        "-D",
        "warnings",
        "main.rs",
        "-o",
        "policy_rs",
    ]));
    let rs = parse_answers(&run_with_stdin(&mut Command::new(dir.join("policy_rs")), &text));
    check(&format!("{name}: Rust"), policy, &states, &rs);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn magnets_programs_match_the_ir() {
    let (names, space) = cartpole_space();
    programs_match_ir("magnets-cartpole", &magnets_cartpole(), names, space);
}

#[test]
fn continuous_magnets_programs_match_the_ir() {
    let spec = magnets::envs::make("pendulum").unwrap().spec().clone();
    programs_match_ir("magnets-pendulum", &magnets_pendulum(), spec.observation_names, spec.observation_space);
}

#[test]
fn original_size_programs_match_the_ir() {
    let (names, space) = cartpole_space();
    programs_match_ir("original-cartpole", &original_cartpole(), names, space);
}

#[test]
fn programs_name_the_state_and_drop_dead_units() {
    let (names, space) = cartpole_space();
    let policy = magnets_cartpole();
    let p = export::program_of(&input_of(&policy, names, space));
    assert_eq!(p.blocks.len(), 3, "one block per MAGNet");
    assert!(p.blocks[2].comment.contains("Layer-M neuron 3"), "{}", p.blocks[2].comment);
    assert!(p.notes.iter().any(|n| n.contains("dead Layer-M neurons removed") && n.ends_with(": 2")), "{:?}", p.notes);
    // the unit with zero weights and a negative bias is gone, and nothing reads it
    let names: Vec<&str> = p.blocks[1].units.iter().map(|u| u.name.as_str()).collect();
    assert!(!names.contains(&"m2_h1_4"), "{names:?}");
    assert_eq!(p.blocks[1].units.len(), 7 + 8 + 1);
    let py = magnets::export::python::write(&p);
    assert!(py.contains("cart_position, cart_velocity, pole_angle, pole_angular_velocity = state"));
    assert!(!py.contains("m2_h1_4"));
}

#[test]
fn onnx_runs_in_onnxruntime_and_reads_back() {
    let (names, space) = cartpole_space();
    let policy = magnets_cartpole();
    let dir = scratch("onnx");
    export::export(&input_of(&policy, names, space.clone()), &[Format::Onnx, Format::Nnet], &dir).unwrap();
    let net = policy.relu_net().unwrap();

    // read back by our own reader: the very same network
    let bytes = std::fs::read(dir.join("policy.onnx")).unwrap();
    assert_eq!(magnets::nn::onnx::read(&bytes, "policy.onnx").unwrap(), net);
    // NNet round trip: the same function (normalization is the identity)
    let nnet = magnets::nn::nnet::read(&dir.join("policy.nnet")).unwrap();
    let states = export::sample_states(&space, STATES, 12);
    for s in states.iter().take(1000) {
        assert_eq!(nnet.net.eval(s), net.eval(s), "NNet round trip on {s:?}");
    }

    let states_file = write_states(&dir, &states);
    let helper = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/helpers/run_onnx.py");
    let out = Command::new("python3").arg(&helper).arg(dir.join("policy.onnx")).arg(&states_file).output().unwrap();
    if out.status.code() == Some(3) && std::env::var("MAGNETS_REQUIRE_ONNXRUNTIME").as_deref() != Ok("1") {
        eprintln!("onnxruntime check skipped: {}", String::from_utf8_lossy(&out.stderr).trim());
        return;
    }
    assert!(out.status.success(), "onnxruntime: {}", String::from_utf8_lossy(&out.stderr));
    let rows = parse_answers(&String::from_utf8(out.stdout).unwrap());
    let mut runner = policy.runner();
    let mut max_err = 0.0f64;
    for (s, (o, _)) in states.iter().zip(&rows) {
        for (a, b) in o.iter().zip(runner.outputs(s)) {
            max_err = max_err.max((a - *b as f64).abs());
        }
    }
    assert_eq!(rows.len(), states.len());
    assert!(max_err <= TOL, "onnxruntime differs from the IR by {max_err}");
    eprintln!("onnxruntime: {} states, max |output - IR| = {max_err:.3e}", states.len());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The box of a VNN-LIB file, read from its text (independently of the grid code).
fn vnnlib_box(text: &str, dims: usize) -> Vec<(f64, f64)> {
    let mut bx = vec![(f64::NAN, f64::NAN); dims];
    for l in text.lines().filter(|l| l.starts_with("(assert (")) {
        let t: Vec<&str> = l.trim_start_matches("(assert (").trim_end_matches("))").split_whitespace().collect();
        if let [op, var, v] = t[..] {
            if let Some(i) = var.strip_prefix("X_") {
                let i: usize = i.parse().unwrap();
                let v: f64 = v.parse().unwrap();
                match op {
                    ">=" => bx[i].0 = v,
                    "<=" => bx[i].1 = v,
                    _ => panic!("unexpected {l}"),
                }
            }
        }
    }
    bx
}

#[test]
fn vnnlib_claims_hold_on_samples() {
    use magnets::verify::grid::{verify_policy, Grid, GridAxis, Method};
    let policy = magnets_cartpole();
    let (names, space) = cartpole_space();
    let axis = |min: f64, max: f64, step: f64| GridAxis { min, max, step, values: None };
    let grid =
        Grid { axes: vec![axis(-2.4, 2.4, 2.4), axis(-2.0, 2.0, 2.0), axis(-0.2, 0.2, 0.2), axis(-2.0, 2.0, 2.0)] };
    let report = verify_policy(&policy, &grid, Method::Exact(Default::default()), &|| {});
    let dir = scratch("vnnlib");
    let input = ExportInput { grid: Some(grid.clone()), report: Some(&report), ..input_of(&policy, names, space) };
    export::export(&input, &[Format::Vnnlib], &dir).unwrap();
    let expected = std::fs::read_to_string(dir.join("vnnlib/expected.csv")).unwrap();
    let instances = std::fs::read_to_string(dir.join("vnnlib/instances.csv")).unwrap();
    assert_eq!(instances.lines().count(), grid.len() * 2);
    assert!(instances.lines().all(|l| l.starts_with("policy.onnx,vnnlib/cube") && l.ends_with(",60")));
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let mut runner = policy.runner();
    let mut unsat = 0;
    for row in expected.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        let text = std::fs::read_to_string(dir.join(f[0])).unwrap();
        let bx = vnnlib_box(&text, 4);
        let a: usize = f[2].strip_prefix("action ").unwrap().parse().unwrap();
        assert!(text.contains(&format!("(assert (>= Y_{a} Y_{}))", 1 - a)), "{text}");
        if f[3] == "unsat" {
            unsat += 1;
            for _ in 0..200 {
                let x: Vec<f32> = bx.iter().map(|(lo, hi)| (lo + (hi - lo) * rng.random::<f64>()) as f32).collect();
                let o = runner.outputs(&x);
                assert!(o[a] < o[1 - a], "{}: action {a} is the argmax at {x:?}", f[0]);
            }
        }
    }
    assert!(unsat > 0, "some action is excluded somewhere");
    eprintln!("vnnlib: {} properties, {unsat} claimed unsat, none refuted by 200 samples each", grid.len() * 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn avr_build_matches_the_ir_on_simavr() {
    if let Err(line) = export::avr::tools_present() {
        assert!(std::env::var("MAGNETS_REQUIRE_AVR").as_deref() != Ok("1"), "{line}");
        eprintln!("{line}");
        return;
    }
    let (names, space) = cartpole_space();
    let policy = magnets_cartpole();
    let dir = scratch("avr");
    let outcome = export::profile_avr(&input_of(&policy, names, space), &dir, 5).unwrap();
    let export::avr::ProfileOutcome::Profiled(p) = outcome else { panic!("tools are present: {outcome:?}") };
    eprintln!("{}", export::avr::describe(&p));
    assert!(p.fits_uno, "{p:?}");
    assert_eq!(p.states, export::PROFILE_STATES);
    assert!(p.max_abs_error.unwrap() <= TOL, "{p:?}");
    assert_eq!(p.actions_agree, Some(p.states));
    // a 3 x (4-8-8-1) MAGNets policy has ~200 multiply-adds of soft float: thousands of cycles
    assert!(p.cycles_min.unwrap() > 1000, "{p:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A program that cannot fit the flash (a CartPole policy of 256 x 256: 67,072 multiplies, each
/// at least one 2-byte soft-float call as straight-line C, a 4-byte float as weight tables) is
/// not compiled — avr-gcc would take minutes on it — and the profile says why; the 64 x 64
/// policy's weight tables (18 KB) still are.
#[test]
fn avr_profile_skips_a_straight_line_program_past_the_flash() {
    if let Err(line) = export::avr::tools_present() {
        assert!(std::env::var("MAGNETS_REQUIRE_AVR").as_deref() != Ok("1"), "{line}");
        eprintln!("{line}");
        return;
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let net = ReluNet::new(vec![
        dense(&mut rng, 4, 256, true),
        dense(&mut rng, 256, 256, true),
        dense(&mut rng, 256, 2, false),
    ])
    .unwrap();
    let policy = PolicyFile { net: PolicyNet::Relu(net), ..original_cartpole() };
    let (names, space) = cartpole_space();
    let dir = scratch("avr-past-flash");
    let started = std::time::Instant::now();
    let outcome = export::profile_avr(&input_of(&policy, names.clone(), space.clone()), &dir, 5).unwrap();
    let export::avr::ProfileOutcome::Skipped(line) = outcome else { panic!("compiled: {outcome:?}") };
    assert!(line.contains("67072 multiplies") && line.contains("not compiled"), "{line}");
    assert!(!dir.join("policy.o").exists());
    eprintln!("{line} ({:.2} s)", started.elapsed().as_secs_f64());
    let tables = ExportInput { c_tables: true, ..input_of(&policy, names.clone(), space.clone()) };
    let outcome = export::profile_avr(&tables, &dir, 5).unwrap();
    let export::avr::ProfileOutcome::Skipped(line) = outcome else { panic!("compiled: {outcome:?}") };
    assert!(line.contains("as weight tables: 67072 multiplies need at least 268288 B"), "{line}");
    let small = original_cartpole();
    let tables = ExportInput { c_tables: true, ..input_of(&small, names, space) };
    let outcome = export::profile_avr(&tables, &dir, 5).unwrap();
    assert!(matches!(outcome, export::avr::ProfileOutcome::Profiled(_)), "{outcome:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
