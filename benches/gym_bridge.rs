//! The Gymnasium bridge (`--features gym`, alias `mujoco`): InvertedPendulum-v5 and Hopper-v5 stepped through
//! one env in this process, a VecEnv of 8 in this process (one GIL), and a VecEnv of 8 over
//! worker processes (one per core). Random actions are drawn before timing; finished episodes
//! autoreset. Python's own speed on the same kind of actions: `python3 benches/gym_direct.py
//! [--env Hopper-v5]`.
//!
//! cargo bench --features gym --bench gym_bridge

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use magnets::envs::{self, Action, ActionBatch, VecEnv};
use rand::RngExt;

const STEPS: usize = 2_000;
const N: usize = 8;

fn bridge(c: &mut Criterion) {
    for (alias, id) in [("inverted-pendulum", "InvertedPendulum-v5"), ("hopper", "Hopper-v5")] {
        let mut g = c.benchmark_group(format!("gym_bridge/{id}"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(STEPS as u64));
        let mut env = envs::make(alias).unwrap();
        let spec = env.spec().clone();
        let envs::Space::Box(b) = &spec.action_space else { unreachable!("MuJoCo actions are boxes") };
        let ad = b.dim();
        let mut rng = magnets::seeds::stream(0, 1);
        let a: Vec<f32> =
            (0..STEPS * ad).map(|i| b.low[i % ad] + (b.high[i % ad] - b.low[i % ad]) * rng.random::<f32>()).collect();
        let mut obs = vec![0.0f32; spec.obs_dim()];
        env.reset_into(Some(0), &mut obs);
        g.bench_function("one env, in process", |bench| {
            bench.iter(|| {
                for x in a.chunks_exact(ad) {
                    let o = env.step_into(Action::Continuous(x), &mut obs).unwrap();
                    if o.terminated || o.truncated {
                        env.reset_into(None, &mut obs);
                    }
                }
            })
        });
        let request = envs::gym::GymRequest::from_entry(id, &[]);
        for (name, in_process) in [("VecEnv x8, in process", true), ("VecEnv x8, worker processes", false)] {
            let group = if in_process {
                (0..N).map(|_| envs::make(alias)).collect::<Result<Vec<_>, _>>().unwrap()
            } else {
                envs::gym::make_workers(&request, N).unwrap()
            };
            let mut venv = VecEnv::from_envs(group);
            venv.reset(0);
            let rounds = STEPS / N;
            g.bench_function(name, |bench| {
                bench.iter(|| {
                    for r in 0..rounds {
                        venv.step(ActionBatch::Continuous(&a[r * N * ad..(r + 1) * N * ad])).unwrap();
                    }
                })
            });
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    // no plots: plotters finds no font on a headless machine
    config = Criterion::default().without_plots().measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bridge
}
criterion_main!(benches);
