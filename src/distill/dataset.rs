//! The distillation dataset: states visited by the modified policy, with its Layer-M
//! activations and action outputs there.

use crate::envs::{make, Action, Env, EnvError, Space};
use crate::nn::{Dense, ReluNet, Workspace};
use crate::policy::{argmax, sample_categorical, sample_gaussian, ActionOut, PolicyFile, PolicyNet, PolicyRunner};
use crate::seeds::{self, Rng};

/// Rows of visited states with the policy's Layer-M activations and outputs.
#[derive(Clone, Debug, Default)]
pub struct Dataset {
    pub state_dim: usize,
    pub layer_m: usize,
    pub outputs: usize,
    /// `[n × state_dim]`
    pub states: Vec<f32>,
    /// `[n × layer_m]`
    pub activations: Vec<f32>,
    /// `[n × outputs]` (logits or means)
    pub action_outputs: Vec<f32>,
}

/// What is wrong with a policy given as "modified".
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{0}")]
    NotModified(String),
    #[error(transparent)]
    Env(#[from] EnvError),
    /// The dataset's episodes would run into DAgger's (or the report's) seeds.
    #[error("{0}")]
    TooManyEpisodes(String),
}

impl Dataset {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.states.len() / self.state_dim.max(1)
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
    /// Remove every row (the buffers keep their capacity).
    pub fn clear(&mut self) {
        self.states.clear();
        self.activations.clear();
        self.action_outputs.clear();
    }
    /// Layer-M neurons that are zero on every state (they get no MAGNet).
    pub fn dead_neurons(&self) -> Vec<usize> {
        (0..self.layer_m)
            .filter(|&i| self.activations.iter().skip(i).step_by(self.layer_m).all(|v| *v <= 0.0))
            .collect()
    }
}

/// The body (state -> Layer-M activations) and head (Layer-M -> outputs) of a modified policy.
pub fn split_modified(policy: &PolicyFile) -> Result<(ReluNet, Dense), DatasetError> {
    let bad = |m: &str| DatasetError::NotModified(format!("not a modified policy: {m}"));
    let m = policy.layer_m.ok_or_else(|| bad("it has no Layer-M (train it with --layer-m M)"))?;
    let net = match &policy.net {
        PolicyNet::Relu(n) => n,
        PolicyNet::Magnets(_) => return Err(bad("it is already a MAGNets policy")),
        PolicyNet::Tree(_) => return Err(bad("it is a decision tree")),
    };
    let (body, head) = net.split_last().ok_or_else(|| bad("it has a single layer"))?;
    if body.out_dim() != m || head.in_dim() != m || !body.layers().last().expect("non-empty").relu {
        return Err(bad(&format!("its second-to-last layer is not a ReLU Layer-M of {m} units")));
    }
    Ok((body, head))
}

/// How the modified policy's episodes are run: `deterministic` then `stochastic` (sampled)
/// episodes, repeated in that mix until the dataset holds at least `min_states` states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Episodes {
    pub deterministic: usize,
    pub stochastic: usize,
    pub min_states: usize,
}

impl Episodes {
    /// Exactly these episodes, however many states they visit.
    pub fn exactly(deterministic: usize, stochastic: usize) -> Self {
        Episodes { deterministic, stochastic, min_states: 0 }
    }
}

/// Who acts in a recorded episode; the modified policy labels every state either way.
enum Driver<'p, 'r> {
    /// The modified policy: its argmax / mean, or a sample of its distribution.
    Modified { sample: bool },
    /// Another policy's deterministic action (DAgger: the MAGNets policy).
    Other(&'r mut PolicyRunner<'p>),
}

/// The modified policy cut at Layer-M, with buffers: labels states with its activations and
/// outputs.
struct Labeler {
    body: ReluNet,
    head: Dense,
    ws: Workspace,
    h: Vec<f32>,
    out: Vec<f32>,
}

impl Labeler {
    fn new(policy: &PolicyFile) -> Result<Self, DatasetError> {
        let (body, head) = split_modified(policy)?;
        let (ws, h, out) = (body.workspace(), vec![0.0f32; body.out_dim()], vec![0.0f32; head.out_dim()]);
        Ok(Labeler { body, head, ws, h, out })
    }

    fn empty_dataset(&self, state_dim: usize) -> Dataset {
        Dataset { state_dim, layer_m: self.body.out_dim(), outputs: self.head.out_dim(), ..Default::default() }
    }

    /// Record `obs` with its labels into `ds`.
    fn record(&mut self, obs: &[f32], ds: &mut Dataset) {
        self.body.forward(obs, &mut self.ws, &mut self.h);
        self.head.forward(&self.h, &mut self.out);
        ds.states.extend_from_slice(obs);
        ds.activations.extend_from_slice(&self.h);
        ds.action_outputs.extend_from_slice(&self.out);
    }
}

/// An episode's return and cost (0 on tasks without costs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Outcome {
    ret: f64,
    cost: f64,
}

/// Runs episodes and records them: the env, the modified policy as labeler, the sampling RNG.
struct Recorder {
    env: Box<dyn Env>,
    labeler: Labeler,
    log_std: Option<Vec<f32>>,
    rng: Rng,
    act: Vec<f32>,
}

