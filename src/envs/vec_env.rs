//! `VecEnv`: N envs of one id stepped in parallel (rayon) into contiguous buffers.
//!
//! Autoreset is same-step: an env whose episode ends inside `step` is reset in that same
//! call. `obs()` then holds the new episode's first observation and `final_obs()` the
//! finished episode's last one, so that a truncated episode can be bootstrapped.
//! Env `i` is seeded from `(seed, i)` and owns its RNG, so results are bit-identical for
//! any rayon thread count.
//!
//! Calling `step` from outside the rayon pool makes every call a cross-thread hand-off
//! (tens of µs on a busy machine); run the stepping loop inside the pool (e.g. in
//! `rayon::scope` or `ThreadPool::install`) so the calling thread is a worker itself.
//!
//! Envs that run in worker processes (bridged Gymnasium envs, `Env::pipelined`) are stepped
//! split-phase from the calling thread instead: every request is sent before any answer is
//! read, and the workers reset finished episodes themselves.

use super::time_limit::check_action;
use super::{make, make_group, Action, Env, EnvError, EnvSpec, Space};
use crate::seeds;
use rayon::prelude::*;

/// Work one rayon task should carry at the least: a task costs ~1 µs to hand out, so tasks of
/// less would spend more on scheduling than on stepping (a CartPole step is ~40 ns, a
/// LunarLander step ~13 µs).
const MIN_TASK_NS: f64 = 20_000.0;

/// Steps timed, one thread stepping every env, before the batch is split by that cost.
const CALIBRATION_STEPS: u32 = 8;

/// One action per env: discrete indices (`[N]`) or continuous vectors (`[N × act_dim]`).
#[derive(Clone, Copy, Debug)]
pub enum ActionBatch<'a> {
    Discrete(&'a [i64]),
    Continuous(&'a [f32]),
}

/// One rayon task's share of the per-env step results.
struct Outcomes<'a> {
    rewards: &'a mut [f64],
    costs: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
}

/// N envs of one id with contiguous observation, reward and flag buffers.
pub struct VecEnv {
    envs: Vec<Box<dyn Env>>,
    spec: EnvSpec,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    rewards: Vec<f64>,
    costs: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    is_reset: bool,
    /// The envs run in worker processes: step them split-phase from this thread.
    pipelined: bool,
    /// Nanoseconds of one env step, as measured over the first `CALIBRATION_STEPS` steps.
    step_ns: f64,
    calibration_steps: u32,
    /// Threads the batch is split for (`set_threads`); `None`: the current rayon pool's.
    threads: Option<usize>,
}

impl VecEnv {
    /// `n` envs of the registered id or alias `id` (bridged Gymnasium envs in process or in
    /// worker processes, as `envs::make_group` places them).
    pub fn new(id: &str, n: usize) -> Result<Self, EnvError> {
        Ok(Self::from_envs(if n > 1 { make_group(id, n)? } else { vec![make(id)?] }))
    }

