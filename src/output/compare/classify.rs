//! Each run and metric of the results, against the baseline, in one class.
//!
//! Non-finite values compare by identity: +∞ equals +∞ and −∞ equals −∞,
//! nothing else; NaN equals nothing, itself included (a NaN metric is a
//! broken run, never "unchanged"). A tolerance never applies to them, so a
//! baseline of ∞ cannot absorb every current value, and any other pairing
//! with a non-finite value is a regression whatever the direction (only an
//! `info` rule shows it as changed).

use super::RunsTable;
use super::STATUSES;
use super::rules::{Gate, QUANTITIES, Rule, RuleSet};
use crate::metrics::Direction;
use crate::output::report::RunSummary;

/// What a difference means, worst first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    /// Worse beyond its rule (or a status ok → diverged → failed).
    Regression,
    /// In the baseline only (a run, or a metric that became null).
    Missing,
    /// Better beyond its rule (or a status failed → diverged → ok).
    Improvement,
    /// Moved beyond the tolerance of an `info` rule: shown, never fails.
    Changed,
    /// In the results only (a run, or a metric that was null).
    New,
    /// Within its rule.
    Unchanged,
}

impl Class {
    /// The name used in every format.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Regression => "regression",
            Self::Missing => "missing",
            Self::Improvement => "improvement",
            Self::Changed => "changed",
            Self::New => "new",
            Self::Unchanged => "unchanged",
        }
    }
}

/// What a finding is about.
#[derive(Debug, Clone, PartialEq)]
pub enum Subject {
    /// The whole run (missing or new).
    Run,
    /// The run's status.
    Status {
        /// Baseline status.
        baseline: String,
        /// Current status.
        current: String,
    },
    /// One metric (or `diverged_at`).
    Metric {
        /// A name of [`QUANTITIES`].
        name: &'static str,
        /// Baseline value (null: `None`).
        baseline: Option<f64>,
        /// Current value.
        current: Option<f64>,
        /// The rule it was judged by.
        rule: Rule,
    },
}

/// One difference that is not [`Class::Unchanged`].
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Run id.
    pub run_id: String,
    /// The run's axis values (from the results where it is there).
    pub axes: Vec<(String, String)>,
    /// What it means.
    pub class: Class,
    /// What moved.
    pub subject: Subject,
}

/// Both tables' model versions, when recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Versions {
    /// The baseline's.
    pub baseline: Option<u32>,
    /// The results'.
    pub current: Option<u32>,
}

impl Versions {
    /// Both known and different: every run id changed, the baseline is stale.
    pub fn stale(&self) -> Option<(u32, u32)> {
        match (self.baseline, self.current) {
            (Some(b), Some(c)) if b != c => Some((b, c)),
            _ => None,
        }
    }
}

/// The outcome of a comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineComparison {
    /// Every finding, baseline runs in baseline order, then new runs.
    pub findings: Vec<Finding>,
    /// Runs in the baseline.
    pub baseline_runs: usize,
    /// Baseline runs present in the results without any finding.
    pub unchanged_runs: usize,
    /// Model versions of both tables.
    pub versions: Versions,
    /// Results runs that failed (their ids), whatever the baseline says.
    pub failed_runs: Vec<String>,
}

/// Run-level counts (a run counts once, under its worst finding).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunCounts {
    /// Baseline runs present with no finding.
    pub unchanged: usize,
    /// Runs with a regression.
    pub regressed: usize,
    /// Runs missing from the results, or with a metric missing.
    pub missing: usize,
    /// Runs that improved (and did not regress).
    pub improved: usize,
    /// Runs whose only moves are `info` metrics or new metrics.
    pub changed: usize,
    /// Runs only in the results.
    pub new: usize,
}

impl BaselineComparison {
    /// Worst class of each run with findings, in order of first finding.
    pub fn run_classes(&self) -> Vec<(&str, Class)> {
        let mut out: Vec<(&str, Class)> = Vec::new();
        for f in &self.findings {
            match out.iter_mut().find(|(id, _)| *id == f.run_id) {
                Some((_, class)) => *class = (*class).min(f.class),
                None => out.push((&f.run_id, f.class)),
            }
        }
        out
    }

