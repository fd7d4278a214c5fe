//! Imitation of a teacher (`pipeline --teacher`): a modified policy (with Layer-M) trained by
//! DAgger on a policy trained elsewhere — the teacher's own episodes first, then rounds of the
//! student's episodes labelled with the teacher's actions (Ross et al. 2011), each round
//! refitting on everything gathered; the round whose student returns most on the selection
//! episodes is kept (`dagger.rs`, the loop every imitation here runs).

mod config;
pub mod dagger;
mod student;

pub use config::ImitationConfig;
pub use dagger::{dagger, Kept, RoundEpisodes, Schedule, ScheduleError};
pub use student::{Labelled, Student};

use crate::envs::{make, Action, EnvError, Space};
use crate::policy::{evaluate, ActionOut, PolicyFile, PolicyKind, PolicyNet, PolicyRunner, Score};
use crate::seeds::{self, SELECTION_SEED};
use serde::Serialize;

/// One DAgger round: the data it fitted on and how its student did.
#[derive(Clone, Debug, Serialize)]
pub struct Round {
    /// States in the dataset after this round's episodes.
    pub states: usize,
    /// Mean training loss of the round's last pass.
    pub loss: f64,
    /// The student's mean return on the selection episodes.
    pub selection_return: f64,
}

/// The imitation's outcome: the kept student as a modified policy, and every round.
#[derive(Clone, Debug)]
pub struct Imitated {
    pub policy: PolicyFile,
    pub rounds: Vec<Round>,
    /// Index of the kept round (0: fitted on the teacher's episodes alone).
    pub kept: usize,
    /// Discrete: share of dataset states where the kept student picks the teacher's action.
    /// Box: mean |difference| of their clipped actions.
    pub fidelity: f64,
}

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
pub enum ImitateError {
    #[error("imitation: {0}")]
    Config(String),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
}

/// What the network of an imitating student looks like.
pub struct StudentShape<'a> {
    pub hidden: &'a [usize],
    pub layer_m: usize,
    /// Continuous actions: the student's log standard deviation per action dimension where the
    /// teacher has none (an ONNX network gives only the means): `ppo.log_std_init`. It makes
    /// the student's sampled episodes (the distillation dataset's stochastic ones) sample.
    pub log_std: f32,
}

/// Record `episodes` episodes of `env` from seeds `first_seed..` driven by `driver`, every
/// state labelled with `teacher`'s deterministic action, into `out`.
pub(crate) fn record(
    env_id: &str,
    driver: &PolicyFile,
    teacher: &mut PolicyRunner<'_>,
    episodes: usize,
    first_seed: u64,
    out: &mut Labelled,
) -> Result<(), EnvError> {
    let mut env = make(env_id)?;
    let mut obs = vec![0.0f32; env.spec().obs_dim()];
    let mut driving = driver.runner();
    let mut action = vec![0.0f32; env.spec().action_space.num_outputs()];
    for e in 0..episodes {
        env.reset_into(Some(first_seed + e as u64), &mut obs);
        loop {
            out.states.extend_from_slice(&obs);
            match teacher.act(&obs) {
                ActionOut::Discrete(a) => out.actions.push(a as f32),
                ActionOut::Continuous(v) => out.actions.extend_from_slice(v),
            }
            let step = match driving.act(&obs) {
                ActionOut::Discrete(a) => env.step_into(Action::Discrete(a as i64), &mut obs)?,
                ActionOut::Continuous(v) => {
                    action.copy_from_slice(v);
                    env.step_into(Action::Continuous(&action), &mut obs)?
                }
            };
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    Ok(())
}

/// The student's network as a modified policy of the teacher's env; for continuous actions
/// with the teacher's log-std, or `shape.log_std` where the teacher has none.
fn as_policy(student: &Student, teacher: &PolicyFile, shape: &StudentShape) -> PolicyFile {
    let log_std = match &teacher.action_space {
        Space::Discrete(_) => None,
        Space::Box(b) => {
            Some(teacher.log_std.clone().filter(|l| l.len() == b.dim()).unwrap_or_else(|| vec![shape.log_std; b.dim()]))
        }
    };
    PolicyFile {
        env: teacher.env.clone(),
        kind: PolicyKind::Modified,
        action_space: teacher.action_space.clone(),
        layer_m: (shape.layer_m > 0).then_some(shape.layer_m),
        net: PolicyNet::Relu(student.net()),
        log_std,
        live_neurons: None,
    }
}

/// How closely `policy` acts as the labels say on `data`.
pub(crate) fn fidelity(policy: &PolicyFile, data: &Labelled) -> f64 {
    let (sd, ad) = (data.state_dim, data.action_dim);
    let mut run = policy.runner();
    let n = data.len();
    let mut sum = 0.0;
    for k in 0..n {
        let s = &data.states[k * sd..(k + 1) * sd];
        match run.act(s) {
            ActionOut::Discrete(a) => sum += f64::from(a as f32 == data.actions[k]),
            ActionOut::Continuous(v) => {
                let t = &data.actions[k * ad..(k + 1) * ad];
                sum += v.iter().zip(t).map(|(a, b)| (a - b).abs() as f64).sum::<f64>() / ad as f64;
            }
        }
    }
    sum / n.max(1) as f64
}

/// DAgger over `teacher` in `env_id` into a student of `shape`; `on_round(round, rounds)`
/// reports progress.
pub fn imitate(
    teacher: &PolicyFile,
    env_id: &str,
    shape: &StudentShape,
    cfg: &ImitationConfig,
    seed: u64,
    mut on_round: impl FnMut(usize, usize),
) -> Result<Imitated, ImitateError> {
    cfg.validate().map_err(ImitateError::Config)?;
    let spec = make(env_id)?.spec().clone();
    let (discrete, action_dim) = match &spec.action_space {
        Space::Discrete(n) => (Some(*n), 1),
        Space::Box(b) => (None, b.dim()),
    };
    let mut rng = seeds::stream(seed, seeds::IMITATION);
    let mut teacher_run = teacher.runner();
    let mut data = Labelled { state_dim: spec.obs_dim(), action_dim, ..Default::default() };
    let outputs = spec.action_space.num_outputs();
    let mut student: Option<Student> = None;
    let mut rounds = Vec::new();
    let kept = dagger(&cfg.dagger_schedule(seed), None, |r, eps, driver: Option<&PolicyFile>| {
        on_round(r, cfg.rounds);
        record(env_id, driver.unwrap_or(teacher), &mut teacher_run, eps.count, eps.first_seed, &mut data)?;
        // the student's first weights see the teacher's states (its input scaling)
        let student = student
            .get_or_insert_with(|| Student::new(&data, shape.hidden, shape.layer_m, outputs, discrete, &mut rng));
        let loss = student.fit(&data, cfg.epochs, cfg.batch_size, cfg.lr, &mut rng);
        let policy = as_policy(student, teacher, shape);
        let selection = Score::from(&evaluate(&policy, env_id, cfg.select_episodes, SELECTION_SEED)?);
        rounds.push(Round { states: data.len(), loss, selection_return: selection.mean });
        Ok::<_, ImitateError>((policy, selection))
    })?;
    let (policy, kept) = (kept.candidate, kept.round);
    let fidelity = fidelity(&policy, &data);
    Ok(Imitated { policy, rounds, kept, fidelity })
}
