//! The Gymnasium bridge (`--features mujoco`): InvertedPendulum-v5 steps through one env in this
//! process, a VecEnv of 8 in this process (one GIL), and a VecEnv of 8 over worker processes.
//! Random actions are drawn before timing; finished episodes autoreset. Python's own speed on
//! the same actions: `python3 benches/gym_direct.py`.
//!
//! cargo bench --features mujoco --bench gym_bridge

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use magnets::envs::{self, env_rng, Action, ActionBatch, VecEnv};
use rand::RngExt;

const ID: &str = "inverted-pendulum";
const STEPS: usize = 2_000;
const N: usize = 8;

fn actions(n: usize) -> Vec<f32> {
    let mut rng = env_rng(0, 1);
    (0..n).map(|_| -3.0 + 6.0 * rng.random::<f32>()).collect()
}

fn bridge(c: &mut Criterion) {
    let mut g = c.benchmark_group("gym_bridge");
    g.sample_size(10);
    g.throughput(Throughput::Elements(STEPS as u64));
    let a = actions(STEPS);
    let mut env = envs::make(ID).unwrap();
    let mut obs = vec![0.0f32; 4];
    env.reset_into(Some(0), &mut obs);
    g.bench_function("one env, in process", |b| {
        b.iter(|| {
            for x in &a {
                let o = env.step_into(Action::Continuous(std::slice::from_ref(x)), &mut obs).unwrap();
                if o.terminated || o.truncated {
                    env.reset_into(None, &mut obs);
                }
            }
        })
    });
    let rounds = STEPS / N;
    for (name, in_process) in [("VecEnv x8, in process", true), ("VecEnv x8, worker processes", false)] {
        // read when the envs are made
        std::env::set_var(envs::gym::IN_PROCESS_VAR, if in_process { "1" } else { "0" });
        let mut venv = VecEnv::new(ID, N).unwrap();
        venv.reset(0);
        g.bench_function(name, |b| {
            b.iter(|| {
                for r in 0..rounds {
                    venv.step(ActionBatch::Continuous(&a[r * N..(r + 1) * N])).unwrap();
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bridge);
criterion_main!(benches);
