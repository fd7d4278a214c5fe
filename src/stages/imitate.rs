//! The imitate stage: a modified policy trained by DAgger on a teacher (any policy file, an
//! ONNX network trained elsewhere included), as `pipeline --teacher` runs it.

use super::StageError;
use crate::config::RunConfig;
use crate::imitate::{imitate, Imitated, StudentShape};
use crate::policy::PolicyFile;
use crate::progress::Progress;

/// What to imitate, and how.
pub struct ImitateOptions<'a> {
    pub teacher: &'a PolicyFile,
    pub env: &'a str,
    /// `[imitation]` drives DAgger; `[ppo]`'s hidden layers and `[magnets]`' Layer-M shape the
    /// student, `ppo.log_std_init` is its log-std where a continuous teacher has none.
    pub cfg: &'a RunConfig,
    pub seed: u64,
}

/// Run DAgger with a progress bar over its rounds.
pub fn run(opts: &ImitateOptions, progress: &dyn Progress) -> Result<Imitated, StageError> {
    let shape = StudentShape {
        hidden: &opts.cfg.ppo.hidden,
        layer_m: opts.cfg.magnets.layer_m,
        log_std: opts.cfg.ppo.log_std_init as f32,
    };
    let rounds = opts.cfg.imitation.rounds as u64 + 1;
    progress.begin("imitate the teacher (DAgger)", Some(rounds), "rounds");
    let done = imitate(opts.teacher, opts.env, &shape, &opts.cfg.imitation, opts.seed, |r, _| progress.set(r as u64));
    progress.end();
    Ok(done?)
}