    /// A VecEnv over given envs; all must share one spec. Panics on an empty list or mixed specs.
    pub fn from_envs(mut envs: Vec<Box<dyn Env>>) -> Self {
        assert!(!envs.is_empty(), "VecEnv needs at least one env");
        let pipelined = envs.iter_mut().all(|e| e.pipelined().is_some());
        let spec = envs[0].spec().clone();
        assert!(envs.iter().all(|e| *e.spec() == spec), "VecEnv envs must share one spec");
        let n = envs.len();
        let od = spec.obs_dim();
        VecEnv {
            envs,
            spec,
            obs: vec![0.0; n * od],
            final_obs: vec![0.0; n * od],
            rewards: vec![0.0; n],
            costs: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            is_reset: false,
            pipelined,
            step_ns: 0.0,
            calibration_steps: 0,
            threads: None,
        }
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }
    /// Always false: a VecEnv has at least one env.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// The shared spec.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    /// Current observations `[N × obs_dim]` (after autoreset).
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }
    /// Last observation of each episode that ended in the latest step `[N × obs_dim]`;
    /// valid where `terminated[i] || truncated[i]`.
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }
    /// Rewards of the latest step.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }
    /// Safety costs of the latest step (0 for tasks without costs).
    pub fn costs(&self) -> &[f64] {
        &self.costs
    }
    /// Terminated flags of the latest step.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }
    /// Truncated flags of the latest step.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }
    /// The envs themselves (read-only), e.g. to read their states.
    pub fn envs(&self) -> &[Box<dyn Env>] {
        &self.envs
    }

    /// Reset every env; env `i` is seeded from `(seed, i)`.
    pub fn reset(&mut self, seed: u64) {
        self.reset_with(&|i| Some(seeds::vec_env_seed(seed, i as u64)));
    }

    /// Reset every env with its own seed (`None`: the env's stream continues), as Gymnasium's
    /// vector envs take a list of seeds. A list of the wrong length is an error.
    pub fn reset_seeds(&mut self, seeds: &[Option<u64>]) -> Result<(), EnvError> {
        if seeds.len() != self.envs.len() {
            return Err(EnvError::BatchSize { got: seeds.len(), expected: self.envs.len() });
        }
        self.reset_with(&|i| seeds[i]);
        Ok(())
    }

    fn reset_with(&mut self, seed_of: &(dyn Fn(usize) -> Option<u64> + Sync)) {
        let od = self.spec.obs_dim();
        if self.pipelined {
            for (i, env) in self.envs.iter_mut().enumerate() {
                env.pipelined().expect("pipelined").send_reset(seed_of(i));
            }
            self.envs.iter_mut().for_each(|e| e.pipelined().expect("pipelined").flush());
            for (env, o) in self.envs.iter_mut().zip(self.obs.chunks_exact_mut(od)) {
                env.pipelined().expect("pipelined").recv_reset(o);
            }
        } else {
            let chunk = self.chunk_len();
            let reset_chunk = |c: usize, envs: &mut [Box<dyn Env>], obs: &mut [f32]| {
                for (j, (env, o)) in envs.iter_mut().zip(obs.chunks_exact_mut(od)).enumerate() {
                    env.reset_into(seed_of(c * chunk + j), o);
                }
            };
            if chunk >= self.envs.len() {
                reset_chunk(0, &mut self.envs, &mut self.obs);
            } else {
                self.envs
                    .par_chunks_mut(chunk)
                    .zip(self.obs.par_chunks_mut(chunk * od))
                    .enumerate()
                    .for_each(|(c, (envs, obs))| reset_chunk(c, envs, obs));
            }
        }
        self.rewards.fill(0.0);
        self.costs.fill(0.0);
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.is_reset = true;
    }

    /// Step on `threads` threads from now on (the pool a caller installs the calls in), instead
    /// of the current rayon pool's count: only how the batch is split depends on it.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = Some(threads.max(1));
    }

    /// Rayon tasks the next `step` splits the batch into. With one, `step` runs on the calling
    /// thread and never touches a pool, so a caller outside the pool pays no hand-off.
    pub fn tasks(&self) -> usize {
        if self.pipelined {
            return 1;
        }
        self.envs.len().div_ceil(self.chunk_len())
    }

    /// Envs per rayon task: the batch split evenly, two tasks per thread, but never tasks of
    /// less than `MIN_TASK_NS` of work at the measured cost of a step (while that is being
    /// measured, one task: every env on one thread). Only how the work is spread depends on it;
    /// each env steps the same whatever the chunking.
    fn chunk_len(&self) -> usize {
        let n = self.envs.len();
        if self.calibration_steps < CALIBRATION_STEPS {
            return n;
        }
        let per_task = (MIN_TASK_NS / self.step_ns.max(1.0)).ceil() as usize;
        let threads = self.threads.unwrap_or_else(rayon::current_num_threads);
        n.div_ceil(2 * threads).max(per_task).clamp(1, n)
    }

    fn check_actions(&self, actions: ActionBatch<'_>) -> Result<(), EnvError> {
        let n = self.envs.len();
        let ad = self.spec.action_space.num_outputs();
        match actions {
            ActionBatch::Discrete(a) if a.len() != n => Err(EnvError::BatchSize { got: a.len(), expected: n }),
            ActionBatch::Continuous(a) if matches!(self.spec.action_space, Space::Box(_)) && a.len() != n * ad => {
                Err(EnvError::ActionDim { env: self.spec.id.clone(), got: a.len(), expected: n * ad })
            }
            ActionBatch::Discrete(a) => a.iter().try_for_each(|x| check_action(&self.spec, Action::Discrete(*x))),
            ActionBatch::Continuous(a) => {
                a.chunks(ad.max(1)).try_for_each(|x| check_action(&self.spec, Action::Continuous(x)))
            }
        }
    }

    /// Step every env with its action, autoresetting finished ones. The whole batch is
    /// checked first, so an error leaves every env untouched.
    pub fn step(&mut self, actions: ActionBatch<'_>) -> Result<(), EnvError> {
        if !self.is_reset {
            return Err(EnvError::NotReset { env: self.spec.id.clone() });
        }
        self.check_actions(actions)?;
        let od = self.spec.obs_dim();
        let ad = match &self.spec.action_space {
            Space::Discrete(_) => 1,
            Space::Box(b) => b.dim(),
        };
        if self.pipelined {
            return self.step_pipelined(actions, od, ad);
        }
        let calibrating = self.calibration_steps < CALIBRATION_STEPS;
        let started = calibrating.then(std::time::Instant::now);
        let result = self.step_chunks(actions, od, ad);
        if let Some(t) = started {
            let ns = t.elapsed().as_nanos() as f64 / self.envs.len() as f64;
            let k = self.calibration_steps as f64;
            self.step_ns = (self.step_ns * k + ns) / (k + 1.0);
            self.calibration_steps += 1;
        }
        result
    }

    /// Step every env in rayon tasks of `chunk_len` envs (one task: on this thread).
    fn step_chunks(&mut self, actions: ActionBatch<'_>, od: usize, ad: usize) -> Result<(), EnvError> {
        let chunk = self.chunk_len();
        let step_chunk =
            |c: usize, envs: &mut [Box<dyn Env>], obs: &mut [f32], final_obs: &mut [f32], out: Outcomes<'_>| {
                for j in 0..envs.len() {
                    let i = c * chunk + j;
                    let action = match actions {
                        ActionBatch::Discrete(a) => Action::Discrete(a[i]),
                        ActionBatch::Continuous(a) => Action::Continuous(&a[i * ad..(i + 1) * ad]),
                    };
                    let o = &mut obs[j * od..(j + 1) * od];
                    let step = envs[j].step_into(action, o)?;
                    (out.rewards[j], out.costs[j]) = (step.reward, step.cost);
                    (out.terminated[j], out.truncated[j]) = (step.terminated, step.truncated);
                    if step.terminated || step.truncated {
                        final_obs[j * od..(j + 1) * od].copy_from_slice(o);
                        envs[j].reset_into(None, o);
                    }
                }
                Ok(())
            };
        if chunk >= self.envs.len() {
            let s = self;
            let out = Outcomes {
                rewards: &mut s.rewards,
                costs: &mut s.costs,
                terminated: &mut s.terminated,
                truncated: &mut s.truncated,
            };
            return step_chunk(0, &mut s.envs, &mut s.obs, &mut s.final_obs, out);
        }
        self.envs
            .par_chunks_mut(chunk)
            .zip(self.obs.par_chunks_mut(chunk * od))
            .zip(self.final_obs.par_chunks_mut(chunk * od))
            .zip(self.rewards.par_chunks_mut(chunk))
            .zip(self.costs.par_chunks_mut(chunk))
            .zip(self.terminated.par_chunks_mut(chunk))
            .zip(self.truncated.par_chunks_mut(chunk))
            .enumerate()
            .try_for_each(|(c, ((((((envs, obs), final_obs), rewards), costs), terminated), truncated))| {
                step_chunk(c, envs, obs, final_obs, Outcomes { rewards, costs, terminated, truncated })
            })
    }

    /// `step` for envs in worker processes: every action is sent before any answer is awaited,
    /// so the workers step at the same time; the workers reset finished episodes themselves.
    fn step_pipelined(&mut self, actions: ActionBatch<'_>, od: usize, ad: usize) -> Result<(), EnvError> {
        for (i, env) in self.envs.iter_mut().enumerate() {
            let action = match actions {
                ActionBatch::Discrete(a) => Action::Discrete(a[i]),
                ActionBatch::Continuous(a) => Action::Continuous(&a[i * ad..(i + 1) * ad]),
            };
            env.pipelined().expect("pipelined").send_step(action)?;
        }
        self.envs.iter_mut().for_each(|e| e.pipelined().expect("pipelined").flush());
        // every answer is read, even after a failed step, so that no worker is left out of step
        let mut first_error = None;
        for (i, env) in self.envs.iter_mut().enumerate() {
            let (o, f) = (&mut self.obs[i * od..(i + 1) * od], &mut self.final_obs[i * od..(i + 1) * od]);
            match env.pipelined().expect("pipelined").recv_step(o, f) {
                Ok(out) => {
                    self.rewards[i] = out.reward;
                    self.costs[i] = out.cost;
                    self.terminated[i] = out.terminated;
                    self.truncated[i] = out.truncated;
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                    (self.terminated[i], self.truncated[i]) = (false, false);
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    }
}
