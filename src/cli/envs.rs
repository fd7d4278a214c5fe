//! `magnets envs`: every registered env with its spaces, time limit and reward threshold.

use anyhow::Result;
use magnets::envs::{self, describe_brief, Space};
use std::io::Write;

/// List every env with its spaces, time limit and reward threshold.
#[derive(clap::Args)]
pub struct Args {
    /// One JSON object a line (id, alias, observation_space and action_space in full,
    /// max_episode_steps, reward_threshold; `error` for a bridged env this build cannot make)
    /// instead of the table, whose observation column summarizes boxes past 8 dimensions.
    #[arg(long)]
    json: bool,
}

/// Print the table (or the JSON lines) of envs; bridged envs this build cannot make say why.
pub fn run(args: Args) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if !args.json {
        writeln!(out, "{:<26} {:<24} {:<14} {:>6} {:>9}  observation", "id", "alias", "action", "steps", "threshold")?;
    }
    for entry in envs::registered() {
        let e = match envs::make(entry.id) {
            Ok(e) => e,
            Err(err) if entry.is_bridged() => {
                if args.json {
                    let row = serde_json::json!({"id": entry.id, "alias": entry.alias, "error": err.to_string()});
                    writeln!(out, "{row}")?;
                } else {
                    writeln!(out, "{:<26} {:<24} bridged from Gymnasium: {err}", entry.id, entry.alias)?;
                }
                continue;
            }
            Err(err) => return Err(err.into()),
        };
        let s = e.spec();
        let observation = Space::Box(s.observation_space.clone());
        if args.json {
            let row = serde_json::json!({
                "id": s.id,
                "alias": entry.alias,
                "observation_space": observation,
                "action_space": s.action_space,
                "max_episode_steps": s.max_episode_steps,
                "reward_threshold": s.reward_threshold,
            });
            writeln!(out, "{row}")?;
            continue;
        }
        let threshold = s.reward_threshold.map_or("-".to_string(), |t| t.to_string());
        let steps = s.max_episode_steps.map_or("-".to_string(), |t| t.to_string());
        writeln!(
            out,
            "{:<26} {:<24} {:<14} {:>6} {:>9}  {}",
            s.id,
            entry.alias,
            describe_brief(&s.action_space),
            steps,
            threshold,
            describe_brief(&observation)
        )?;
    }
    Ok(())
}