    /// How many runs fall in each class.
    pub fn counts(&self) -> RunCounts {
        let mut c = RunCounts {
            unchanged: self.unchanged_runs,
            ..RunCounts::default()
        };
        for (id, class) in self.run_classes() {
            let new_run = self
                .findings
                .iter()
                .any(|f| f.run_id == id && f.subject == Subject::Run && f.class == Class::New);
            match class {
                _ if new_run => c.new += 1,
                Class::Regression => c.regressed += 1,
                Class::Missing => c.missing += 1,
                Class::Improvement => c.improved += 1,
                Class::Changed | Class::New | Class::Unchanged => c.changed += 1,
            }
        }
        c
    }

    /// Does the gate fail? A regression, a stale baseline, or (unless
    /// `allow_missing`) a missing run or metric.
    pub fn fails(&self, allow_missing: bool) -> bool {
        self.versions.stale().is_some()
            || self.findings.iter().any(|f| {
                f.class == Class::Regression || (f.class == Class::Missing && !allow_missing)
            })
    }
}

fn rank(status: &str) -> usize {
    STATUSES
        .iter()
        .position(|s| *s == status)
        .unwrap_or(STATUSES.len())
}

/// ok → diverged → failed is a regression, the other way an improvement.
pub fn classify_status(baseline: &str, current: &str) -> Class {
    match rank(current).cmp(&rank(baseline)) {
        std::cmp::Ordering::Greater => Class::Regression,
        std::cmp::Ordering::Less => Class::Improvement,
        std::cmp::Ordering::Equal => Class::Unchanged,
    }
}

/// One value against its baseline. `strict`: a metric that appears is a
/// regression too (any change fails).
pub fn classify_value(
    baseline: Option<f64>,
    current: Option<f64>,
    rule: &Rule,
    strict: bool,
) -> Class {
    let (b, n) = match (baseline, current) {
        (None, None) => return Class::Unchanged,
        (Some(_), None) => return Class::Missing,
        (None, Some(_)) if strict => return Class::Regression,
        (None, Some(_)) => return Class::New,
        (Some(b), Some(n)) => (b, n),
    };
    let moved = if b.is_finite() && n.is_finite() {
        (n - b).abs() > rule.atol + rule.rtol * b.abs()
    } else {
        // Identity: same infinity, or nothing (NaN != NaN).
        b != n
    };
    if !moved {
        return Class::Unchanged;
    }
    // A move from or to a non-finite value is no measurement of better or
    // worse: it fails under every direction but `info`, so that a
    // degenerate baseline (∞, NaN) can never let the gate pass.
    let comparable = b.is_finite() && n.is_finite();
    match rule.gate {
        Gate::Info => Class::Changed,
        Gate::Either => Class::Regression,
        Gate::Better(Direction::LowerIsBetter) if comparable && n < b => Class::Improvement,
        Gate::Better(Direction::HigherIsBetter) if comparable && n > b => Class::Improvement,
        Gate::Better(_) => Class::Regression,
    }
}

fn quantity(run: &RunSummary, name: &str) -> Option<f64> {
    if name == "diverged_at" {
        run.diverged_at
    } else {
        run.metric(name)
    }
}

