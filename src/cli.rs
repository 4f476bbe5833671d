//! Command-line interface (clap derive types). Nothing below this file sees clap.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Declarative experiment-batch runner for a neurointerface-controlled
/// nonholonomic robot (NN feedforward, PD and adaptive fuzzy compensators).
#[derive(Debug, Parser)]
#[command(name = "neurointerface", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one configuration and print its metrics.
    Simulate(SimulateArgs),
}

/// `neurointerface simulate CONFIG.yaml`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Run configuration (YAML).
    pub config: PathBuf,
    /// Print one JSON object (status, diverged_at and the SPEC §12 metrics) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the per-step rows to this Parquet file.
    #[arg(long, value_name = "FILE.parquet")]
    pub trajectory: Option<PathBuf>,
    /// Cache directory; a trained neural network (`feedforward: nn`) is kept in DIR/nn/<key>.json
    /// and reused by every later run that needs the same network.
    #[arg(long, value_name = "DIR", default_value = "results/cache")]
    pub cache: PathBuf,
}
