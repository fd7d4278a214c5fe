//! The PPO trainer: rollouts on a `VecEnv` with the policy in the plain-Rust IR (fast,
//! allocation-free inference), updates by a learning engine (`native` or `burn`).

mod layer_m;
mod learn;
mod rollout;
mod sde;

use super::burn_learner::BurnLearner;
use super::checkpoint::{Checkpoint, CHECKPOINT_FORMAT};
use super::config::Algo;
use super::config::{Engine, ObsNormalization, PpoConfig};
use super::init::{actor_ir, critic_ir};
use super::lagrangian::CostLearner;
use super::learner::{Learner, LearnerState, MiniBatch};
use super::model::GaussianNoise;
use super::native::{ActorHead, Hidden, NativeActor, NativeCritic, NativeLearner};
use super::normalizer::RunningMeanStd;
use super::PpoError;
use crate::envs::{EnvSpec, Space, VecEnv};
use crate::nn::ReluNet;
use crate::policy::{PolicyFile, PolicyKind, PolicyNet};
use crate::seeds::{self, Rng};
use rollout::Rollout;
use serde::Serialize;
use std::collections::VecDeque;
use std::time::Instant;

/// What one update did.
#[derive(Clone, Debug, Serialize)]
pub struct UpdateMetrics {
    pub update: usize,
    pub steps: u64,
    pub wall_s: f64,
    /// Mean return of the last 100 finished episodes (NaN before the first).
    pub mean_return: f64,
    pub mean_length: f64,
    pub episodes: u64,
    /// Means over the update's policy steps (the one the KL early stop refused included) ...
    pub pi_loss: f64,
    /// ... and over its value steps.
    pub v_loss: f64,
    pub approx_kl: f64,
    pub entropy: f64,
    pub clip_frac: f64,
    pub pi_lr: f64,
    /// Policy gradient steps taken (fewer than planned after a KL early stop).
    pub pi_steps: usize,
    /// Mean safety cost of the last 100 finished episodes (0 for tasks without costs).
    pub mean_cost: f64,
    /// PPO-Lagrangian's multiplier after this update's step (0 for PPO).
    pub lagrange: f64,
    /// Mean loss of the cost critic's steps (NaN for PPO).
    pub cv_loss: f64,
}

/// PPO on one env.
pub struct Trainer {
    cfg: PpoConfig,
    spec: EnvSpec,
    venv: VecEnv,
    learner: Box<dyn Learner>,
    rng: Rng,
    norm: Option<RunningMeanStd>,
    /// Running statistics of the discounted return, for reward normalization.
    ret_norm: Option<RunningMeanStd>,
    /// Discounted return so far, per env.
    disc_return: Vec<f64>,
    buf: Rollout,
    env_actions_d: Vec<i64>,
    env_actions_c: Vec<f32>,
    ep_return: Vec<f64>,
    ep_length: Vec<u32>,
    recent: VecDeque<(f64, u32)>,
    episodes: u64,
    steps: u64,
    updates: usize,
    seed: u64,
    started: Instant,
    /// Wall seconds of earlier sessions of a resumed run.
    wall_offset: f64,
    /// gSDE noise matrices, one `[L × A]` per env (empty without `use_sde`).
    sde_theta: Vec<f32>,
    /// The minibatch the update gathers rows into (reused).
    batch: MiniBatch,
    /// PPO-Lagrangian's multiplier, cost critic and cost buffers (`algo = "ppo-lag"`).
    cost: Option<CostLearner>,
    /// Safety cost of the running episode, per env.
    ep_cost: Vec<f64>,
    /// Costs of the last 100 finished episodes.
    recent_costs: VecDeque<f64>,
    /// Sum and count of the costs of the episodes that ended in the latest rollout.
    rollout_costs: (f64, usize),
}

/// The initial networks of a run: the actor (and its log-std), the critic.
struct InitialNets {
    actor: ReluNet,
    log_std: Option<Vec<f32>>,
    critic: ReluNet,
}