/// Compare every baseline run with the result of the same id. When the
/// model versions differ every id differs, and no run is compared.
pub fn compare(
    current: &RunsTable,
    baseline: &RunsTable,
    rules: &RuleSet,
    strict: bool,
) -> BaselineComparison {
    let versions = Versions {
        baseline: baseline.model_version,
        current: current.model_version,
    };
    let failed_runs = current
        .runs
        .iter()
        .filter(|r| r.status == "failed")
        .map(|r| r.run_id.clone())
        .collect();
    let mut out = BaselineComparison {
        findings: Vec::new(),
        baseline_runs: baseline.runs.len(),
        unchanged_runs: 0,
        versions,
        failed_runs,
    };
    if versions.stale().is_some() {
        return out;
    }
    for base in &baseline.runs {
        let Some(now) = current.runs.iter().find(|r| r.run_id == base.run_id) else {
            out.findings.push(Finding {
                run_id: base.run_id.clone(),
                axes: owned_axes(&base.axes),
                class: Class::Missing,
                subject: Subject::Run,
            });
            continue;
        };
        let before = out.findings.len();
        let finding = |class, subject| Finding {
            run_id: base.run_id.clone(),
            axes: owned_axes(&now.axes),
            class,
            subject,
        };
        let status = classify_status(&base.status, &now.status);
        if status != Class::Unchanged {
            // The metrics of a run that ended differently are not comparable
            // (a diverged run has none); the status says it all.
            out.findings.push(finding(
                status,
                Subject::Status {
                    baseline: base.status.clone(),
                    current: now.status.clone(),
                },
            ));
        } else {
            for name in QUANTITIES {
                let rule = rules.get(name);
                let (b, n) = (quantity(base, name), quantity(now, name));
                let class = classify_value(b, n, &rule, strict);
                if class != Class::Unchanged {
                    out.findings.push(finding(
                        class,
                        Subject::Metric {
                            name,
                            baseline: b,
                            current: n,
                            rule,
                        },
                    ));
                }
            }
        }
        if out.findings.len() == before {
            out.unchanged_runs += 1;
        }
    }
    for now in &current.runs {
        if !baseline.runs.iter().any(|b| b.run_id == now.run_id) {
            // A new run is fine, unless it failed: a failure never is.
            let (class, subject) = if now.status == "failed" {
                (
                    Class::Regression,
                    Subject::Status {
                        baseline: "absent".into(),
                        current: now.status.clone(),
                    },
                )
            } else {
                (Class::New, Subject::Run)
            };
            out.findings.push(Finding {
                run_id: now.run_id.clone(),
                axes: owned_axes(&now.axes),
                class,
                subject,
            });
        }
    }
    out
}

