//! Env throughput: each env single-threaded, and VecEnv with 64 and 1024 CartPole envs on
//! 2 threads. Random actions are drawn before timing; finished episodes autoreset.
//!
//! cargo bench --bench envs

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use magnets::envs::{registered, Action, ActionBatch, Space, VecEnv};
use rand::RngExt;

const STEPS: usize = 10_000;

fn single_env(c: &mut Criterion) {
    let mut g = c.benchmark_group("env_step");
    g.throughput(Throughput::Elements(STEPS as u64));
    for entry in registered().iter().filter(|e| !e.is_bridged()) {
        let mut env = entry.make().unwrap();
        let spec = env.spec().clone();
        let mut rng = magnets::seeds::stream(0, 1);
        let (discrete, continuous): (Vec<i64>, Vec<f32>) = match &spec.action_space {
            Space::Discrete(k) => ((0..STEPS).map(|_| rng.random_range(0..*k as i64)).collect(), vec![]),
            Space::Box(b) => (
                vec![],
                (0..STEPS * b.dim()).map(|_| b.low[0] + (b.high[0] - b.low[0]) * rng.random::<f32>()).collect(),
            ),
        };
        let ad = spec.action_space.num_outputs();
        let mut obs = vec![0.0f32; spec.obs_dim()];
        env.reset_into(Some(0), &mut obs);
        g.bench_function(spec.id.as_str(), |b| {
            b.iter(|| {
                for t in 0..STEPS {
                    let a = if discrete.is_empty() {
                        Action::Continuous(&continuous[t * ad..(t + 1) * ad])
                    } else {
                        Action::Discrete(discrete[t])
                    };
                    let o = env.step_into(a, &mut obs).unwrap();
                    if o.terminated || o.truncated {
                        env.reset_into(None, &mut obs);
                    }
                }
            })
        });
    }
    g.finish();
}

fn vec_env(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut g = c.benchmark_group("vec_env_step_2_threads");
    for n in [64usize, 1024] {
        let rounds = 64;
        let mut rng = magnets::seeds::stream(0, 2);
        let actions: Vec<i64> = (0..n * rounds).map(|_| rng.random_range(0..2)).collect();
        let mut venv = VecEnv::new("cartpole", n).unwrap();
        venv.reset(0);
        g.throughput(Throughput::Elements((n * rounds) as u64));
        g.bench_function(format!("CartPole-v1 x{n}"), |b| {
            b.iter_batched(
                || (),
                |_| {
                    pool.install(|| {
                        for r in 0..rounds {
                            venv.step(ActionBatch::Discrete(&actions[r * n..(r + 1) * n])).unwrap();
                        }
                    })
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots().sample_size(20).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = single_env, vec_env
}
criterion_main!(benches);
