//! Regression check of an experiment's results against a baseline
//! `runs.parquet`: the same runs (by run id), the same statuses, and every
//! SPEC §12 metric within a tolerance. Made for a nightly job.

use std::fmt;
use std::path::Path;

use polars::prelude::*;

use super::parquet::read_parquet;
use super::report::run_summaries;
use crate::metrics::Metrics;

/// How close a metric must stay: |current − baseline| ≤ atol + rtol·|baseline|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance, ≥ 0.
    pub rtol: f64,
    /// Absolute tolerance, ≥ 0.
    pub atol: f64,
}

/// One difference between the results and the baseline.
#[derive(Debug, Clone, PartialEq)]
pub enum Difference {
    /// A baseline run is not in the results (its configuration or the model version changed).
    Missing {
        /// Run id.
        run_id: String,
    },
    /// The run ended differently.
    Status {
        /// Run id.
        run_id: String,
        /// Baseline status.
        baseline: String,
        /// Current status.
        current: String,
    },
    /// A metric moved beyond the tolerance (or appeared, or vanished).
    Metric {
        /// Run id.
        run_id: String,
        /// SPEC §12 name.
        metric: String,
        /// Baseline value.
        baseline: Option<f64>,
        /// Current value.
        current: Option<f64>,
    },
}

impl fmt::Display for Difference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let show = |v: &Option<f64>| v.map_or_else(|| "null".to_string(), |v| format!("{v:e}"));
        match self {
            Self::Missing { run_id } => write!(f, "{run_id}: in the baseline, not in the results"),
            Self::Status {
                run_id,
                baseline,
                current,
            } => {
                write!(f, "{run_id}: status {baseline} -> {current}")
            }
            Self::Metric {
                run_id,
                metric,
                baseline,
                current,
            } => {
                write!(
                    f,
                    "{run_id}: {metric} {} -> {}",
                    show(baseline),
                    show(current)
                )
            }
        }
    }
}

fn close(a: f64, b: f64, tol: Tolerance) -> bool {
    (a - b).abs() <= tol.atol + tol.rtol * b.abs() || (a.is_nan() && b.is_nan())
}

/// Every difference of `current` from `baseline` (both `runs.parquet` tables).
/// Runs only in `current` are not differences: an experiment may grow.
pub fn compare_tables(
    current: &DataFrame,
    baseline: &DataFrame,
    tol: Tolerance,
) -> PolarsResult<Vec<Difference>> {
    let current = run_summaries(current)?;
    let mut differences = Vec::new();
    for base in run_summaries(baseline)? {
        let Some(now) = current.iter().find(|r| r.run_id == base.run_id) else {
            differences.push(Difference::Missing {
                run_id: base.run_id,
            });
            continue;
        };
        if now.status != base.status {
            differences.push(Difference::Status {
                run_id: base.run_id.clone(),
                baseline: base.status.clone(),
                current: now.status.clone(),
            });
        }
        for name in Metrics::NAMES {
            let (was, is) = (base.metric(name), now.metric(name));
            let same = match (was, is) {
                (None, None) => true,
                (Some(b), Some(n)) => close(n, b, tol),
                _ => false,
            };
            if !same {
                differences.push(Difference::Metric {
                    run_id: base.run_id.clone(),
                    metric: name.to_string(),
                    baseline: was,
                    current: is,
                });
            }
        }
    }
    Ok(differences)
}

/// Read a `runs.parquet`, given it or the directory holding it.
pub fn read_runs_table(path: &Path) -> PolarsResult<DataFrame> {
    if path.is_dir() {
        read_parquet(&path.join("runs.parquet"))
    } else {
        read_parquet(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(ids: &[&str], status: &[&str], rms: &[Option<f64>]) -> DataFrame {
        let mut columns = vec![
            Column::new(
                "run_id".into(),
                ids.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            ),
            Column::new(
                "status".into(),
                status.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            ),
            Column::new("rms_position_error".into(), rms.to_vec()),
        ];
        columns.push(Column::new(
            "max_abs_torque".into(),
            vec![Some(1.0); ids.len()],
        ));
        DataFrame::new(ids.len(), columns).unwrap()
    }

    const TOL: Tolerance = Tolerance {
        rtol: 1e-6,
        atol: 0.0,
    };

    #[test]
    fn identical_tables_have_no_difference_and_extra_runs_are_fine() {
        let base = table(&["a", "b"], &["ok", "diverged"], &[Some(0.1), None]);
        let now = table(
            &["c", "b", "a"],
            &["ok", "diverged", "ok"],
            &[Some(9.0), None, Some(0.1)],
        );
        assert_eq!(compare_tables(&now, &base, TOL).unwrap(), vec![]);
    }

    #[test]
    fn every_kind_of_difference_is_reported() {
        let base = table(
            &["a", "b", "c", "d"],
            &["ok", "ok", "ok", "ok"],
            &[Some(0.1), Some(0.2), Some(0.3), Some(0.4)],
        );
        let now = table(
            &["a", "b", "c"],
            &["ok", "diverged", "ok"],
            &[Some(0.1 * (1.0 + 1e-7)), None, Some(0.31)],
        );
        let d = compare_tables(&now, &base, TOL).unwrap();
        assert_eq!(
            d,
            vec![
                Difference::Status {
                    run_id: "b".into(),
                    baseline: "ok".into(),
                    current: "diverged".into()
                },
                Difference::Metric {
                    run_id: "b".into(),
                    metric: "rms_position_error".into(),
                    baseline: Some(0.2),
                    current: None
                },
                Difference::Metric {
                    run_id: "c".into(),
                    metric: "rms_position_error".into(),
                    baseline: Some(0.3),
                    current: Some(0.31)
                },
                Difference::Missing { run_id: "d".into() },
            ]
        );
        assert_eq!(d[2].to_string(), "c: rms_position_error 3e-1 -> 3.1e-1");
    }
}