/// A run's axes with names of their own, for a finding.
fn owned_axes(axes: &[(std::sync::Arc<str>, String)]) -> Vec<(String, String)> {
    axes.iter()
        .map(|(n, v)| (n.to_string(), v.clone()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    const LOWER: Rule = Rule {
        gate: Gate::LOWER,
        rtol: 0.01,
        atol: 0.001,
    };

    fn with(gate: Gate) -> Rule {
        Rule { gate, ..LOWER }
    }

    #[test]
    fn tolerance_is_atol_plus_rtol_of_the_baseline() {
        // base 1: tolerance 0.001 + 0.01 = 0.011.
        assert_eq!(
            classify_value(Some(1.0), Some(1.0105), &LOWER, false),
            Class::Unchanged
        );
        assert_eq!(
            classify_value(Some(1.0), Some(1.0115), &LOWER, false),
            Class::Regression
        );
        assert_eq!(
            classify_value(Some(1.0), Some(0.9885), &LOWER, false),
            Class::Improvement
        );
        assert_eq!(
            classify_value(Some(1.0), Some(0.9895), &LOWER, false),
            Class::Unchanged
        );
        // base 0: only atol.
        assert_eq!(
            classify_value(Some(0.0), Some(0.0009), &LOWER, false),
            Class::Unchanged
        );
        assert_eq!(
            classify_value(Some(0.0), Some(0.0011), &LOWER, false),
            Class::Regression
        );
        // The tolerance scales with |base|, not with the current value.
        assert_eq!(
            classify_value(Some(-1.0), Some(-1.0115), &LOWER, false),
            Class::Improvement
        );
    }

    #[test]
    fn each_direction_judges_a_move() {
        let up = (Some(1.0), Some(2.0));
        let down = (Some(2.0), Some(1.0));
        let cases = [
            (Gate::LOWER, Class::Regression, Class::Improvement),
            (Gate::HIGHER, Class::Improvement, Class::Regression),
            (Gate::Either, Class::Regression, Class::Regression),
            (Gate::Info, Class::Changed, Class::Changed),
        ];
        for (d, on_up, on_down) in cases {
            assert_eq!(
                classify_value(up.0, up.1, &with(d), false),
                on_up,
                "{d:?} up"
            );
            assert_eq!(
                classify_value(down.0, down.1, &with(d), false),
                on_down,
                "{d:?} down"
            );
        }
    }

    #[test]
    fn null_values_are_new_missing_or_unchanged() {
        assert_eq!(classify_value(None, None, &LOWER, false), Class::Unchanged);
        assert_eq!(
            classify_value(Some(1.0), None, &LOWER, false),
            Class::Missing
        );
        assert_eq!(classify_value(None, Some(1.0), &LOWER, false), Class::New);
        assert_eq!(
            classify_value(None, Some(1.0), &LOWER, true),
            Class::Regression
        );
    }

    #[test]
    fn infinity_matches_only_the_same_infinity() {
        let inf = f64::INFINITY;
        // A huge tolerance does not let inf absorb a finite value.
        let loose = Rule {
            gate: Gate::Either,
            rtol: 1e300,
            atol: 1e300,
        };
        assert_eq!(
            classify_value(Some(inf), Some(inf), &loose, false),
            Class::Unchanged
        );
        assert_eq!(
            classify_value(Some(-inf), Some(-inf), &loose, false),
            Class::Unchanged
        );
        assert_eq!(
            classify_value(Some(inf), Some(1.0), &loose, false),
            Class::Regression
        );
        assert_eq!(
            classify_value(Some(inf), Some(-inf), &loose, false),
            Class::Regression
        );
        assert_eq!(
            classify_value(Some(1.0), Some(inf), &loose, false),
            Class::Regression
        );
        // Whatever the direction: a non-finite value on one side only is a
        // regression, even when the order would call it better.
        for d in [Gate::LOWER, Gate::HIGHER] {
            for (b, n) in [
                (inf, 1.0),
                (1.0, inf),
                (-inf, 1.0),
                (1.0, -inf),
                (inf, -inf),
            ] {
                assert_eq!(
                    classify_value(Some(b), Some(n), &with(d), false),
                    Class::Regression,
                    "{d:?} {b} {n}"
                );
            }
        }
        assert_eq!(
            classify_value(Some(inf), Some(1.0), &with(Gate::Info), false),
            Class::Changed
        );
    }

    #[test]
    fn nan_matches_nothing_and_is_never_an_improvement() {
        let nan = f64::NAN;
        for d in [Gate::LOWER, Gate::HIGHER, Gate::Either] {
            for (b, n) in [(nan, nan), (nan, 1.0), (1.0, nan), (f64::INFINITY, nan)] {
                assert_eq!(
                    classify_value(Some(b), Some(n), &with(d), false),
                    Class::Regression,
                    "{d:?} {b} {n}"
                );
            }
        }
        assert_eq!(
            classify_value(Some(nan), Some(nan), &with(Gate::Info), false),
            Class::Changed
        );
    }

    #[test]
    fn statuses_are_ordered_ok_diverged_failed() {
        assert_eq!(classify_status("ok", "diverged"), Class::Regression);
        assert_eq!(classify_status("ok", "failed"), Class::Regression);
        assert_eq!(classify_status("diverged", "failed"), Class::Regression);
        assert_eq!(classify_status("diverged", "ok"), Class::Improvement);
        assert_eq!(classify_status("failed", "diverged"), Class::Improvement);
        assert_eq!(classify_status("ok", "ok"), Class::Unchanged);
    }

    fn run(id: &str, status: &str, rms: Option<f64>, effort: Option<f64>) -> RunSummary {
        RunSummary {
            run_id: id.into(),
            axes: vec![("variant".into(), format!("v-{id}"))],
            status: status.into(),
            error: None,
            diverged_at: (status == "diverged").then_some(3.0),
            metrics: crate::metrics::Metrics::NAMES.map(|n| match n {
                "rms_position_error" => rms,
                "control_effort" => effort,
                _ => None,
            }),
        }
    }

    fn table(runs: Vec<RunSummary>, version: Option<u32>) -> RunsTable {
        RunsTable {
            path: PathBuf::from("t.parquet"),
            runs,
            model_version: version,
        }
    }

    #[test]
    fn runs_are_matched_by_id_and_counted_once() {
        let base = table(
            vec![
                run("a", "ok", Some(1.0), Some(5.0)),
                run("b", "ok", Some(1.0), Some(5.0)),
                run("c", "ok", Some(1.0), Some(5.0)),
                run("d", "ok", Some(1.0), Some(5.0)),
                run("e", "ok", Some(1.0), Some(5.0)),
                run("f", "diverged", None, None),
            ],
            Some(1),
        );
        let now = table(
            vec![
                run("g", "ok", Some(1.0), Some(5.0)),
                run("f", "diverged", None, None),
                run("e", "ok", None, Some(5.0)),
                run("d", "diverged", None, None),
                run("c", "ok", Some(0.5), Some(9.0)),
                run("b", "ok", Some(2.0), Some(5.0)),
            ],
            Some(1),
        );
        let c = compare(&now, &base, &RuleSet::default(), false);
        let classes: Vec<_> = c
            .findings
            .iter()
            .map(|f| (f.run_id.as_str(), f.class))
            .collect();
        assert_eq!(
            classes,
            [
                ("a", Class::Missing),
                ("b", Class::Regression),
                ("c", Class::Improvement),
                ("c", Class::Changed),
                ("d", Class::Regression),
                ("e", Class::Missing),
                ("g", Class::New),
            ]
        );
        assert_eq!(
            c.findings[0].axes,
            [("variant".to_string(), "v-a".to_string())]
        );
        assert_eq!(
            c.counts(),
            RunCounts {
                unchanged: 1,
                regressed: 2,
                missing: 2,
                improved: 1,
                changed: 0,
                new: 1
            }
        );
        assert!(c.fails(false));
        assert!(c.fails(true), "b and d regressed");
        // Without the regressions only the missing ones decide.
        let only_missing = BaselineComparison {
            findings: c
                .findings
                .iter()
                .filter(|f| f.class != Class::Regression)
                .cloned()
                .collect(),
            ..c.clone()
        };
        assert!(only_missing.fails(false));
        assert!(!only_missing.fails(true));
    }

    #[test]
    fn a_model_version_change_compares_nothing_and_fails() {
        let base = table(vec![run("a", "ok", Some(1.0), None)], Some(1));
        let now = table(vec![run("b", "ok", Some(1.0), None)], Some(2));
        let c = compare(&now, &base, &RuleSet::default(), false);
        assert_eq!(c.versions.stale(), Some((1, 2)));
        assert!(c.findings.is_empty());
        assert!(c.fails(true));
        // An old baseline without the column: unknown, compared as usual.
        let old = table(vec![run("a", "ok", Some(1.0), None)], None);
        let c = compare(&now, &old, &RuleSet::default(), false);
        assert_eq!(c.versions.stale(), None);
        assert_eq!(c.findings[0].class, Class::Missing);
    }

    #[test]
    fn a_new_run_that_failed_is_a_regression() {
        let base = table(vec![run("a", "ok", Some(1.0), None)], None);
        let now = table(
            vec![
                run("a", "ok", Some(1.0), None),
                run("b", "failed", None, None),
                run("c", "diverged", None, None),
            ],
            None,
        );
        let c = compare(&now, &base, &RuleSet::default(), false);
        let classes: Vec<_> = c
            .findings
            .iter()
            .map(|f| (f.run_id.as_str(), f.class))
            .collect();
        assert_eq!(classes, [("b", Class::Regression), ("c", Class::New)]);
        assert_eq!(c.counts().regressed, 1);
        assert_eq!(c.counts().new, 1);
        assert_eq!(c.failed_runs, ["b"]);
        assert!(c.fails(true));
    }

    #[test]
    fn diverged_runs_compare_their_divergence_time() {
        let base = table(vec![run("a", "diverged", None, None)], None);
        let mut moved = run("a", "diverged", None, None);
        moved.diverged_at = Some(3.02);
        let c = compare(&table(vec![moved], None), &base, &RuleSet::default(), false);
        assert_eq!(c.findings.len(), 1);
        assert_eq!(c.findings[0].class, Class::Regression);
        assert!(matches!(
            c.findings[0].subject,
            Subject::Metric {
                name: "diverged_at",
                ..
            }
        ));
    }
}
