//! One module per subcommand; `error` says which exit status an error
//! is told with.

#[macro_use]
pub mod console;

pub mod compare;
pub mod completions;
pub mod error;
pub mod merge;
pub mod paths;
pub mod plan;
pub mod progress;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod simulate;
pub mod slurm;
mod tables;
pub mod tune;

pub use error::CommandError;
