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
    /// Expand an experiment file and list its runs; nothing runs.
    Plan(PlanArgs),
    /// Run every run of an experiment file (resuming what is already done).
    Run(RunArgs),
    /// Write a markdown report with plots from an experiment's results.
    Report(ReportArgs),
    /// Check an experiment's results against a baseline runs.parquet (exit 1 when something got worse).
    Compare(CompareArgs),
    /// Assemble runs.parquet from the records of shards (exit 1 when runs are missing or failed).
    Merge(MergeArgs),
    /// Write (and with --submit, submit) Slurm batch scripts that run an experiment as shards.
    Slurm(SlurmArgs),
    /// Run the reproduction experiments and write the paper's claims one by one (reports/reproduction).
    Reproduce(ReproduceArgs),
    /// Search each variant's best settings (the file's `search:` section) on common random
    /// numbers, re-test each winner on held-out replicates, and compare the tuned variants.
    Tune(TuneArgs),
    /// Print a shell completion script for bash, zsh, fish, elvish or powershell.
    Completions(CompletionsArgs),
    /// Print the man page (roff) of the tool or of one subcommand; with --dir, write every page.
    Man(ManArgs),
}

/// `neurointerface completions SHELL`.
#[derive(Debug, clap::Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `neurointerface man [COMMAND] [--dir DIR]`.
#[derive(Debug, clap::Args)]
pub struct ManArgs {
    /// A subcommand (e.g. `run`): print its page, neurointerface-COMMAND(1); default: the
    /// page of the tool, neurointerface(1).
    #[arg(value_name = "COMMAND", value_parser = subcommand_name)]
    pub command: Option<String>,
    /// Write every page (neurointerface.1 and one neurointerface-COMMAND.1 per subcommand)
    /// into DIR instead of printing one, e.g. for /usr/local/share/man/man1.
    #[arg(long, value_name = "DIR", conflicts_with = "command")]
    pub dir: Option<PathBuf>,
}

/// A name of one of [`Command`]'s subcommands, for `man COMMAND`.
fn subcommand_name(name: &str) -> Result<String, String> {
    let cli = <Cli as clap::CommandFactory>::command();
    if cli.find_subcommand(name).is_some() {
        Ok(name.to_string())
    } else {
        let names: Vec<&str> = cli.get_subcommands().map(|c| c.get_name()).collect();
        Err(format!("not a subcommand; allowed: {}", names.join(", ")))
    }
}

/// `neurointerface merge RESULTS_DIR [SHARD_DIR...]`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The experiment's results directory (DIR/<name>), where runs.parquet goes.
    pub results: PathBuf,
    /// Experiment directories of shards run elsewhere; their records and trajectories are copied in.
    pub shard_dirs: Vec<PathBuf>,
}

/// `neurointerface slurm EXPERIMENT --shards N [...]`.
#[derive(Debug, clap::Args)]
pub struct SlurmArgs {
    /// Experiment file (YAML).
    pub experiment: PathBuf,
    /// Number of shards (array tasks).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub shards: u32,
    /// Results go to DIR/<experiment name>/, the scripts to DIR/<name>/slurm/.
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub out: PathBuf,
    /// Slurm partition of every job; default: the cluster's default.
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,
    /// Time limit of every job (Slurm's format, e.g. 30, 2:00:00, 1-12).
    #[arg(long, value_name = "T")]
    pub time: Option<String>,
    /// CPUs per task; each shard runs with that many threads.
    #[arg(long, value_name = "C", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub cpus_per_task: u32,
    /// Largest array size (MaxArraySize); default: the cluster's, from `scontrol show config`, else 1001.
    #[arg(long, value_name = "M", value_parser = clap::value_parser!(u32).range(1..))]
    pub max_array_size: Option<u32>,
    /// Override a key of the base run configuration (as for `run`). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Submit the jobs with sbatch, in order with their dependencies, and print their ids.
    #[arg(long)]
    pub submit: bool,
}

