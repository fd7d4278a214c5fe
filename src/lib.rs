//! magnets: Gymnasium-exact envs, PPO, and MAGNets distillation into small, verifiable policies.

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
pub mod scene;
pub mod seeds;
pub mod stages;
pub mod tables;
pub mod verify;