/// The learning engine `cfg` asks for, over these networks (and a checkpoint's optimizer state).
fn make_learner(
    cfg: &PpoConfig,
    space: &Space,
    nets: InitialNets,
    state: Option<LearnerState>,
) -> Result<Box<dyn Learner>, PpoError> {
    let discrete = match space {
        Space::Discrete(n) => Some(*n),
        Space::Box(_) => None,
    };
    match cfg.engine {
        Engine::Burn => Ok(Box::new(BurnLearner::new(
            &nets.actor,
            nets.log_std,
            &nets.critic,
            cfg.critic_tanh(),
            discrete,
            cfg.use_sde,
            state,
        )?)),
        Engine::Native => {
            let (pi_adam, v_adam) = match state {
                None => (None, None),
                Some(LearnerState::Native { pi_adam, v_adam }) => (Some(pi_adam), Some(v_adam)),
                Some(LearnerState::Burn { .. }) => {
                    return Err(PpoError::Config(
                        "the checkpoint was trained with ppo.engine = \"burn\"; resume it with that engine".into(),
                    ))
                }
            };
            let head = match (discrete, cfg.use_sde) {
                (Some(_), _) => ActorHead::Categorical,
                (None, false) => ActorHead::Gaussian,
                (None, true) => ActorHead::StateDependent,
            };
            let hidden = if cfg.critic_tanh() { Hidden::Tanh } else { Hidden::Relu };
            let actor = NativeActor::new(&nets.actor, head, nets.log_std.unwrap_or_default(), pi_adam);
            let critic = NativeCritic::new(&nets.critic, hidden, v_adam);
            Ok(Box::new(NativeLearner::new(actor, critic)))
        }
    }
}

impl Trainer {
    /// A fresh trainer; everything random derives from `seed`.
    pub fn new(env_id: &str, cfg: &PpoConfig, seed: u64) -> Result<Self, PpoError> {
        Trainer::with_actor(env_id, cfg, seed, None)
    }

