//! `neurointerface simulate CONFIG.yaml [--json] [--trajectory FILE.parquet]`.

use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use neurointerface::config::RunConfig;
use neurointerface::metrics::Metrics;
use neurointerface::output::parquet::{trajectory_frame, write_parquet};
use neurointerface::sim::{RunOutcome, simulate};
use neurointerface::trajectory::StepRow;

use crate::cli::SimulateArgs;

/// Unit of each metric, for the table.
fn unit(name: &str) -> &'static str {
    match name {
        "rms_heading_error" => "rad",
        "iae_position" => "m s",
        "control_effort" => "N^2 m^2 s",
        "max_abs_torque" | "nn_train_rmse" | "nn_validation_rmse" => "N m",
        _ => "m",
    }
}

/// The JSON object of the `--json` output.
pub fn outcome_json(outcome: &RunOutcome) -> serde_json::Value {
    let mut object = serde_json::Map::new();
    object.insert("status".into(), outcome.status.as_str().into());
    object.insert("diverged_at".into(), outcome.diverged_at.into());
    for (name, value) in Metrics::NAMES.iter().zip(outcome.metrics.values()) {
        object.insert((*name).into(), value.into());
    }
    serde_json::Value::Object(object)
}

fn print_table(config_name: &str, outcome: &RunOutcome, seconds: f64) {
    println!("{config_name}: {}", outcome.status.as_str());
    match outcome.diverged_at {
        Some(t) => println!("  diverged at t = {t} s after {} steps", outcome.steps),
        None => println!("  {} steps in {:.3} s", outcome.steps, seconds),
    }
    println!();
    println!("  {:<34} {:>14}  unit", "metric", "value");
    for (name, value) in Metrics::NAMES.iter().zip(outcome.metrics.values()) {
        let shown = value.map_or_else(|| "-".to_string(), |v| format!("{v:.6e}"));
        println!("  {name:<34} {shown:>14}  {}", unit(name));
    }
}

/// Run the command.
pub fn run(args: &SimulateArgs) -> anyhow::Result<ExitCode> {
    let config = RunConfig::load(&args.config)?;
    let mut rows: Vec<StepRow> = Vec::new();
    let started = Instant::now();
    let outcome = if args.trajectory.is_some() {
        simulate(&config, None, &mut rows)
    } else {
        simulate(&config, None, &mut ())
    }
    .with_context(|| format!("cannot run {}", args.config.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some(path) = &args.trajectory {
        let mut frame = trajectory_frame(&rows).context("cannot build the trajectory table")?;
        write_parquet(&mut frame, path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if args.json {
        println!("{}", outcome_json(&outcome));
    } else {
        print_table(&args.config.display().to_string(), &outcome, seconds);
        if let Some(path) = &args.trajectory {
            println!("\n  trajectory: {} ({} rows)", path.display(), rows.len());
        }
    }
    Ok(ExitCode::SUCCESS)
}
