//! `magnets profile --policy FILE`: the C program on an ATmega328P under simavr (the profile stage).

use super::progress::Bars;
use anyhow::Result;
use magnets::export::avr::{describe, ProfileOutcome};
use magnets::export::ExportInput;
use magnets::stages::export::Subject;
use std::path::PathBuf;

/// Build a policy's C program for an Arduino Uno (ATmega328P) with avr-gcc and time one
/// decision on simavr: cycles, flash and RAM bytes (writes DIR/profile.json).
#[derive(clap::Args)]
pub struct Args {
    /// Policy JSON file, or a bare network (.nnet, .onnx or network JSON) as for export.
    #[arg(long)]
    policy: PathBuf,
    /// Working and output directory.
    #[arg(long, default_value = "avr")]
    out: PathBuf,
    /// Round the constants to D decimals first.
    #[arg(long)]
    decimals: Option<u32>,
    /// Build the C program as weight tables in flash and loops (for networks too big to
    /// write out straight-line, such as the original 64 x 64 PPO policy).
    #[arg(long)]
    tables: bool,
    /// Read a bare network as a policy of this env (its observation names), as for export.
    #[arg(long)]
    env: Option<String>,
}

/// Profile, then print cycles, flash and RAM (or why nothing was profiled).
pub fn run(args: Args) -> Result<()> {
    let s = Subject::read(&args.policy, args.env.as_deref())?;
    let input = ExportInput {
        policy: &s.policy,
        names: s.names.clone(),
        observation_space: s.observation_space.clone(),
        grid: None,
        report: None,
        decimals: args.decimals,
        c_tables: args.tables,
    };
    match magnets::stages::profile::run(&input, &args.out, &Bars::new())? {
        ProfileOutcome::Skipped(line) => println!("{line}"),
        ProfileOutcome::Profiled(p) => {
            println!("{}", describe(&p));
            println!("profile: {}", args.out.join("profile.json").display());
        }
    }
    Ok(())
}
