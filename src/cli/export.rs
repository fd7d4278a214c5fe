//! `magnets export --policy FILE`: programs and verification formats (the export stage).

use super::progress::Bars;
use anyhow::Result;
use magnets::export::{ExportInput, Format};
use magnets::policy::Actor;
use magnets::stages::evaluate::{self, EvaluateOptions};
use magnets::stages::export::{self, ExportOptions, Subject};
use magnets::verify::grid::GridReport;
use std::path::PathBuf;

/// Write a policy as a program (Python, C, Rust) and for verification tools (ONNX, NNet,
/// VNN-LIB): DIR/policy.py, policy.h + policy.c, policy.rs, policy.onnx, policy.nnet, vnnlib/.
#[derive(clap::Args)]
pub struct Args {
    /// Policy JSON file (from train, distill or pipeline), or a bare network (.nnet, .onnx
    /// or network JSON), exported as a discrete policy over inputs x0, x1, ...
    #[arg(long)]
    policy: PathBuf,
    /// Formats, comma-separated (default: all; a decision tree's: python, c, rust).
    #[arg(long, value_delimiter = ',', value_parser = |s: &str| s.parse::<Format>())]
    format: Vec<Format>,
    /// Output directory.
    #[arg(long, default_value = "export")]
    out: PathBuf,
    /// Round the programs' constants to D decimals for reading (the paper rounds to 2) and
    /// report the return of the rounded policy; ONNX, NNet and VNN-LIB stay exact.
    #[arg(long)]
    decimals: Option<u32>,
    /// A verify.json of this policy: the VNN-LIB properties use its grid and state its
    /// claims (needed for continuous actions).
    #[arg(long)]
    verify: Option<PathBuf>,
    /// A TOML file with [verify] keys (the grid of the VNN-LIB properties).
    #[arg(long)]
    grid: Option<PathBuf>,
    /// Episodes of the return comparison (with --decimals).
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Write the C program as weight tables and loops instead of straight-line code.
    #[arg(long)]
    c_tables: bool,
    /// Read a bare network (ONNX from PyTorch or SB3, NNet, network JSON) as a policy of this
    /// env: its observation names, domain and verification grid (for VNN-LIB), its return.
    #[arg(long)]
    env: Option<String>,
}

/// Export, list the files, and compare the rounded policy's return with the exact one's.
pub fn run(args: Args) -> Result<()> {
    let s = Subject::read(&args.policy, args.env.as_deref())?;
    let formats = if !args.format.is_empty() {
        args.format.clone()
    } else {
        let (formats, left_out) = s.default_formats(args.verify.is_some());
        if let Some(why) = left_out {
            eprintln!("note: {} is {why}", args.policy.display());
        }
        formats
    };
    let report = args.verify.as_deref().map(GridReport::load).transpose().map_err(anyhow::Error::msg)?;
    let grid = s.vnnlib_grid(&formats, report.as_ref(), args.grid.as_deref())?;
    let input = ExportInput {
        policy: &s.policy,
        names: s.names.clone(),
        observation_space: s.observation_space.clone(),
        grid,
        report: report.as_ref(),
        decimals: args.decimals,
        c_tables: args.c_tables,
    };
    let rounded_episodes = s.is_env.then_some(args.episodes);
    let bars = Bars::new();
    let opts = ExportOptions { input, formats: &formats, out: &args.out, rounded_episodes };
    let done = export::run(&opts, &bars)?;
    println!("{}", done.exported.title);
    println!("{} multiplications per decision; written:", done.exported.multiplies);
    for w in &done.exported.files {
        println!("  {}", w.display());
    }
    if let Some(v) = &done.exported.vnnlib {
        println!("VNN-LIB: {} properties, {} claimed unsat (expected.csv)", v.files, v.claimed_unsat);
    }
    if let (Some(d), Some(rounded)) = (args.decimals, &done.rounded_return) {
        let seed = magnets::seeds::REPORT_SEED;
        let exact_opts =
            EvaluateOptions { actor: Actor::Policy(&s.policy), env: &s.policy.env, episodes: args.episodes, seed };
        let exact = evaluate::run(&exact_opts, &bars)?;
        println!(
            "return over {} episodes (seeds {seed}..): exact {:.2} ± {:.2}, rounded to {d} decimals {:.2} ± {:.2}",
            args.episodes, exact.mean, exact.std, rounded.mean, rounded.std
        );
    }
    Ok(())
}