    /// A trainer whose actor starts as `actor` (raw states in, one output per action or
    /// action dimension; a Layer-M of `cfg.layer_m` before its head) instead of a fresh one:
    /// PPO fine-tuning of a policy trained otherwise (imitation of a teacher). The critic and
    /// the log-std start fresh. Observation normalization would feed the actor other inputs
    /// than it was trained on, so it must be off.
    pub fn with_actor(env_id: &str, cfg: &PpoConfig, seed: u64, actor: Option<ReluNet>) -> Result<Self, PpoError> {
        cfg.validate().map_err(PpoError::Config)?;
        if actor.is_some() && cfg.normalize_obs != ObsNormalization::None {
            return Err(PpoError::Config(
                "fine-tuning a given actor needs ppo.normalize_obs = \"none\" (the actor reads raw states)".into(),
            ));
        }
        let mut venv = VecEnv::new(env_id, cfg.n_envs)?;
        let spec = venv.spec().clone();
        let mut rng = seeds::stream(seed, seeds::TRAINER);
        let od = spec.obs_dim();
        let outputs = spec.action_space.num_outputs();
        let gaussian = matches!(spec.action_space, Space::Box(_)).then_some(if cfg.use_sde {
            GaussianNoise::StateDependent(cfg.log_std_init)
        } else {
            GaussianNoise::Diagonal(cfg.log_std_init)
        });
        if cfg.use_sde && gaussian.is_none() {
            return Err(PpoError::Config(format!(
                "ppo.use_sde needs a Box action space; {} has discrete actions",
                spec.id
            )));
        }
        let fresh = actor_ir(od, &cfg.hidden, cfg.layer_m, outputs, &mut rng);
        let actor = match actor {
            Some(a) if a.in_dim() != od || a.out_dim() != outputs => {
                return Err(PpoError::Config(format!(
                    "the given actor maps {} inputs to {} outputs; {} needs {od} to {outputs}",
                    a.in_dim(),
                    a.out_dim(),
                    spec.id
                )))
            }
            Some(a) => a,
            None => fresh,
        };
        let latent = actor.layers().last().expect("layers").in_dim();
        let log_std = gaussian.map(|g| g.initial_log_std(latent, outputs));
        let critic = critic_ir(od, &cfg.hidden, cfg.critic_tanh(), &mut rng);
        let cost = if cfg.algo == Algo::PpoLag {
            if !venv.envs()[0].has_costs() {
                return Err(PpoError::Env(crate::envs::EnvError::NoCosts { env: spec.id.clone() }));
            }
            let lagrange = cfg.lagrange();
            let cost_critic = critic_ir(od, &cfg.hidden, cfg.critic_tanh(), &mut rng);
            Some(CostLearner::new(lagrange, &cost_critic, cfg.critic_tanh(), None, cfg.steps_per_update()))
        } else {
            None
        };
        let learner = make_learner(cfg, &spec.action_space, InitialNets { actor, log_std, critic }, None)?;
        venv.reset(seed);
        let n = cfg.steps_per_update();
        let ad = match &spec.action_space {
            Space::Discrete(_) => 1,
            Space::Box(b) => b.dim(),
        };
        let buf = Rollout::new(n, od, ad);
        Ok(Trainer {
            norm: match cfg.normalize_obs {
                ObsNormalization::None => None,
                ObsNormalization::Running => Some(RunningMeanStd::new(od)),
                ObsNormalization::Bounds => {
                    Some(RunningMeanStd::from_bounds(&spec.observation_space.low, &spec.observation_space.high))
                }
            },
            ret_norm: cfg.normalize_reward.then(|| RunningMeanStd::new(1)),
            disc_return: vec![0.0; cfg.n_envs],
            cfg: cfg.clone(),
            spec,
            venv,
            learner,
            rng,
            buf,
            env_actions_d: vec![0; cfg.n_envs],
            env_actions_c: vec![0.0; cfg.n_envs * ad],
            ep_return: vec![0.0; cfg.n_envs],
            ep_length: vec![0; cfg.n_envs],
            recent: VecDeque::with_capacity(100),
            episodes: 0,
            steps: 0,
            updates: 0,
            seed,
            started: Instant::now(),
            wall_offset: 0.0,
            sde_theta: Vec::new(),
            batch: MiniBatch::default(),
            cost,
            ep_cost: vec![0.0; cfg.n_envs],
            recent_costs: VecDeque::with_capacity(100),
            rollout_costs: (0.0, 0),
        })
    }

