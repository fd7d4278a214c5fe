//! A mutation fuzzer over the readers of every file a user hands us: ONNX, VNN-LIB, NNet and the
//! policy / network JSON. Each round takes a valid seed file, applies a few random mutations
//! (bit flips, interesting bytes, insertions, deletions, duplications, splices from another
//! seed, truncation, dictionary tokens), reads it, and — when it reads — runs what was read
//! (inference on a state, the property's objective). A panic anywhere is a failure; an error
//! is the right answer.
//!
//! CI runs each reader for a few seconds; the long runs are
//!   FUZZ_SECONDS=600 cargo test --release --test fuzz_readers -- --nocapture --test-threads 1
//! (the iteration counts are printed).

use magnets::envs::Space;
use magnets::nn::{Dense, Magnets, ReluNet};
use magnets::policy::{PolicyFile, PolicyKind, PolicyNet};
use magnets::verify::vnnlib;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::{Duration, Instant};

/// xorshift64*: a fuzzer needs speed and a seed, not statistical quality.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&[u8]] = &[
    b"(",
    b")",
    b"0",
    b"-1",
    b"1e308",
    b"-1e-308",
    b"nan",
    b"inf",
    b"4294967296",
    b"-9223372036854775808",
    b"X_0",
    b"Y_0",
    b"X_99999",
    b"(assert",
    b"(or",
    b"(and",
    b"(<=",
    b"(declare-const",
    b"Real",
    b"{",
    b"}",
    b"[",
    b"]",
    b"\"",
    b",",
    b":",
    b"null",
    b"\"relu\"",
    b"\"magnets\"",
    b"1e999",
    b"\n",
    b";",
    b"\xff\xfe",
    b"\x00",
];

fn mutate(rng: &mut Rng, data: &mut Vec<u8>, seeds: &[Vec<u8>]) {
    for _ in 0..1 + rng.below(4) {
        let len = data.len();
        match rng.below(9) {
            0 if len > 0 => {
                let i = rng.below(len);
                data[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                data[i] = [0u8, 0xff, 0x7f, 0x80, 0x01, b'9'][rng.below(6)];
            }
            2 => {
                let i = rng.below(len + 1);
                let n = 1 + rng.below(8);
                let bytes: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                data.splice(i..i, bytes);
            }
            3 if len > 0 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(64));
                data.drain(i..i + n);
            }
            4 if len > 0 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(64));
                let chunk = data[i..i + n].to_vec();
                let j = rng.below(len + 1);
                data.splice(j..j, chunk);
            }
            5 => {
                let other = &seeds[rng.below(seeds.len())];
                if !other.is_empty() {
                    let (a, b) = (rng.below(other.len()), rng.below(other.len()));
                    let (a, b) = (a.min(b), a.max(b));
                    let i = rng.below(len + 1);
                    data.splice(i..i, other[a..b].iter().copied());
                }
            }
            6 if len > 0 => data.truncate(rng.below(len)),
            7 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                let i = rng.below(len + 1);
                data.splice(i..i, t.iter().copied());
            }
            _ if len > 0 => {
                // a varint-ish large number in a binary format
                let i = rng.below(len);
                let n = (len - i).min(5);
                for b in &mut data[i..i + n] {
                    *b = 0xff;
                }
            }
            _ => {}
        }
    }
}

fn budget() -> Duration {
    let s: f64 = std::env::var("FUZZ_SECONDS").ok().and_then(|v| v.parse().ok()).unwrap_or(3.0);
    Duration::from_secs_f64(s)
}

/// Fuzz `read` from `seeds` for the budget; a panic fails with the input that caused it.
fn fuzz(name: &str, seeds: Vec<Vec<u8>>, read: impl Fn(&[u8]) -> bool) {
    assert!(!seeds.is_empty(), "{name}: no seeds");
    for s in &seeds {
        assert!(read(s), "{name}: a seed does not read");
    }
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ name.len() as u64);
    let t = Instant::now();
    let (mut runs, mut accepted) = (0u64, 0u64);
    while t.elapsed() < budget() {
        let mut data = seeds[rng.below(seeds.len())].clone();
        mutate(&mut rng, &mut data, &seeds);
        match catch_unwind(AssertUnwindSafe(|| read(&data))) {
            Ok(ok) => accepted += ok as u64,
            Err(_) => {
                let dump = std::env::temp_dir().join(format!("fuzz-{name}-crash.bin"));
                std::fs::write(&dump, &data).unwrap();
                panic!("{name}: the reader panicked on the input saved to {}", dump.display());
            }
        }
        runs += 1;
    }
    eprintln!("{name}: {runs} inputs in {:.0} s, {accepted} read, no panic", t.elapsed().as_secs_f64());
}

fn fixture_files(dir: &str, ext: &str) -> Vec<Vec<u8>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut out: Vec<Vec<u8>> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(ext))
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    out.sort();
    out
}

fn small_net() -> ReluNet {
    ReluNet::new(vec![
        Dense::new(vec![vec![1.0, -0.5, 0.25], vec![0.5, 2.0, -1.0]], vec![0.1, -0.2], true).unwrap(),
        Dense::new(vec![vec![1.0, 1.0], vec![-1.0, 0.5]], vec![0.0, 0.3], false).unwrap(),
    ])
    .unwrap()
}

