//! An env of your own behind [`magnets::envs::Env`]: a 1-D double integrator (a cart on a rail,
//! pushed left, not at all, or right; rewarded for staying near the origin), stepped by a
//! hand-written controller written as a magnets policy network, with the allocation-free
//! `reset_into` / `step_into` the trainers and verifiers call.
//!
//!     cargo run --release --example custom_env
//!
//! The training and verification commands find envs by id in `magnets::envs` (the registry in
//! `src/envs/registry.rs`): an env that should train there is added to it, in one entry.

use magnets::envs::{Action, BoxSpace, Env, EnvError, EnvSpec, Space, StepOutcome};
use magnets::nn::{Dense, ReluNet};
use magnets::policy::{ActionOut, PolicyFile, PolicyKind, PolicyNet};

const DT: f64 = 0.05;
const FORCE: f64 = 1.0;
const LIMIT: f64 = 2.0;
const MAX_STEPS: u32 = 200;

struct Rail {
    spec: EnvSpec,
    x: f64,
    v: f64,
    steps: u32,
    rng: u64,
}

impl Rail {
    fn new() -> Self {
        let spec = EnvSpec {
            id: "Rail-v0".into(),
            observation_space: BoxSpace::new(vec![-2.0, -5.0], vec![2.0, 5.0]),
            action_space: Space::Discrete(3),
            observation_names: vec!["position".into(), "velocity".into()],
            max_episode_steps: Some(MAX_STEPS),
            reward_threshold: None,
        };
        Rail { spec, x: 0.0, v: 0.0, steps: 0, rng: 1 }
    }

    /// A uniform number in [-1, 1) from a xorshift stream (an example needs no better).
    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

impl Env for Rail {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) {
        if let Some(s) = seed {
            self.rng = s.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        }
        (self.x, self.v, self.steps) = (self.uniform(), 0.5 * self.uniform(), 0);
        obs.copy_from_slice(&[self.x as f32, self.v as f32]);
    }
    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        let a = match action {
            Action::Discrete(a @ 0..=2) => a,
            Action::Discrete(a) => {
                return Err(EnvError::ActionOutOfRange { env: self.spec.id.clone(), action: a, n: 3 })
            }
            Action::Continuous(_) => {
                let env = self.spec.id.clone();
                return Err(EnvError::ActionKind { env, expected: "discrete", got: "continuous" });
            }
        };
        self.v += FORCE * (a - 1) as f64 * DT;
        self.x += self.v * DT;
        self.steps += 1;
        obs.copy_from_slice(&[self.x as f32, self.v as f32]);
        let terminated = self.x.abs() > LIMIT;
        Ok(StepOutcome {
            reward: -self.x.abs(),
            cost: 0.0,
            terminated,
            truncated: !terminated && self.steps >= MAX_STEPS,
        })
    }
    fn state(&self) -> Vec<f64> {
        vec![self.x, self.v]
    }
    fn state_layout(&self) -> &'static str {
        "[position, velocity]"
    }
    fn set_state_into(&mut self, state: &[f64], obs: &mut [f32]) -> Result<(), EnvError> {
        let [x, v] = state else {
            let (env, layout) = (self.spec.id.clone(), self.state_layout());
            return Err(EnvError::StateDim { env, got: state.len(), expected: 2, layout });
        };
        (self.x, self.v, self.steps) = (*x, *v, 0);
        obs.copy_from_slice(&[*x as f32, *v as f32]);
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut env = Rail::new();
    // a PD controller as logits of (left, none, right): right wins where -x - v > 0.1, left
    // where x + v > 0.1, none between
    let layer = Dense::new(vec![vec![1.0, 1.0], vec![0.0, 0.0], vec![-1.0, -1.0]], vec![-0.1, 0.0, -0.1], false)?;
    let policy = PolicyFile {
        env: env.spec().id.clone(),
        kind: PolicyKind::Imported,
        action_space: env.spec().action_space.clone(),
        layer_m: None,
        net: PolicyNet::Relu(ReluNet::new(vec![layer])?),
        log_std: None,
        live_neurons: None,
    };
    let mut runner = policy.runner();
    let mut obs = vec![0.0f32; env.spec().obs_dim()];
    for seed in 0..5 {
        env.reset_into(Some(seed), &mut obs);
        let (mut ret, mut steps) = (0.0, 0);
        loop {
            let ActionOut::Discrete(a) = runner.act(&obs) else { unreachable!("a discrete policy") };
            let step = env.step_into(Action::Discrete(a as i64), &mut obs)?;
            (ret, steps) = (ret + step.reward, steps + 1);
            if step.terminated || step.truncated {
                break;
            }
        }
        println!("seed {seed}: return {ret:.2} over {steps} steps, ends at x = {:.3}, v = {:.3}", obs[0], obs[1]);
    }
    Ok(())
}
