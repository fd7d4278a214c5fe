//! magnets: Gymnasium-exact envs, PPO, and MAGNets distillation into small, verifiable policies.
//!
//! The command line (`magnets pipeline cartpole`) is one way in; the library is the other. Each
//! step of the method is a function of [`stages`] taking its options and a
//! [`Progress`](progress::Progress) (a progress bar, or [`Silent`](progress::Silent)); the
//! defaults of every env are `assets/<env>.toml`, read by [`config::RunConfig::load`];
//! [`pipeline::run`] chains every step as the command line does.
//!
//! # Train, distil and verify CartPole from Rust
//!
//! A modified policy (PPO with a two-neuron Layer-M; 20,000 steps here, not enough to balance
//! the pole for long, but enough to show the steps), its dataset, one MAGNet per live Layer-M
//! neuron, and the exact action sets of the MAGNets policy on CartPole's 1024-cube grid:
//!
//! ```
//! use magnets::config::RunConfig;
//! use magnets::progress::Silent;
//! use magnets::stages::{dataset::DatasetOptions, distill::DistillOptions, train::Start, train::TrainOptions};
//! use magnets::stages::{self, verify::GridOptions};
//! use magnets::verify::{grid::Method, ExactOptions};
//!
//! let dir = std::env::temp_dir().join(format!("magnets-crate-example-{}", std::process::id()));
//! let mut cfg = RunConfig::load("cartpole", None)?; // assets/cartpole.toml
//! cfg.ppo.layer_m = cfg.magnets.layer_m; // train the modified policy
//! cfg.magnets.epochs = 50;
//! let env = "CartPole-v1";
//! let train_dir = dir.join("train");
//! let train = TrainOptions { env, cfg: &cfg, seed: 0, dir: &train_dir, start: Start::Fresh, steps: Some(20_000), periodic: None };
//! let modified = stages::train::run(&train, &Silent)?.policy;
//!
//! let data = DatasetOptions { modified: &modified, env, cfg: &cfg.magnets, seed: 0 };
//! let dataset = stages::dataset::run(&data, &Silent)?;
//! let distill = DistillOptions {
//!     modified: &modified,
//!     env,
//!     dataset: &dataset,
//!     cfg: &cfg.magnets,
//!     seed: 0,
//!     cost_limit: None,
//!     policy_path: Some(&dir.join("magnets.json")),
//!     plot_path: None,
//! };
//! let (distilled, magnets) = stages::distill::run(&distill, &Silent)?;
//! assert_eq!(distilled.fits.len(), distilled.live.len()); // one MAGNet per live neuron
//!
//! let out = dir.join("verify.json");
//! let method = Method::Exact(ExactOptions::default());
//! let grid = GridOptions { policy: &magnets, grid: &cfg.verify.grid, method, shard: None, out: &out };
//! let report = stages::verify::grid(&grid, &Silent)?.report;
//! assert_eq!(report.exact_cubes, 1024); // every cube's action set is exact
//! let returns = magnets::policy::evaluate(&magnets, env, 10, magnets::seeds::REPORT_SEED)?;
//! assert_eq!(returns.episodes, 10); // `returns.mean`: the MAGNets policy's mean return
//! std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `examples/` has more: an env of your own behind [`envs::Env`], deciding a VNN-LIB property,
//! and exporting a policy as a program (`cargo run --release --example NAME`).

pub mod atomic_file;
pub mod baselines;
pub mod config;
pub mod distill;
pub mod envs;
pub mod export;
pub mod file_bytes;
pub mod imitate;
pub mod interval;
pub mod nn;
pub mod pipeline;
pub mod policy;
pub mod ppo;
pub mod progress;
pub mod reach;
pub mod render;
pub mod report;
pub mod results;
pub mod scene;
pub mod seeds;
pub mod stages;
pub mod tables;
pub mod verify;
