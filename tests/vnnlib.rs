//! VNN-LIB properties and ONNX networks as other tools write them: the committed instances of
//! tests/fixtures/vnncomp (benches/vnncomp/make_instances.py --small) decided through the
//! command line and held to the big-M MILP's answers and Marabou's, every counterexample run in
//! onnxruntime; the ONNX reader against onnxruntime on every export style; bad input.

use magnets::verify::vnnlib;
use prost::Message;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/vnncomp")
}

fn helper(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/helpers").join(name)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("magnets-vnnlib-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn magnets(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_magnets")).args(args).output().expect("run magnets")
}

/// `csv` rows as maps from the header's names (no quoting in these files).
fn read_csv(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines.map(|l| head.iter().cloned().zip(l.split(',').map(String::from)).collect()).collect()
}

#[test]
fn instances_agree_with_the_milp_and_marabou_and_counterexamples_run_in_onnxruntime() {
    let root = fixtures();
    let reference = read_csv(&root.join("reference.csv"));
    let marabou: HashMap<String, String> = read_csv(&root.join("results_marabou.csv"))
        .into_iter()
        .map(|r| (r["vnnlib"].clone(), r["result"].clone()))
        .collect();
    let out_dir = scratch("instances");
    let (mut sat, mut unsat, mut checked, mut with_marabou) = (0, 0, 0, 0);
    for r in &reference {
        let (onnx, prop) = (root.join(&r["onnx"]), root.join(&r["vnnlib"]));
        let result = out_dir.join(Path::new(&r["vnnlib"]).file_name().unwrap()).with_extension("txt");
        let out = magnets(&[
            "verify",
            "--net",
            onnx.to_str().unwrap(),
            "--vnnlib",
            prop.to_str().unwrap(),
            "--timeout",
            "60",
            "--out",
            result.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}: {}", r["vnnlib"], String::from_utf8_lossy(&out.stderr));
        let text = std::fs::read_to_string(&result).unwrap();
        let answer = text.lines().next().unwrap();
        assert_eq!(answer, r["milp"], "{}: ours {answer}, the MILP {} (s* = {})", r["vnnlib"], r["milp"], r["margin"]);
        if let Some(m) = marabou.get(&r["vnnlib"]).filter(|m| *m == "sat" || *m == "unsat") {
            assert_eq!(answer, m, "{}: ours {answer}, Marabou {m}", r["vnnlib"]);
            with_marabou += 1;
        }
        if answer == "sat" {
            sat += 1;
            let c = Command::new("python3")
                .arg(helper("check_counterexample.py"))
                .args([&onnx, &prop, &result])
                .output()
                .unwrap();
            match c.status.code() {
                Some(3) if std::env::var_os("MAGNETS_REQUIRE_ONNXRUNTIME").is_some() => {
                    panic!("onnxruntime is required (MAGNETS_REQUIRE_ONNXRUNTIME) but missing")
                }
                Some(3) => eprintln!("onnxruntime missing: counterexamples not run"),
                Some(0) => checked += 1,
                _ => panic!(
                    "{}: counterexample fails in onnxruntime: {}",
                    r["vnnlib"],
                    String::from_utf8_lossy(&c.stderr)
                ),
            }
        } else {
            unsat += 1;
        }
    }
    assert!(sat >= 5 && unsat >= 5, "the fixture needs both answers ({sat} sat, {unsat} unsat)");
    assert!(with_marabou >= reference.len() / 2, "Marabou answered only {with_marabou}");
    eprintln!("{} instances: {sat} sat ({checked} counterexamples checked in onnxruntime), {unsat} unsat; {with_marabou} also answered by Marabou", reference.len());
}

/// Whether `net` (read from `path`) computes at `points` what onnxruntime computes from the file,
/// within 1e-5 relative (a mismatch fails the test); `false`: onnxruntime is missing (a failure
/// where MAGNETS_REQUIRE_ONNXRUNTIME is set), skip.
fn computes_what_onnxruntime_computes(
    name: &str,
    path: &Path,
    net: &magnets::nn::ReluNet,
    points: &[Vec<f32>],
    scratch_dir: &Path,
) -> bool {
    let pts = scratch_dir.join(format!("{name}.json"));
    std::fs::write(&pts, serde_json::to_string(points).unwrap()).unwrap();
    let out = Command::new("python3").arg(helper("onnx_eval.py")).arg(path).arg(&pts).output().unwrap();
    if out.status.code() == Some(3) {
        assert!(std::env::var_os("MAGNETS_REQUIRE_ONNXRUNTIME").is_none(), "onnxruntime is required but missing");
        eprintln!("onnxruntime missing: skipped");
        return false;
    }
    assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    for (x, line) in points.iter().zip(String::from_utf8_lossy(&out.stdout).lines()) {
        let want: Vec<f32> = line.split(' ').map(|v| v.parse().unwrap()).collect();
        let got = net.eval(x);
        assert_eq!(got.len(), want.len(), "{name}");
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-5 * (1.0 + w.abs()), "{name} at {x:?}: ours {got:?}, onnxruntime {want:?}");
        }
    }
    true
}

