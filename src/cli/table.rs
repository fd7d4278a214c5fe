//! `magnets table2` and `magnets table8`: the paper's tables as units (one env and seed, or
//! one size), resumable, shardable (`--shard K/N`) and merged (`... merge DIR...`).

use super::progress::Bars;
use anyhow::{bail, Result};
use magnets::tables::{self, merge, run_table, Shard, TableKind, TableOptions, UnitKey};
use std::path::PathBuf;

/// Join the shard files of a sharded table run.
#[derive(clap::Subcommand)]
pub enum TableCommand {
    /// Join the slices' files (`<table>-shard-K-of-N.json` in each DIR) into the table; a unit
    /// missing from every slice or in two is an error naming it.
    Merge {
        /// Directories holding the slices' files (each slice's --out).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the table is written (default: the first DIR).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Table 2 and Figure 8: the pipeline (PPO original, modified, MAGNets), VIPER and PIRL on
/// every env and seed, mean ± std over seeds with the paper's values.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Table2Args {
    #[command(subcommand)]
    command: Option<TableCommand>,
    /// Envs, comma-separated ids or aliases (default: cartpole, mountaincar-continuous,
    /// bipedalwalker, acrobot, lunarlander, mountaincar, pendulum).
    #[arg(long, value_delimiter = ',')]
    envs: Vec<String>,
    /// Seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0u64, 1, 2, 3])]
    seeds: Vec<u64>,
    /// Output directory: the shard file, and for a whole run table2.json, table2.md, figure8.png.
    #[arg(long, default_value = "runs/table2")]
    out: PathBuf,
    /// Where the units' run directories are (default: --out); a finished unit there is reused.
    #[arg(long)]
    runs: Option<PathBuf>,
    /// Run only slice K of N of the units (0-based), e.g. a Slurm array task's
    /// $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT; join the slices with `table2 merge`.
    #[arg(long)]
    shard: Option<String>,
    /// A TOML file whose keys override every env's defaults.
    #[arg(long)]
    config: Option<PathBuf>,
}

/// The paper's sweeps: Table 7 (Layer-M sizes at a fixed MAGNet size on Ant, Hopper and
/// HalfCheetah through the Gymnasium bridge; a build with --features gym) and Table 8 (MAGNet
/// sizes at a fixed Layer-M: Acrobot 6x6/8x8/10x10 at M = 1, LunarLander 2x2/3x3/4x4 at M = 4),
/// with the paper's values.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<TableCommand>,
    /// Only these envs of the sweeps (Table 7: ant, hopper, halfcheetah; Table 8: acrobot,
    /// lunarlander).
    #[arg(long, value_delimiter = ',')]
    envs: Vec<String>,
    /// Seeds, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0u64])]
    seeds: Vec<u64>,
    /// Output directory: the shard file, and for a whole run <table>.json and <table>.md
    /// (default runs/table7 or runs/table8).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where the units' run directories are (default: --out).
    #[arg(long)]
    runs: Option<PathBuf>,
    /// Run only slice K of N of the units; join the slices with `merge`.
    #[arg(long)]
    shard: Option<String>,
    /// A TOML file whose keys override every env's defaults.
    #[arg(long)]
    config: Option<PathBuf>,
}

/// The aliases of `envs` (each checked), in order.
fn aliases(envs: &[String]) -> Result<Vec<String>> {
    envs.iter().map(|e| Ok(magnets::envs::resolve_id(e)?.alias.to_string())).collect()
}

fn finish(done: &magnets::tables::ShardFile, written: &[PathBuf], out: &std::path::Path) {
    println!("{} units", done.units.len());
    if written.is_empty() {
        let s = done.shard.expect("a run without files is a shard");
        println!("slice {}/{} written to {}; join the slices with `merge`", s.k, s.n, out.display());
    }
    for w in written {
        println!("written: {}", w.display());
    }
    if let Some(md) = written.iter().find(|p| p.extension().is_some_and(|e| e == "md")) {
        if let Ok(text) = std::fs::read_to_string(md) {
            println!("\n{text}");
        }
    }
}

fn run_units(
    table: TableKind,
    units: Vec<UnitKey>,
    out: &std::path::Path,
    runs: Option<&std::path::Path>,
    shard: Option<&str>,
    config: Option<&std::path::Path>,
) -> Result<()> {
    let shard = shard.map(Shard::parse).transpose().map_err(anyhow::Error::msg)?;
    let opts = TableOptions { table, units, runs: runs.unwrap_or(out), out, shard, config };
    let bars = Bars::new();
    let (done, written) = run_table(&opts, &bars)?;
    finish(&done, &written, out);
    Ok(())
}

fn run_merge(dirs: &[PathBuf], out: Option<&PathBuf>) -> Result<()> {
    let out = out.unwrap_or(&dirs[0]);
    let (done, written) = merge(dirs, out)?;
    finish(&done, &written, out);
    Ok(())
}

/// `magnets table2 ...`.
pub fn run_table2(a: Table2Args) -> Result<()> {
    if let Some(TableCommand::Merge { dirs, out }) = &a.command {
        return run_merge(dirs, out.as_ref());
    }
    let envs = if a.envs.is_empty() {
        tables::table2::DEFAULT_ENVS.iter().map(|e| e.to_string()).collect()
    } else {
        aliases(&a.envs)?
    };
    if a.seeds.is_empty() {
        bail!("--seeds: give at least one seed");
    }
    let units = envs
        .iter()
        .flat_map(|e| {
            a.seeds.iter().map(move |s| UnitKey { env: e.clone(), seed: *s, layer_m: None, magnet_size: None })
        })
        .collect();
    run_units(TableKind::Table2, units, &a.out, a.runs.as_deref(), a.shard.as_deref(), a.config.as_deref())
}

/// `magnets table7 ...` and `magnets table8 ...`.
pub fn run_sweep(table: TableKind, a: SweepArgs) -> Result<()> {
    if let Some(TableCommand::Merge { dirs, out }) = &a.command {
        return run_merge(dirs, out.as_ref());
    }
    let mut units = tables::sweeps::units(table, &a.seeds);
    if !a.envs.is_empty() {
        let only: Vec<String> = a.envs.iter().map(|e| e.trim().to_lowercase()).collect();
        if let Some(e) = only.iter().find(|e| !units.iter().any(|u| u.env == **e)) {
            let mut names: Vec<String> = units.iter().map(|u| u.env.clone()).collect();
            names.dedup();
            bail!("--envs: {e} has no {} sweep (its sweeps: {})", table.name(), names.join(", "));
        }
        units.retain(|u| only.contains(&u.env));
    }
    // every env must exist in this build (Table 7's come through --features gym)
    for u in &units {
        magnets::envs::resolve_id(&u.env)?;
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{}", table.name())));
    run_units(table, units, &out, a.runs.as_deref(), a.shard.as_deref(), a.config.as_deref())
}
