//! The files of a training directory and the CSV rows written into them.

use super::super::{io, StageError};
use crate::atomic_file::write_atomic;
use crate::ppo::UpdateMetrics;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Column names of `metrics.csv`, one row per update.
pub const METRICS_HEADER: &str =
    "update,steps,wall_s,mean_return,mean_length,episodes,pi_loss,v_loss,approx_kl,entropy,clip_frac,pi_lr,pi_steps,mean_cost,lagrange,cv_loss";

/// Column names of `eval.csv`, one row per periodic evaluation.
pub const EVAL_HEADER: &str = "steps,wall_s,mean,std,mean_length";

/// Column names of `selection.csv`, one row per selection evaluation (`ppo.select_every`):
/// the deterministic policy's return and, on tasks with costs, its cost (mean and standard
/// error of the mean; empty without costs), and whether it became the kept policy.
pub const SELECTION_HEADER: &str = "steps,mean,std,cost_mean,cost_se,kept";

/// Column names of `finalists.csv`, one row per finalist of the second look
/// (`ppo.select_finalists`): its step, its screening score (return and cost), then its second
/// look's as `selection.csv` has them (kept: the best so far; the last such row is the saved
/// policy).
pub const FINALISTS_HEADER: &str = "steps,screened_mean,screened_cost_mean,mean,std,cost_mean,cost_se,kept";

/// Name of the checkpoint file in a training directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";

/// Where a training run keeps its files.
pub struct TrainFiles {
    pub config: PathBuf,
    pub metrics: PathBuf,
    pub evals: PathBuf,
    pub selections: PathBuf,
    pub finalists: PathBuf,
    pub checkpoint: PathBuf,
    pub policy: PathBuf,
    pub policy_last: PathBuf,
    pub reward_curve: PathBuf,
}

impl TrainFiles {
    /// The files of the training directory `dir`.
    pub fn in_dir(dir: &Path) -> Self {
        TrainFiles {
            config: dir.join("config.toml"),
            metrics: dir.join("metrics.csv"),
            evals: dir.join("eval.csv"),
            selections: dir.join("selection.csv"),
            finalists: dir.join("finalists.csv"),
            checkpoint: dir.join(CHECKPOINT_FILE),
            policy: dir.join("policy.json"),
            policy_last: dir.join("policy_last.json"),
            reward_curve: dir.join("reward_curve.png"),
        }
    }

    /// `metrics.csv` (with periodic evaluation `eval.csv`, with model selection
    /// `selection.csv`) as a fresh run starts them: the header alone.
    pub fn start_tables(&self, periodic: bool, selection: bool) -> Result<(), StageError> {
        std::fs::write(&self.metrics, format!("{METRICS_HEADER}\n")).map_err(io(&self.metrics))?;
        if periodic {
            std::fs::write(&self.evals, format!("{EVAL_HEADER}\n")).map_err(io(&self.evals))?;
        }
        if selection {
            std::fs::write(&self.selections, format!("{SELECTION_HEADER}\n")).map_err(io(&self.selections))?;
        }
        Ok(())
    }

    /// `metrics.csv` open for appending rows.
    pub fn metrics_writer(&self) -> Result<std::io::BufWriter<std::fs::File>, StageError> {
        let f = std::fs::OpenOptions::new().append(true).open(&self.metrics).map_err(io(&self.metrics))?;
        Ok(std::io::BufWriter::new(f))
    }
}

/// One `metrics.csv` row.
pub fn metrics_row(m: &UpdateMetrics) -> String {
    format!(
        "{},{},{:.3},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
        m.pi_steps,
        m.mean_cost,
        m.lagrange,
        m.cv_loss
    )
}

/// A CSV file with `header` holding only the rows of the file at `path` whose first field is at
/// most `max_key` (the rows an interrupted session wrote after its checkpoint go: resuming
/// writes them again); a missing file becomes the header alone.
pub fn keep_rows_up_to(path: &Path, header: &str, max_key: u64) -> std::io::Result<()> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(e),
    };
    let mut kept = format!("{header}\n");
    for line in text.lines().skip(1) {
        if line.split(',').next().and_then(|k| k.parse::<u64>().ok()).is_some_and(|k| k <= max_key) {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    write_atomic(path, kept.as_bytes())
}

/// Append one line to the file at `path`.
pub fn append_line(path: &Path, line: &str) -> std::io::Result<()> {
    let mut f = std::fs::OpenOptions::new().append(true).open(path)?;
    f.write_all(line.as_bytes())?;
    f.write_all(b"\n")
}

/// (steps, mean_return) of every row of a metrics file (all sessions of a resumed run).
pub fn read_return_curve(path: &Path) -> std::io::Result<Vec<(f64, f64)>> {
    read_curve(path, "mean_return")
}

/// (steps, mean_cost) of every row of a metrics file that has the column.
pub fn read_cost_curve(path: &Path) -> std::io::Result<Vec<(f64, f64)>> {
    read_curve(path, "mean_cost")
}

/// (steps, `column`) of every row of a metrics file; rows without the column (written before
/// it existed, by an older session of a resumed run) are left out.
fn read_curve(path: &Path, column: &str) -> std::io::Result<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let Some(col) = header.iter().position(|h| *h == column) else { return Ok(Vec::new()) };
    Ok(lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f.get(1)?.parse().ok()?, f.get(col)?.parse().ok()?))
        })
        .collect())
}