#[test]
fn onnx_reader_never_panics() {
    let mut seeds = fixture_files("tests/fixtures/vnncomp/onnx", ".onnx");
    // BatchNormalization and Dropout (every seed reads: not the training graph, which is refused)
    seeds.extend(fixture_files("tests/fixtures/onnx_ops", "_hidden.onnx"));
    seeds.extend(fixture_files("tests/fixtures/onnx_ops", "_input.onnx"));
    fuzz("onnx", seeds, |b| match magnets::nn::onnx::import(b, "fuzz") {
        Ok(n) => {
            let x = vec![0.5f32; n.net.in_dim()];
            let _ = n.net.eval(&x);
            let _ = n.exact.eval_all(&vec![0.5; n.net.in_dim()]);
            true
        }
        Err(_) => false,
    });
}

#[test]
fn vnnlib_reader_never_panics() {
    fuzz("vnnlib", fixture_files("tests/fixtures/vnncomp/vnnlib", ".vnnlib"), |b| {
        match vnnlib::parse(&String::from_utf8_lossy(b)) {
            Ok(p) => {
                // the property's objectives over a network of its sizes
                let net = ReluNet::new(vec![Dense::new(
                    vec![vec![0.5; p.n_inputs]; p.n_outputs.min(64)],
                    vec![0.0; p.n_outputs.min(64)],
                    false,
                )
                .unwrap()])
                .unwrap();
                if p.n_outputs <= 64 {
                    let f = magnets::nn::NetF64::from_net(&net);
                    for d in p.disjuncts.iter().take(4) {
                        let g = magnets::verify::property::objective(&f, &d.constraints);
                        let _ = g.eval_all(&d.bx.iter().map(|(l, _)| *l).collect::<Vec<_>>());
                    }
                }
                true
            }
            Err(_) => false,
        }
    });
}

#[test]
fn nnet_reader_never_panics() {
    let net = small_net();
    let seeds = vec![
        magnets::nn::nnet::to_string(&net, &[-1.0, -2.0, -3.0], &[1.0, 2.0, 3.0]).into_bytes(),
        magnets::nn::nnet::to_string(&ReluNet::new(vec![net.layers()[0].clone()]).unwrap(), &[0.0; 3], &[1.0; 3])
            .into_bytes(),
    ];
    fuzz("nnet", seeds, |b| match magnets::nn::nnet::parse(&String::from_utf8_lossy(b), "fuzz") {
        Ok(n) => {
            let _ = n.net.eval(&vec![0.0; n.net.in_dim()]);
            true
        }
        Err(_) => false,
    });
}

#[test]
fn policy_json_reader_never_panics() {
    let relu = PolicyFile {
        env: "CartPole-v1".into(),
        kind: PolicyKind::Original,
        action_space: Space::Discrete(2),
        layer_m: None,
        net: PolicyNet::Relu(
            ReluNet::new(vec![
                Dense::new(vec![vec![0.1, 0.2, 0.3, 0.4]; 3], vec![0.0; 3], true).unwrap(),
                Dense::new(vec![vec![1.0, -1.0, 0.5]; 2], vec![0.0; 2], false).unwrap(),
            ])
            .unwrap(),
        ),
        log_std: None,
        live_neurons: None,
    };
    let body = ReluNet::new(vec![Dense::new(vec![vec![0.5; 4]; 2], vec![0.0; 2], true).unwrap()]).unwrap();
    let magnets_policy = PolicyFile {
        kind: PolicyKind::Magnets,
        action_space: Space::Box(magnets::envs::BoxSpace::new(vec![-1.0], vec![1.0])),
        env: "MountainCarContinuous-v0".into(),
        layer_m: Some(2),
        net: PolicyNet::Magnets(
            Magnets::new(
                vec![
                    ReluNet::new(vec![
                        Dense::new(vec![vec![0.5, 0.5]; 2], vec![0.0; 2], true).unwrap(),
                        Dense::new(vec![vec![1.0, 1.0]], vec![0.0], true).unwrap(),
                    ])
                    .unwrap(),
                    ReluNet::new(vec![
                        Dense::new(vec![vec![-0.5, 0.5]; 2], vec![0.1; 2], true).unwrap(),
                        Dense::new(vec![vec![1.0, -1.0]], vec![0.0], true).unwrap(),
                    ])
                    .unwrap(),
                ],
                Dense::new(vec![vec![1.0, 1.0]], vec![0.0], false).unwrap(),
            )
            .unwrap(),
        ),
        log_std: Some(vec![0.0]),
        live_neurons: None,
    };
    let seeds = vec![
        serde_json::to_vec(&relu).unwrap(),
        serde_json::to_vec(&magnets_policy).unwrap(),
        serde_json::to_vec(&body).unwrap(),
        serde_json::to_vec(&small_net()).unwrap(),
    ];
    fuzz("policy_json", seeds, |b| {
        if let Ok(p) = serde_json::from_slice::<PolicyFile>(b) {
            if p.validate("fuzz").is_err() {
                return false;
            }
            let net = p.relu_net().unwrap();
            let _ = net.eval(&vec![0.1; net.in_dim()]);
            return true;
        }
        match serde_json::from_slice::<ReluNet>(b) {
            Ok(n) => {
                let _ = n.eval(&vec![0.1; n.in_dim()]);
                true
            }
            Err(_) => false,
        }
    });
}
