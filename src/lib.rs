//! neurointerface: a declarative experiment-batch runner for a nonholonomic
//! two-wheeled robot driven by a neural-network feedforward (the
//! "neurointerface", built on a virtual master–slave model), a PD feedback
//! compensator and an adaptive fuzzy compensator.
//!
//! Data flows one way: YAML → [`config`] → [`sim`] → [`metrics`] /
//! [`trajectory`] for one run; an experiment file → [`experiment`] (a
//! [`Plan`](experiment::Plan) of distinct runs) → [`runner`] (the runs, in
//! parallel, stored as they finish) → [`output`] (the `runs.parquet` table
//! read back, a markdown report, a comparison with a baseline); a search of
//! the settings (`tune`) is [`tuning`], on the ask/tell methods of
//! [`search`] (which know nothing of runs), above the runner and the
//! output. No module imports one above it in that chain. The results directory's format (its
//! paths, records and checksums) is [`results`]', below both.
//!
//! Equation numbers (Eq. N) cite the source paper; `docs/model.md §N` cites the
//! project's mathematical contract.
//!
//! # Example: an experiment, from plan to results
//!
//! Plan a two-run grid from YAML text, run it into a directory, and read
//! its results back. The library prints nothing: progress goes to a
//! [`RunObserver`](runner::RunObserver), here `()`, which ignores it.
//!
//! ```
//! use neurointerface::prelude::*;
//!
//! let plan = Plan::from_text(
//!     "name: tiny
//! base:
//!   sim: {duration: 0.5}
//!   controller: {feedforward: model, pd: {}}
//! grid:
//!   robot.mass: [10, 12]
//! ",
//!     "tiny.yaml", // names the text in error messages
//!     "tiny",      // the name when the text gives none
//!     &[],         // `--set KEY=VALUE` overrides
//! )?;
//! assert_eq!(plan.runs.len(), 2);
//!
//! let out = std::env::temp_dir().join(format!("neurointerface-doc-{}", std::process::id()));
//! let batch = run_plan(&plan, &out, &RunOptions::default(), &())?;
//! assert_eq!((batch.ok, batch.failed.len()), (2, 0));
//! assert_eq!(batch.dir, out.join("tiny"));
//!
//! // `runs.parquet`, one row per run in plan order.
//! let results = ExperimentResults::load(&batch.dir)?;
//! assert_eq!(results.runs.len(), 2);
//! for run in &results.runs {
//!     assert_eq!(run.status, "ok");
//!     let rms = run.metric("rms_position_error").expect("an ok run has metrics");
//!     assert!(rms.is_finite() && rms >= 0.0);
//! }
//! assert_eq!(results.runs[1].axes, [("robot.mass".into(), "12.00".to_string())]);
//!
//! // A markdown report of them (no plots: no trajectories were recorded).
//! let report = write_report(&batch.dir, &out.join("report"))?;
//! assert!(std::fs::read_to_string(report)?.contains("2 runs: 2 ok"));
//! std::fs::remove_dir_all(&out)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub(crate) mod atomic;
pub mod cluster;
pub mod config;
pub mod control;
pub mod experiment;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod internals;
pub(crate) mod lanes;
pub(crate) mod math;
pub mod metrics;
pub mod output;
pub mod prelude;
pub(crate) mod reference;
pub mod results;
pub(crate) mod robot;
pub mod runner;
pub mod search;
pub mod sim;
pub mod stats;
pub mod trajectory;
pub mod tuning;

/// Bumped whenever the simulation's numbers change for the same
/// configuration, so that cached run results are not reused across it.
/// 2: the portable elementary functions of `math` replace the platform
/// libm in the per-step path (a few ulp; lane batches give the same bits).
pub const MODEL_VERSION: u32 = 2;