#[test]
fn onnx_reader_matches_onnxruntime_on_every_export_style() {
    let root = fixtures().join("onnx");
    let dir = scratch("styles");
    let mut styles = std::collections::BTreeSet::new();
    for e in std::fs::read_dir(&root).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if name.contains(".marabou.") {
            continue;
        }
        let net = match magnets::policy::read_net_file(&path).unwrap() {
            magnets::policy::NetFile::Net { net, .. } => net,
            _ => panic!("{name}: read as a policy"),
        };
        let points: Vec<Vec<f32>> =
            (0..8).map(|k| (0..net.in_dim()).map(|i| ((k * 7 + i * 3) % 11) as f32 / 5.0 - 1.0).collect()).collect();
        if !computes_what_onnxruntime_computes(&name, &path, &net, &points, &dir) {
            return;
        }
        // make_instances.py's six torch styles (`_s<k>`), and tf2onnx's two (`tf2onnx_<style>_`)
        let style = match name.strip_prefix("tf2onnx_") {
            Some(rest) => rest.split('_').next().unwrap().to_string(),
            None => name.split("_s").last().unwrap()[..1].to_string(),
        };
        styles.insert(style);
    }
    assert_eq!(styles.len(), 8, "every export style is in the fixture: {styles:?}");
}

/// BatchNormalization (on a hidden layer and on the input) and Dropout fold into the affine
/// maps: the networks read compute what onnxruntime computes; a training-mode graph is refused.
#[test]
fn batch_normalization_and_dropout_fold_as_onnxruntime_computes() {
    // made by tests/fixtures/onnx_ops/make_folded_ops.py
    let dir = fixtures().parent().unwrap().join("onnx_ops");
    let scratch_dir = scratch("folded_ops");
    for name in ["bn_hidden", "bn_input"] {
        let path = dir.join(format!("{name}.onnx"));
        let net = match magnets::policy::read_net_file(&path).unwrap() {
            magnets::policy::NetFile::Net { net, .. } => net,
            _ => panic!("{name}: read as a policy"),
        };
        assert_eq!(net.in_dim(), 4, "{name}");
        let points: Vec<Vec<f32>> =
            (0..16).map(|k| (0..4).map(|i| ((k * 5 + i * 3) % 13) as f32 / 4.0 - 1.5).collect()).collect();
        if !computes_what_onnxruntime_computes(name, &path, &net, &points, &scratch_dir) {
            return;
        }
    }
    let err = magnets::policy::read_net_file(&dir.join("bn_training.onnx")).err().expect("a training graph is refused");
    assert!(err.to_string().contains("training_mode"), "{err}");
}

/// Our exporter's model of a small network, with `edit` applied, as bytes.
fn edited_model(edit: impl Fn(&mut magnets::nn::onnx::proto::ModelProto)) -> Vec<u8> {
    let net = magnets::nn::ReluNet::new(vec![
        magnets::nn::Dense::new(vec![vec![1.0, -1.0], vec![0.5, 2.0]], vec![0.0, 0.1], true).unwrap(),
        magnets::nn::Dense::new(vec![vec![1.0, 1.0]], vec![0.0], false).unwrap(),
    ])
    .unwrap();
    let mut m = magnets::nn::onnx::model(&net, "", "");
    edit(&mut m);
    m.encode_to_vec()
}

const PROP: &str = "(declare-const X_0 Real)\n(declare-const X_1 Real)\n(declare-const Y_0 Real)\n\
                    (assert (>= X_0 -1))\n(assert (<= X_0 1))\n(assert (>= X_1 -1))\n(assert (<= X_1 1))\n\
                    (assert (>= Y_0 100))\n";

