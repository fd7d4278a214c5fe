//! Training into a directory: progress bar, metrics CSV, resolved config, final policy.

use super::{PpoError, Trainer, UpdateMetrics};
use crate::atomic_file::write_atomic;
use crate::config::RunConfig;
use crate::policy::PolicyFile;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a finished training run left behind.
pub struct TrainedRun {
    pub policy: PolicyFile,
    pub policy_path: PathBuf,
    pub metrics: Vec<UpdateMetrics>,
    pub steps: u64,
    pub wall_s: f64,
}

/// Column names of `metrics.csv`, one row per update.
pub const METRICS_HEADER: &str =
    "update,steps,wall_s,mean_return,mean_length,episodes,pi_loss,v_loss,approx_kl,entropy,clip_frac,pi_lr,pi_steps";

fn csv_row(m: &UpdateMetrics) -> String {
    format!(
        "{},{},{:.3},{},{},{},{},{},{},{},{},{},{}",
        m.update,
        m.steps,
        m.wall_s,
        m.mean_return,
        m.mean_length,
        m.episodes,
        m.pi_loss,
        m.v_loss,
        m.approx_kl,
        m.entropy,
        m.clip_frac,
        m.pi_lr,
        m.pi_steps
    )
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> PpoError + '_ {
    move |e| PpoError::Io { path: path.display().to_string(), cause: e }
}

/// Train `env` with `cfg` and `seed`; write `config.toml`, `metrics.csv` and `policy.json`
/// into `dir`. `show_progress` draws a progress bar on stderr.
pub fn train_to_dir(
    env: &str,
    cfg: &RunConfig,
    seed: u64,
    dir: &Path,
    show_progress: bool,
) -> Result<TrainedRun, PpoError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let config_path = dir.join("config.toml");
    write_atomic(&config_path, cfg.to_toml().as_bytes()).map_err(io_err(&config_path))?;
    let mut trainer = Trainer::new(env, &cfg.ppo, seed)?;
    let csv_path = dir.join("metrics.csv");
    let mut csv = std::io::BufWriter::new(std::fs::File::create(&csv_path).map_err(io_err(&csv_path))?);
    writeln!(csv, "{METRICS_HEADER}").map_err(io_err(&csv_path))?;
    let bar =
        if show_progress { indicatif::ProgressBar::new(cfg.ppo.total_steps) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} {bar:30} {pos}/{len} steps  {msg}  [{elapsed_precise}]")
            .expect("template"),
    );
    bar.set_prefix(trainer.spec().id.clone());
    let mut metrics = Vec::new();
    while !trainer.done() {
        let m = trainer.update()?;
        writeln!(csv, "{}", csv_row(&m)).map_err(io_err(&csv_path))?;
        bar.set_position(m.steps.min(cfg.ppo.total_steps));
        bar.set_message(format!("return {:.1} (len {:.0}, {} episodes)", m.mean_return, m.mean_length, m.episodes));
        metrics.push(m);
    }
    bar.finish_and_clear();
    csv.flush().map_err(io_err(&csv_path))?;
    let policy = trainer.policy();
    let policy_path = dir.join("policy.json");
    policy.save(&policy_path).map_err(|e| PpoError::Policy(e.to_string()))?;
    let wall_s = metrics.last().map_or(0.0, |m| m.wall_s);
    Ok(TrainedRun { policy, policy_path, steps: trainer.steps(), wall_s, metrics })
}
