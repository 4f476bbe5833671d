//! `neurointerface simulate CONFIG.yaml [--json] [--trajectory FILE.parquet] [--cache DIR]`.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use neurointerface::config::{FeedforwardKind, RunConfig};
use neurointerface::control::InverseModel;
use neurointerface::control::nn::{LoadedNetwork, load_or_train};
use neurointerface::metrics::Metrics;
use neurointerface::output::parquet::{trajectory_frame, write_parquet};
use neurointerface::sim::{RunOutcome, simulate};
use neurointerface::trajectory::StepRow;

use super::CommandError;
use crate::cli::SimulateArgs;

/// The JSON object of the `--json` output.
pub fn outcome_json(outcome: &RunOutcome) -> serde_json::Value {
    let mut object = serde_json::Map::new();
    object.insert("status".into(), outcome.status.as_str().into());
    object.insert("diverged_at".into(), outcome.diverged_at.into());
    for metric in &Metrics::TABLE {
        object.insert(metric.name.into(), (metric.get)(&outcome.metrics).into());
    }
    serde_json::Value::Object(object)
}

/// One line saying where the network came from (docs/model.md §7, issue 3).
fn network_line(loaded: &LoadedNetwork) -> String {
    let distrusted = match &loaded.distrusted {
        Some(why) => format!("cache file not trusted: {why}; "),
        None => String::new(),
    };
    if loaded.trained {
        format!(
            "network: {distrusted}trained in {:.2} s ({} epochs), cached as {}",
            loaded.seconds,
            loaded.network.epochs_run(),
            loaded.file.display()
        )
    } else {
        format!(
            "network: loaded from cache {} in {:.3} s",
            loaded.file.display(),
            loaded.seconds
        )
    }
}

fn print_table(
    config_name: &str,
    outcome: &RunOutcome,
    seconds: f64,
    network: Option<&str>,
) -> anyhow::Result<()> {
    outln!("{config_name}: {}", outcome.status.as_str());
    if let Some(line) = network {
        outln!("  {line}");
    }
    match outcome.diverged_at {
        Some(t) => outln!("  diverged at t = {t} s after {} steps", outcome.steps),
        None => outln!("  {} steps in {:.3} s", outcome.steps, seconds),
    }
    outln!();
    outln!("  {:<34} {:>14}  unit", "metric", "value");
    for metric in &Metrics::TABLE {
        let shown =
            (metric.get)(&outcome.metrics).map_or_else(|| "-".to_string(), |v| format!("{v:.6e}"));
        outln!("  {:<34} {shown:>14}  {}", metric.name, metric.unit);
    }
    Ok(())
}

/// Run the command.
pub fn run(args: &SimulateArgs) -> Result<ExitCode, CommandError> {
    let config = RunConfig::load(&args.config)?;
    if let Some(path) = &args.trajectory {
        super::paths::output_file("--trajectory", path)?;
    }
    super::paths::output_dir("--cache", &args.cache)?;
    // The neural feedforward needs its network first: trained once, then
    // read from `<cache>/nn/<key>.json` (docs/model.md §7).
    let (network, network_note) = if config.controller.feedforward == FeedforwardKind::Nn {
        let loaded = load_or_train(&config, &args.cache).with_context(|| {
            format!(
                "cannot obtain the neural network for {}",
                args.config.display()
            )
        })?;
        let note = network_line(&loaded);
        let model: Arc<dyn InverseModel> = loaded.network;
        (Some(model), Some(note))
    } else {
        (None, None)
    };
    let mut rows: Vec<StepRow> = Vec::new();
    let started = Instant::now();
    let outcome = if args.trajectory.is_some() {
        simulate(&config, network, &mut rows)
    } else {
        simulate(&config, network, &mut ())
    }
    .with_context(|| format!("cannot run {}", args.config.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some(path) = &args.trajectory {
        let mut frame = trajectory_frame(&rows).context("cannot build the trajectory table")?;
        write_parquet(&mut frame, path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if args.json {
        // stdout stays one JSON object; the note goes to stderr.
        if let Some(note) = &network_note {
            errln!("{note}");
        }
        outln!("{}", outcome_json(&outcome));
    } else {
        print_table(
            &args.config.display().to_string(),
            &outcome,
            seconds,
            network_note.as_deref(),
        )?;
        if let Some(path) = &args.trajectory {
            outln!("\n  trajectory: {} ({} rows)", path.display(), rows.len());
        }
    }
    Ok(ExitCode::SUCCESS)
}