impl Recorder {
    fn new(policy: &PolicyFile, env_id: &str, seed: u64) -> Result<Self, DatasetError> {
        let labeler = Labeler::new(policy)?;
        let env = make(env_id)?;
        let act = vec![0.0f32; env.spec().action_space.num_outputs()];
        let rng = seeds::stream(seed, seeds::DATASET);
        Ok(Recorder { env, labeler, log_std: policy.log_std.clone(), rng, act })
    }

    fn empty_dataset(&self) -> Dataset {
        self.labeler.empty_dataset(self.env.spec().obs_dim())
    }

    /// One episode from `reset(seed)`, every visited state recorded with the modified policy's
    /// labels.
    /// Returns the episode's return and cost.
    fn episode(&mut self, mut driver: Driver, seed: u64, ds: &mut Dataset) -> Result<Outcome, DatasetError> {
        let Recorder { env, labeler, log_std, rng, act } = self;
        let space = env.spec().action_space.clone();
        let mut obs = env.reset(Some(seed));
        let mut outcome = Outcome::default();
        loop {
            labeler.record(&obs, ds);
            let out = &labeler.out;
            let action = match (&mut driver, &space) {
                (Driver::Other(runner), _) => match runner.act(&obs) {
                    ActionOut::Discrete(a) => Action::Discrete(a as i64),
                    ActionOut::Continuous(v) => {
                        act.copy_from_slice(v);
                        Action::Continuous(act)
                    }
                },
                (Driver::Modified { sample }, Space::Discrete(_)) => {
                    let a = if *sample { sample_categorical(out, rng).0 } else { argmax(out) };
                    Action::Discrete(a as i64)
                }
                (Driver::Modified { sample }, Space::Box(b)) => {
                    match (log_std.as_deref(), *sample) {
                        (Some(ls), true) => {
                            sample_gaussian(out, ls, rng, act);
                        }
                        _ => act.copy_from_slice(out),
                    }
                    for ((v, lo), hi) in act.iter_mut().zip(&b.low).zip(&b.high) {
                        *v = v.clamp(*lo, *hi);
                    }
                    Action::Continuous(act)
                }
            };
            let step = env.step_into(action, &mut obs)?;
            outcome.ret += step.reward;
            outcome.cost += step.cost;
            if step.terminated || step.truncated {
                return Ok(outcome);
            }
        }
    }
}

/// Run the modified `policy`'s `episodes` (episode e from `reset(seed + e)`) and record every
/// visited state.
pub fn collect(policy: &PolicyFile, env_id: &str, episodes: Episodes, seed: u64) -> Result<Dataset, DatasetError> {
    let mut rec = Recorder::new(policy, env_id, seed)?;
    let mut ds = rec.empty_dataset();
    let per_round = episodes.deterministic + episodes.stochastic;
    let mut e = 0;
    while per_round > 0 && (e < per_round || ds.len() < episodes.min_states) {
        let Some(episode_seed) = crate::seeds::dataset_episode_seed(seed, e) else {
            return Err(DatasetError::TooManyEpisodes(format!(
                "the dataset has {} states after {e} episodes from seed {seed}, short of magnets.min_states = {}; \
                 its episodes may not reach seed {} (DAgger's or the report's): lower magnets.min_states or the seed",
                ds.len(),
                episodes.min_states,
                seed.saturating_add(crate::seeds::DAGGER_LAP_SEEDS).min(crate::seeds::REPORT_SEED)
            )));
        };
        let driver = Driver::Modified { sample: e % per_round >= episodes.deterministic };
        rec.episode(driver, episode_seed, &mut ds)?;
        e += 1;
    }
    Ok(ds)
}

/// DAgger's step: run `episodes` deterministic episodes of `driver` (episode e from
/// `reset(seed + e)`) and add the states it visits, labelled by the modified `policy`, to `ds`.
/// With `pool` > `episodes`, `pool` episodes are run and only the `episodes` worst of them are
/// added — the costliest, of equal costs the lowest returns: a learner's rare failures (a
/// MAGNets policy stalling in a hazard in one episode of a hundred) are what plain DAgger's
/// few episodes miss, and those are the states whose labels it lacks.
pub fn aggregate(
    policy: &PolicyFile,
    driver: &PolicyFile,
    env_id: &str,
    episodes: usize,
    pool: usize,
    seed: u64,
    ds: &mut Dataset,
) -> Result<(), DatasetError> {
    let mut rec = Recorder::new(policy, env_id, seed)?;
    let mut runner = driver.runner();
    let chosen: Vec<u64> = if pool > episodes {
        // the driver and the env are deterministic from a seed: an episode run again for its
        // states is the one that was scored
        let mut scratch = rec.empty_dataset();
        let mut scored = Vec::with_capacity(pool);
        for e in 0..pool as u64 {
            scratch.clear();
            scored.push((rec.episode(Driver::Other(&mut runner), seed + e, &mut scratch)?, e));
        }
        scored.sort_by(|(a, ea), (b, eb)| b.cost.total_cmp(&a.cost).then(a.ret.total_cmp(&b.ret)).then(ea.cmp(eb)));
        scored.into_iter().take(episodes).map(|(_, e)| e).collect()
    } else {
        (0..episodes as u64).collect()
    };
    for e in chosen {
        rec.episode(Driver::Other(&mut runner), seed + e, ds)?;
    }
    Ok(())
}
