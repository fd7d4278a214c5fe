//! Throughput of envs with random actions and autoreset, for `magnets bench envs` (the careful
//! measurements are the criterion benchmarks in `benches/`).

use super::{make, Action, ActionBatch, EnvError, Space, VecEnv};
use rand::RngExt;
use serde::Serialize;
use std::time::{Duration, Instant};

/// One throughput measurement.
#[derive(Clone, Debug, Serialize)]
pub struct EnvThroughput {
    pub env: String,
    pub num_envs: usize,
    pub threads: usize,
    pub steps_per_s: f64,
}

/// Random actions for `n` envs, `rounds` steps' worth, drawn once so that drawing them is not timed.
struct ActionTable {
    discrete: Vec<i64>,
    continuous: Vec<f32>,
    per_round: usize,
    rounds: usize,
}

impl ActionTable {
    fn new(space: &Space, n: usize, rounds: usize, seed: u64) -> Self {
        let mut rng = crate::seeds::stream(seed, crate::seeds::BENCH_ACTIONS);
        match space {
            Space::Discrete(k) => ActionTable {
                discrete: (0..n * rounds).map(|_| rng.random_range(0..*k as i64)).collect(),
                continuous: Vec::new(),
                per_round: n,
                rounds,
            },
            Space::Box(b) => {
                let d = b.dim();
                let continuous = (0..n * rounds * d)
                    .map(|j| {
                        let (lo, hi) = (b.low[j % d].max(-1e3), b.high[j % d].min(1e3));
                        lo + (hi - lo) * rng.random::<f32>()
                    })
                    .collect();
                ActionTable { discrete: Vec::new(), continuous, per_round: n * d, rounds }
            }
        }
    }
    fn batch(&self, round: usize) -> ActionBatch<'_> {
        let r = round % self.rounds;
        if self.continuous.is_empty() {
            ActionBatch::Discrete(&self.discrete[r * self.per_round..(r + 1) * self.per_round])
        } else {
            ActionBatch::Continuous(&self.continuous[r * self.per_round..(r + 1) * self.per_round])
        }
    }
}

/// Steps/s of one env on the calling thread, for about `seconds`.
pub fn single_env(id: &str, seconds: f64) -> Result<EnvThroughput, EnvError> {
    let mut env = make(id)?;
    let spec = env.spec().clone();
    let table = ActionTable::new(&spec.action_space, 1, 4096, 1);
    let mut obs = vec![0.0; spec.obs_dim()];
    env.reset_into(Some(0), &mut obs);
    let budget = Duration::from_secs_f64(seconds);
    let start = Instant::now();
    let mut steps: u64 = 0;
    loop {
        for _ in 0..1024 {
            let action = match table.batch(steps as usize) {
                ActionBatch::Discrete(a) => Action::Discrete(a[0]),
                ActionBatch::Continuous(a) => Action::Continuous(a),
            };
            let out = env.step_into(action, &mut obs)?;
            if out.terminated || out.truncated {
                env.reset_into(None, &mut obs);
            }
            steps += 1;
        }
        if start.elapsed() >= budget {
            break;
        }
    }
    let rate = steps as f64 / start.elapsed().as_secs_f64();
    Ok(EnvThroughput { env: spec.id, num_envs: 1, threads: 1, steps_per_s: rate })
}

/// Env steps/s of a `VecEnv` of `num_envs` envs on the current rayon pool, for about `seconds`.
pub fn vec_env(id: &str, num_envs: usize, seconds: f64) -> Result<EnvThroughput, EnvError> {
    let mut venv = VecEnv::new(id, num_envs)?;
    let table = ActionTable::new(&venv.spec().action_space, num_envs, 64, 2);
    venv.reset(0);
    let budget = Duration::from_secs_f64(seconds);
    let start = Instant::now();
    let mut rounds = 0usize;
    // Inside the pool, so that each step's tasks are not handed across threads from outside.
    rayon::scope(|_| -> Result<(), EnvError> {
        while start.elapsed() < budget {
            venv.step(table.batch(rounds))?;
            rounds += 1;
        }
        Ok(())
    })?;
    let rate = (rounds * num_envs) as f64 / start.elapsed().as_secs_f64();
    Ok(EnvThroughput {
        env: venv.spec().id.clone(),
        num_envs,
        threads: rayon::current_num_threads(),
        steps_per_s: rate,
    })
}