    /// Freeze the run between updates.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            format: CHECKPOINT_FORMAT.to_string(),
            env: self.spec.id.clone(),
            seed: self.seed,
            cfg: self.cfg.clone(),
            steps: self.steps,
            updates: self.updates,
            episodes: self.episodes,
            recent: self.recent.iter().copied().collect(),
            actor: self.learner.actor_ir(),
            log_std: self.learner.log_std(),
            critic: self.learner.critic_ir(),
            norm: self.norm.clone(),
            ret_norm: self.ret_norm.clone(),
            rng: self.rng.clone(),
            learner: self.learner.state(),
            wall_s: self.wall_s(),
            selected: None,
            finalists: Vec::new(),
            feasible_finalists: Vec::new(),
            second_look: None,
            attempt: 0,
            dead_restarts: 0,
            recent_costs: self.recent_costs.iter().copied().collect(),
            cost_learner: self.cost.as_ref().map(CostLearner::state),
        }
    }

    /// Continue a checkpointed run; `total_steps` may raise the step budget.
    pub fn resume(c: Checkpoint, total_steps: Option<u64>) -> Result<Self, PpoError> {
        let mut cfg = c.cfg.clone();
        if let Some(t) = total_steps {
            cfg.total_steps = t;
        }
        let mut t = Trainer::new(&c.env, &cfg, c.seed)?;
        if t.spec.obs_dim() != c.actor.in_dim() || t.spec.action_space.num_outputs() != c.actor.out_dim() {
            return Err(PpoError::Config(format!("checkpoint networks do not fit {}", c.env)));
        }
        t.venv.reset(seeds::mix(c.seed, c.updates as u64 + 1));
        let nets = InitialNets { actor: c.actor, log_std: c.log_std, critic: c.critic };
        t.learner = make_learner(&cfg, &t.spec.action_space, nets, Some(c.learner))?;
        t.norm = c.norm;
        t.ret_norm = c.ret_norm;
        t.rng = c.rng;
        t.steps = c.steps;
        t.updates = c.updates;
        t.episodes = c.episodes;
        t.recent = c.recent.into_iter().collect();
        t.wall_offset = c.wall_s;
        t.recent_costs = c.recent_costs.into_iter().collect();
        if let (Some(cost), Some(state)) = (&mut t.cost, c.cost_learner) {
            *cost =
                CostLearner::new(state.lagrange, &state.critic, cost.tanh, Some(state.adam), cfg.steps_per_update());
        }
        Ok(t)
    }

    /// Wall seconds of training so far (across resumed sessions).
    pub fn wall_s(&self) -> f64 {
        self.wall_offset + self.started.elapsed().as_secs_f64()
    }

    /// Leave `seconds` (spent on something else, e.g. a periodic evaluation) out of `wall_s`.
    pub fn exclude_from_clock(&mut self, seconds: f64) {
        self.wall_offset -= seconds;
    }

    /// Count `seconds` of earlier training (a restarted run's failed attempts) in `wall_s`.
    pub fn carry_clock(&mut self, seconds: f64) {
        self.wall_offset += seconds;
    }

    /// The seed everything random in this run derives from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Updates done so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Env steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Whether the step budget is spent.
    pub fn done(&self) -> bool {
        self.steps >= self.cfg.total_steps
    }
    /// The settings.
    pub fn cfg(&self) -> &PpoConfig {
        &self.cfg
    }
    /// Whether the env's steps carry a safety cost.
    pub fn has_costs(&self) -> bool {
        self.venv.envs()[0].has_costs()
    }
    /// The env's spec.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The current actor as a policy file: the IR reads raw states (normalization folded in).
    pub fn policy(&self) -> PolicyFile {
        let actor = self.learner.actor_ir();
        let net = match &self.norm {
            Some(n) => super::normalizer::fold_into(&actor, &n.mean, &n.std()),
            None => actor,
        };
        PolicyFile {
            env: self.spec.id.clone(),
            kind: if self.cfg.layer_m > 0 { PolicyKind::Modified } else { PolicyKind::Original },
            action_space: self.spec.action_space.clone(),
            layer_m: (self.cfg.layer_m > 0).then_some(self.cfg.layer_m),
            net: PolicyNet::Relu(net),
            log_std: self
                .learner
                .log_std()
                .map(|ls| if self.cfg.use_sde { self.sde_effective_log_std(&ls) } else { ls }),
            live_neurons: None,
        }
    }

    /// Collect one rollout and update the policy and value networks.
    pub fn update(&mut self) -> Result<UpdateMetrics, PpoError> {
        let progress = self.steps as f64 / self.cfg.total_steps as f64;
        let frac = if self.cfg.linear_schedule { (1.0 - progress).max(0.0) } else { 1.0 };
        // inside the rayon pool, so that the envs' steps and the engine's side-by-side steps
        // are not handed across threads from outside it every time (tens of µs each)
        let metrics = rayon::scope(|_| -> Result<UpdateMetrics, PpoError> {
            self.rollout()?;
            Ok(self.learn(frac))
        })?;
        self.updates += 1;
        let (mean_return, mean_length) = if self.recent.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            let n = self.recent.len() as f64;
            (self.recent.iter().map(|r| r.0).sum::<f64>() / n, self.recent.iter().map(|r| r.1 as f64).sum::<f64>() / n)
        };
        let mean_cost = if self.recent_costs.is_empty() {
            0.0
        } else {
            self.recent_costs.iter().sum::<f64>() / self.recent_costs.len() as f64
        };
        Ok(UpdateMetrics {
            mean_cost,
            lagrange: self.cost.as_ref().map_or(0.0, |c| c.lagrange.value),
            update: self.updates,
            steps: self.steps,
            wall_s: self.wall_s(),
            mean_return,
            mean_length,
            episodes: self.episodes,
            pi_lr: self.cfg.pi_lr * frac,
            ..metrics
        })
    }
}
