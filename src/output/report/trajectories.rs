//! The trajectory part of a report: reading the recorded per-step series
//! (`trajectories/<run_id>.parquet`) and the plots drawn from them (paths
//! against the reference, position error over time).

use std::path::Path;

use super::{ExperimentResults, ReportError, read_error};
use crate::output::parquet::read_parquet;
use crate::output::plot::{LinePlot, Series, decimate};

/// At most this many runs are drawn in one plot (one palette colour each).
const MAX_PLOTTED_RUNS: usize = 8;

/// Points kept per plotted line.
const MAX_POINTS: usize = 1500;

/// Per-step series of one run read from its trajectory part file.
pub(super) struct RunTrajectory {
    label: String,
    t: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    x_ref: Vec<f64>,
    y_ref: Vec<f64>,
    p: Vec<f64>,
}

fn read_trajectory(path: &Path, label: String) -> Result<RunTrajectory, ReportError> {
    let frame = read_parquet(path).map_err(read_error(path))?;
    let get = |name: &str| -> Result<Vec<f64>, ReportError> {
        let c = frame.column(name).map_err(read_error(path))?;
        let c = c.f64().map_err(read_error(path))?;
        Ok(c.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    };
    let (e_x, e_y) = (get("e_x")?, get("e_y")?);
    Ok(RunTrajectory {
        label,
        t: get("t")?,
        x: get("x")?,
        y: get("y")?,
        x_ref: get("x_ref")?,
        y_ref: get("y_ref")?,
        p: e_x.iter().zip(&e_y).map(|(a, b)| a.hypot(*b)).collect(),
    })
}

fn zip_points(a: &[f64], b: &[f64]) -> Vec<(f64, f64)> {
    decimate(
        &a.iter().copied().zip(b.iter().copied()).collect::<Vec<_>>(),
        MAX_POINTS,
    )
}

/// The trajectories of the first [`MAX_PLOTTED_RUNS`] runs that have a
/// part file, and how many runs have one.
pub(super) fn read_trajectories(
    results_dir: &Path,
    results: &ExperimentResults,
) -> Result<(Vec<RunTrajectory>, usize), ReportError> {
    let mut trajectories = Vec::new();
    let mut recorded = 0;
    for run in &results.runs {
        let path = results_dir
            .join("trajectories")
            .join(format!("{}.parquet", run.run_id));
        if path.is_file() {
            recorded += 1;
            if trajectories.len() < MAX_PLOTTED_RUNS {
                trajectories.push(read_trajectory(&path, run.label())?);
            }
        }
    }
    Ok((trajectories, recorded))
}

/// The plots of the report (none without trajectories): the paths against
/// the reference, and the position error over time; each with its file
/// name and heading.
pub(super) fn plots(
    name: &str,
    trajectories: &[RunTrajectory],
) -> Vec<(LinePlot, &'static str, &'static str)> {
    let Some(first) = trajectories.first() else {
        return Vec::new();
    };
    let mut series = vec![Series {
        is_reference: true,
        ..Series::line("reference", zip_points(&first.x_ref, &first.y_ref))
    }];
    series.extend(
        trajectories
            .iter()
            .map(|t| Series::line(t.label.clone(), zip_points(&t.x, &t.y))),
    );
    let paths = LinePlot {
        title: format!("{name}: paths of the centre of mass"),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        series,
        equal_aspect: true,
        ..LinePlot::default()
    };
    let errors = LinePlot {
        title: format!("{name}: position error"),
        x_label: "t [s]".into(),
        y_label: "position error [m]".into(),
        series: trajectories
            .iter()
            .map(|t| Series::line(t.label.clone(), zip_points(&t.t, &t.p)))
            .collect(),
        ..LinePlot::default()
    };
    vec![
        (paths, "paths.svg", "Paths"),
        (errors, "position_error.svg", "Position error over time"),
    ]
}

/// What the report says about its plots, given how many runs recorded a trajectory.
pub(super) fn plot_note(recorded: usize) -> Option<String> {
    if recorded > MAX_PLOTTED_RUNS {
        Some(format!(
            "The plots show the first {MAX_PLOTTED_RUNS} of {recorded} runs with a recorded trajectory."
        ))
    } else if recorded == 0 {
        Some("No trajectories were recorded (`record: {trajectories: true}` in the experiment), so there are no plots.".into())
    } else {
        None
    }
}
