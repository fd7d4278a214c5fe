//! The exact verifier's hot path: exact ranges over a grid's cubes for a CartPole-sized network
//! (4 -> 64 -> 64 -> 2, fan-in scaled Gaussian weights, seeded), the exact argmax sets of those
//! cubes, and the committed VNN-LIB instances of tests/fixtures/vnncomp decided end to end
//! (reading the files included).
//!
//! cargo bench --bench verify

use criterion::{criterion_group, criterion_main, Criterion};
use magnets::nn::{Dense, ReluNet};
use magnets::verify::grid::argmax_set;
use magnets::verify::{exact_range, ExactOptions, InputBox};
use rand::RngExt;
use std::path::Path;

fn random_net(sizes: &[usize], seed: u64) -> ReluNet {
    let mut rng = magnets::seeds::stream(seed, 0);
    let layers = sizes
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            let scale = (3.0 / w[0] as f32).sqrt();
            let rows =
                (0..w[1]).map(|_| (0..w[0]).map(|_| scale * (rng.random::<f32>() * 2.0 - 1.0)).collect()).collect();
            let b = (0..w[1]).map(|_| 0.3 * (rng.random::<f32>() * 2.0 - 1.0)).collect();
            Dense::new(rows, b, k + 2 < sizes.len()).unwrap()
        })
        .collect();
    ReluNet::new(layers).unwrap()
}

/// 16 cubes 0.1 wide per dimension (a random network varies far more than a trained policy
/// over CartPole's own cells).
fn cubes() -> Vec<InputBox> {
    (0..16)
        .map(|k| {
            let f = k as f64 / 16.0 - 0.5;
            vec![(f, f + 0.1), (-f, -f + 0.1), (0.5 * f, 0.5 * f + 0.1), (0.2 - f, 0.3 - f)]
        })
        .collect()
}

fn grid(c: &mut Criterion) {
    let net = random_net(&[4, 64, 64, 2], 7);
    let opts = ExactOptions { max_boxes: 2000, ..Default::default() };
    let cubes = cubes();
    let mut g = c.benchmark_group("verify");
    g.sample_size(10);
    g.bench_function("exact_ranges_16_cubes_4x64x64x2", |b| {
        b.iter(|| {
            cubes
                .iter()
                .map(|bx| exact_range(&net, bx, 0, &opts).max + exact_range(&net, bx, 1, &opts).min)
                .sum::<f64>()
        })
    });
    g.bench_function("argmax_sets_16_cubes_4x64x64x2", |b| {
        b.iter(|| cubes.iter().map(|bx| argmax_set(&net, bx, &opts).0.len()).sum::<usize>())
    });
    g.finish();
}

fn vnnlib(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/vnncomp");
    let rows: Vec<(String, String)> = std::fs::read_to_string(root.join("instances.csv"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut f = l.split(',');
            (f.next().unwrap().to_string(), f.next().unwrap().to_string())
        })
        .collect();
    let mut g = c.benchmark_group("vnnlib");
    g.sample_size(10);
    g.bench_function("fixture_instances_40", |b| {
        b.iter(|| {
            rows.iter()
                .map(|(net, prop)| {
                    let opts = magnets::stages::property::PropertyOptions {
                        net: &root.join(net),
                        property: &root.join(prop),
                        deadline: std::time::Instant::now() + std::time::Duration::from_secs(60),
                        max_boxes: 10_000_000,
                        split_rule: Default::default(),
                        out: None,
                    };
                    magnets::stages::property::run(&opts).unwrap().decided.answer.word().len()
                })
                .sum::<usize>()
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = grid, vnnlib
}
criterion_main!(benches);
