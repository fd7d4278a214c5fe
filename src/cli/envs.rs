//! `magnets envs`: every registered env with its spaces, time limit and reward threshold.

use anyhow::Result;
use magnets::envs::{self, Space};
use std::io::Write;

/// Print the table of envs; bridged envs this build cannot make say why.
pub fn run() -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{:<26} {:<24} {:<14} {:>6} {:>9}  observation", "id", "alias", "action", "steps", "threshold")?;
    for entry in envs::registered() {
        let e = match envs::make(entry.id) {
            Ok(e) => e,
            Err(err) if entry.is_bridged() => {
                writeln!(out, "{:<26} {:<24} bridged from Gymnasium: {err}", entry.id, entry.alias)?;
                continue;
            }
            Err(err) => return Err(err.into()),
        };
        let s = e.spec();
        let threshold = s.reward_threshold.map_or("-".to_string(), |t| t.to_string());
        let steps = s.max_episode_steps.map_or("-".to_string(), |t| t.to_string());
        writeln!(
            out,
            "{:<26} {:<24} {:<14} {:>6} {:>9}  {}",
            s.id,
            entry.alias,
            s.action_space.describe(),
            steps,
            threshold,
            Space::Box(s.observation_space.clone()).describe()
        )?;
    }
    Ok(())
}
