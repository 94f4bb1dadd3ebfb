//! Parameter sweeps (`evtms sweep`): a plan of varied dotted keys over a base scenario,
//! expanded to runs by id ([`plan`], [`sample`]), run on all cores with a crash-safe results
//! journal and resume ([`runner`], [`journal`]), written as CSV and Parquet
//! ([`parquet_out`]), sharded for Slurm job arrays or GNU parallel and merged back
//! ([`runner::merge`], [`slurm`]), and plotted ([`plot`]). `docs/sweeps.md` is the guide.

pub mod journal;
pub mod parquet_out;
pub mod plan;
pub mod plot;
pub mod rank;
pub mod runner;
pub mod sample;
pub mod slurm;

pub use plan::{Mode, Plan};
pub use runner::{Shard, SweepError, SweepOptions, SweepReport, merge, run_sweep};