/// `neurointerface compare RESULTS BASELINE [--rule M=FIELDS]... [--rules FILE] [--format F] ...`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The results: a runs.parquet, or the directory holding it (e.g. results/fig9).
    pub results: PathBuf,
    /// The baseline: a runs.parquet, or the directory holding it (e.g. results/baselines/fig9).
    pub baseline: PathBuf,
    /// A metric's rule, e.g. `rms_position_error=lower,rtol=0.01,atol=1e-6` (direction:
    /// lower, higher, either or info; each field optional). Repeatable; beats every other source.
    #[arg(long = "rule", value_name = "METRIC=FIELDS")]
    pub rules: Vec<String>,
    /// A YAML rules file: metric → {direction, rtol, atol}. Beats the experiment's `regression:`.
    #[arg(long = "rules", value_name = "FILE")]
    pub rules_file: Option<PathBuf>,
    /// Take the `regression:` section from this experiment file instead of RESULTS/experiment.yaml.
    #[arg(long, value_name = "FILE")]
    pub experiment: Option<PathBuf>,
    /// Relative tolerance of every metric: |now − base| ≤ atol + rtol·|base|
    /// (with --strict: default 1e-9).
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of every metric, in the metric's unit (with --strict: default 0).
    #[arg(long)]
    pub atol: Option<f64>,
    /// Any change beyond the tolerance fails, better or worse (a bit-for-bit check).
    #[arg(long)]
    pub strict: bool,
    /// Missing runs and metrics do not fail the gate (they are still listed).
    #[arg(long)]
    pub allow_missing: bool,
    /// A baseline without rows is accepted (otherwise it is bad input).
    #[arg(long)]
    pub allow_empty: bool,
    /// A table whose content digest is absent or does not match (made by hand or by
    /// another tool, or edited), with no run records beside it to rebuild it from, is
    /// used as it is, with a warning (otherwise it is bad input).
    #[arg(long)]
    pub allow_unverified: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = CompareFormat::Text)]
    pub format: CompareFormat,
    /// After printing the comparison, copy the results' runs.parquet over the baseline
    /// (refused when a run failed).
    #[arg(long)]
    pub accept: bool,
}

/// `compare --format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CompareFormat {
    /// Lines for a terminal or a CI log.
    Text,
    /// A table for a pull-request comment.
    Markdown,
    /// One JSON object.
    Json,
}

/// `neurointerface report RESULTS_DIR [--out DIR]`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// An experiment's results directory, as written by `run` (e.g. results/fig9).
    pub results: PathBuf,
    /// Where to write README.md and its SVG plots; default reports/<name>.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// `neurointerface reproduce [--results DIR] [--out DIR] [--jobs N] [--quiet]`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Results root to run the experiments into (their directories:
    /// fig8_claim, fig9_readings, antecedents).
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub results: PathBuf,
    /// Where to write README.md and its plot.
    #[arg(long, value_name = "DIR", default_value = "reports/reproduction")]
    pub out: PathBuf,
    /// The repository root, where `experiments/` is.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub root: PathBuf,
    /// Threads for planning, training, runs and tables; default: all cores.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub jobs: Option<u32>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// `neurointerface tune EXPERIMENT.yaml [--out DIR] [--jobs N] [--set KEY=VALUE]... [--quiet]`.
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Experiment file (YAML) with a `search:` section.
    pub experiment: PathBuf,
    /// The search goes to DIR/<experiment name>/search/.
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub out: PathBuf,
    /// Threads for the runs; default: all cores. The result is the same for any N.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub jobs: Option<u32>,
    /// Override a key of the base run configuration, e.g. `--set sim.duration=5`. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No progress output on stderr (errors are still shown).
    #[arg(long, short)]
    pub quiet: bool,
}

/// `neurointerface simulate CONFIG.yaml`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Run configuration (YAML).
    pub config: PathBuf,
    /// Print one JSON object (status, diverged_at and the docs/model.md §12 metrics) instead of a table.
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

/// `neurointerface plan EXPERIMENT.yaml [--set KEY=VALUE]...`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Experiment file (YAML).
    pub experiment: PathBuf,
    /// Override a key of the base run configuration, e.g. `--set sim.duration=5`
    /// (the value is YAML, typed by the schema). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `neurointerface run EXPERIMENT.yaml [--out DIR] [--jobs N] [--force] [--set KEY=VALUE]... [--quiet]`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Experiment file (YAML).
    pub experiment: PathBuf,
    /// Results go to DIR/<experiment name>/.
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub out: PathBuf,
    /// Threads for planning, training, runs and tables; default: all cores.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub jobs: Option<u32>,
    /// Rerun every run, even those already stored in DIR.
    #[arg(long)]
    pub force: bool,
    /// Override a key of the base run configuration, e.g. `--set sim.duration=5`
    /// (the value is YAML, typed by the schema). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No progress output on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    /// Run only the K-th of N cost-balanced parts (K from 1 to N); writes no runs.parquet (see `merge`).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<neurointerface::runner::ShardSpec>,
    /// Only train (or load) the networks the experiment needs into the cache, then stop.
    #[arg(long, conflicts_with = "shard")]
    pub networks_only: bool,
}