/// One error line, a failure status, no panic.
fn assert_one_clear_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "should fail: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "'{needle}' not in: {err}");
}

#[test]
fn bad_input_gets_one_clear_line() {
    let dir = scratch("bad");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good_net = write("good.onnx", &edited_model(|_| {}));
    let good_prop = write("good.vnnlib", PROP.as_bytes());
    let run = |net: &str, prop: &str, extra: &[&str]| {
        let mut args = vec!["verify", "--net", net, "--vnnlib", prop];
        args.extend_from_slice(extra);
        magnets(&args)
    };
    // the good pair answers unsat (Y_0 <= 3.1 over the box), exit 0
    let ok = run(&good_net, &good_prop, &["--timeout", "10"]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert_eq!(String::from_utf8_lossy(&ok.stdout), "unsat\n");

    let junk = write("junk.onnx", b"\x08\x07this is not a protobuf \xff\xff\xff");
    assert_one_clear_error(&run(&junk, &good_prop, &[]), "not an ONNX model");
    let sigmoid =
        write("sigmoid.onnx", &edited_model(|m| m.graph.as_mut().unwrap().node[1].op_type = "Sigmoid".into()));
    assert_one_clear_error(&run(&sigmoid, &good_prop, &[]), "op Sigmoid is not read");
    let conv = write("conv.onnx", &edited_model(|m| m.graph.as_mut().unwrap().node[0].op_type = "Conv".into()));
    assert_one_clear_error(&run(&conv, &good_prop, &[]), "node 'layer0_gemm' (Conv)");

    let syntax = write("syntax.vnnlib", b"(declare-const X_0 Real)\n(declare-const Y_0 Real)\n(assert (<= X_0 1)\n");
    assert_one_clear_error(&run(&good_net, &syntax, &[]), "line 3, column 1: this '(' is never closed");
    let range = write("range.vnnlib", PROP.replace("(>= Y_0 100)", "(>= Y_3 100)").as_bytes());
    assert_one_clear_error(&run(&good_net, &range, &[]), "Y_3 is not declared");
    let missing = write("missing.vnnlib", PROP.replace("(assert (<= X_1 1))\n", "").as_bytes());
    assert_one_clear_error(&run(&good_net, &missing, &[]), "X_1 has no upper bound");
    let nonbox = write("nonbox.vnnlib", PROP.replace("(<= X_1 1)", "(<= (+ X_0 X_1) 1)").as_bytes());
    assert_one_clear_error(&run(&good_net, &nonbox, &[]), "not a box bound");
    let dims = write(
        "dims.vnnlib",
        format!("(declare-const X_2 Real)\n(assert (>= X_2 0))\n(assert (<= X_2 1))\n{PROP}").as_bytes(),
    );
    assert_one_clear_error(&run(&good_net, &dims, &[]), "declares 3 inputs and 1 outputs, but");
    // a deadline that passes while the files are read: the answer is `timeout`, exit 0
    let late = run(&good_net, &good_prop, &["--timeout", "0.000001"]);
    assert!(late.status.success(), "{}", String::from_utf8_lossy(&late.stderr));
    assert_eq!(String::from_utf8_lossy(&late.stdout), "timeout\n");
    for t in ["0", "-5", "nan"] {
        assert_one_clear_error(&run(&good_net, &good_prop, &["--timeout", t]), "--timeout must be a positive number");
    }
}

#[test]
fn vnnlib_reads_disjunctions_sums_and_comments() {
    let text = "; a comment\n(declare-const X_0 Real) (declare-const X_1 Real)\n(declare-const Y_0 Real)(declare-const Y_1 Real)\n\
                (assert (and (>= X_0 -0.5) (<= X_0 0.5)))\n(assert (<= -1e-1 X_1)) (assert (>= 2 X_1)) ; bounds\n\
                (assert (or (and (>= Y_0 Y_1)) (and (<= (+ Y_0 (* 2 Y_1)) (- 3)) (> Y_1 0.25))))\n";
    let p = vnnlib::parse(text).unwrap();
    assert_eq!((p.n_inputs, p.n_outputs), (2, 2));
    assert_eq!(p.disjuncts.len(), 2);
    assert_eq!(p.disjuncts[0].bx, vec![(-0.5, 0.5), (-0.1, 2.0)]);
    // Y_1 - Y_0 <= 0
    assert_eq!(p.disjuncts[0].constraints[0].coef, vec![-1.0, 1.0]);
    // Y_0 + 2 Y_1 + 3 <= 0 and 0.25 - Y_1 <= 0
    let c = &p.disjuncts[1].constraints;
    assert_eq!((c[0].coef.clone(), c[0].constant), (vec![1.0, 2.0], 3.0));
    assert_eq!((c[1].coef.clone(), c[1].constant), (vec![0.0, -1.0], 0.25));
    // a disjunction of input boxes
    let boxes = "(declare-const X_0 Real)(declare-const Y_0 Real)(assert (or (and (>= X_0 0) (<= X_0 1)) (and (>= X_0 2) (<= X_0 3))))(assert (<= Y_0 0))";
    let p = vnnlib::parse(boxes).unwrap();
    assert_eq!(p.disjuncts.iter().map(|d| d.bx.clone()).collect::<Vec<_>>(), vec![vec![(0.0, 1.0)], vec![(2.0, 3.0)]]);
    let e = vnnlib::parse("(declare-const X_0 Real)\n  (declare-const Z_0 Real)").unwrap_err();
    assert_eq!((e.line, e.col), (2, 18), "{e}");
}

#[test]
fn a_stable_baselines3_policy_exported_to_onnx_acts_as_it_does_in_sb3() {
    let dir = scratch("sb3");
    let onnx = dir.join("sb3_actor.onnx");
    let points: Vec<Vec<f32>> =
        (0..16).map(|k| (0..4).map(|i| ((k * 5 + i * 7) % 13) as f32 / 6.0 - 1.0).collect()).collect();
    let pts = dir.join("points.json");
    std::fs::write(&pts, serde_json::to_string(&points).unwrap()).unwrap();
    let out = Command::new("python3").arg(helper("sb3_policy_onnx.py")).arg(&onnx).arg(&pts).output().unwrap();
    if out.status.code() == Some(3) {
        // CI installs SB3 and sets MAGNETS_REQUIRE_SB3=1: there a missing SB3 fails
        assert_ne!(
            std::env::var("MAGNETS_REQUIRE_SB3").as_deref(),
            Ok("1"),
            "MAGNETS_REQUIRE_SB3=1 but stable-baselines3 is missing: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("stable-baselines3 missing: skipped");
        return;
    }
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (policy, _) = magnets::policy::PolicyFile::load_for(&onnx, "cartpole").unwrap();
    let net = policy.relu_net().unwrap();
    for (x, line) in points.iter().zip(String::from_utf8_lossy(&out.stdout).lines()) {
        let (raw, _log_probs) = line.split_once(" | ").unwrap();
        let want: Vec<f32> = raw.split(' ').map(|v| v.parse().unwrap()).collect();
        let got = net.eval(x);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-5 * (1.0 + w.abs()), "at {x:?}: ours {got:?}, SB3 {want:?}");
        }
    }
    // and the command line takes it as a policy
    let p = onnx.to_str().unwrap();
    let eval = magnets(&["eval", "cartpole", "--policy", p, "--episodes", "3", "--json"]);
    assert!(eval.status.success(), "{}", String::from_utf8_lossy(&eval.stderr));
}

/// Networks TensorFlow users export with tf2onnx (a Keras model through a SavedModel, and a raw
/// tf.function; `tests/fixtures/tf2onnx/make_tf2onnx.py`) compute what TensorFlow computed.
#[test]
fn tf2onnx_networks_compute_what_tensorflow_computes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tf2onnx");
    let text = std::fs::read_to_string(root.join("tf2onnx_outputs.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = reference.as_object().unwrap();
    assert_eq!(cases.len(), 2);
    for (name, case) in cases {
        let path = fixtures().join("onnx").join(format!("{name}.onnx"));
        let net = magnets::policy::read_net_file(&path).unwrap().into_net("the test").unwrap();
        let floats = |v: &serde_json::Value| -> Vec<f32> {
            v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect()
        };
        for (x, want) in case["inputs"].as_array().unwrap().iter().zip(case["outputs"].as_array().unwrap()) {
            let (x, want) = (floats(x), floats(want));
            let got = net.eval(&x);
            assert_eq!(got.len(), want.len(), "{name}");
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() <= 1e-5 * (1.0 + w.abs()), "{name} at {x:?}: ours {got:?}, TensorFlow {want:?}");
            }
        }
    }
}
