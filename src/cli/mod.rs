//! The subcommands, one file each: clap `Args`, the mapping onto library calls (a stage, or a
//! library function), and the printing of the summary. No stage logic lives here.

pub mod baseline;
pub mod bench;
pub mod distill;
pub mod env;
pub mod envs;
pub mod eval;
pub mod export;
#[cfg(feature = "gym")]
pub mod gym_worker;
pub mod pipeline;
pub mod predict;
pub mod profile;
pub mod progress;
pub mod reach;
pub mod render;
pub mod report;
pub mod results;
pub mod table;
pub mod train;
pub mod verify;
