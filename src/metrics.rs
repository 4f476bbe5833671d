//! Tracking-error metrics of one run (docs/model.md §12), accumulated step by step so
//! that no trajectory needs to be kept.
//!
//! Public: [`Metrics`] (the values) and [`Metrics::TABLE`] (each metric's
//! name, unit, label, better direction, default inclusion and field: the
//! one list every table, rule, analysis default and printout follows).
//!
//! # Adding a metric
//!
//! 1. a field of [`Metrics`] (doc: formula, unit, docs/model.md section);
//! 2. its row in [`Metrics::TABLE`] (name, unit, label, which way is
//!    better, whether the regression gate judges it or only shows it,
//!    whether the summary shows it by default, its report column), and
//!    `COUNT` one higher;
//! 3. the running sum in `MetricSums` (one law for the scalar loop and the
//!    lane kernel, generic over `Real`) and its line in
//!    `MetricsAccumulator::finish`, which both paths call; the compiler
//!    points at the hand-built record of a store test by the missing field.
//!
//! `runs.parquet`, `summary.parquet`, the JSON records, `simulate`'s
//! output, the regression rules (`--rule NAME=…`, `regression:`), the
//! analysis defaults and the report then follow from the row.

use serde::{Deserialize, Serialize};

use crate::math::real::Real;
pub use crate::stats::Direction;

/// Every docs/model.md §12 metric; `None` where it does not apply.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Metrics {
    /// √(mean p²) [m], p = √(e_x² + e_y²).
    pub rms_position_error: Option<f64>,
    /// max p [m].
    pub max_position_error: Option<f64>,
    /// p(N−1) [m].
    pub final_position_error: Option<f64>,
    /// √(mean e_θ²) [rad].
    pub rms_heading_error: Option<f64>,
    /// Σ p Δt [m s].
    pub iae_position: Option<f64>,
    /// RMS p over k < k_c [m].
    pub rms_position_error_before_change: Option<f64>,
    /// RMS p over k ≥ k_c [m].
    pub rms_position_error_after_change: Option<f64>,
    /// max p over k ≥ k_c [m].
    pub max_position_error_after_change: Option<f64>,
    /// Σ (τ_r² + τ_l²) Δt [N² m² s].
    pub control_effort: Option<f64>,
    /// max |τ| over steps and wheels [N m].
    pub max_abs_torque: Option<f64>,
    /// Training RMSE of the network [N m].
    pub nn_train_rmse: Option<f64>,
    /// Validation RMSE of the network [N m].
    pub nn_validation_rmse: Option<f64>,
}

/// One docs/model.md §12 metric: everything the crate knows of it besides how it is
/// accumulated. The tables (`runs.parquet`, `summary.parquet`), the JSON
/// records, the regression rules, the analysis defaults, the report and its
/// plots all read it from [`Metrics::TABLE`]; adding a metric is a field of
/// [`Metrics`], its row there and the line of `MetricsAccumulator::finish`
/// that computes it.
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// The docs/model.md §12 name: the `runs.parquet` column, the JSON key and the
    /// name a regression rule or an `analysis:` section uses.
    pub name: &'static str,
    /// SI unit, as printed in text (`m`, `rad`, `m s`, `N^2 m^2 s`, `N m`);
    /// [`Metric::unit_text`] gives it with superscripts.
    pub unit: &'static str,
    /// Words for a table heading or a plot axis, without the unit
    /// (`RMS position error`); [`Metric::title`] adds it.
    pub label: &'static str,
    /// Which way is better: the best configuration of the analysis, the
    /// verdict of a paired comparison and the default regression rule
    /// (`lower` / `higher`) follow it.
    pub better: Direction,
    /// Whether the default regression rule judges a move by [`Self::better`]
    /// (true: a move the wrong way beyond tolerance fails the gate) or only
    /// shows it (false: `info`, e.g. `control_effort`, which a controller
    /// may rightly trade for accuracy). A paired comparison of an ungated
    /// metric is worded `lower` / `higher`, not better / worse.
    pub gated: bool,
    /// Whether the summary and the analysis show it when the experiment's
    /// `analysis.metrics` names none (it is left out when no run has a value).
    pub in_summary: bool,
    /// Its column in the report's table of runs (columns in ascending
    /// order), `None`: not shown there (it is in `runs.parquet`).
    pub report_column: Option<u8>,
    /// The metric's value in a [`Metrics`].
    pub get: fn(&Metrics) -> Option<f64>,
}

impl Metric {
    /// The unit with superscripts (`N² m² s`), for reports and plots.
    pub fn unit_text(&self) -> String {
        self.unit.replace("^2", "²")
    }

    /// `label [unit]`, e.g. `control effort [N² m² s]`.
    pub fn title(&self) -> String {
        format!("{} [{}]", self.label, self.unit_text())
    }
}

/// Number of metrics, the length of [`Metrics::TABLE`] (a wrong count is
/// a compile error there).
const COUNT: usize = 12;

impl Metrics {
    /// Every metric, in the order of the tables (docs/model.md §12): the one place
    /// that pairs a name with its unit, label, direction, defaults and field.
    pub const TABLE: [Metric; COUNT] = [
        Metric {
            name: "rms_position_error",
            unit: "m",
            label: "RMS position error",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: true,
            report_column: Some(0),
            get: |m| m.rms_position_error,
        },
        Metric {
            name: "max_position_error",
            unit: "m",
            label: "max position error",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: Some(1),
            get: |m| m.max_position_error,
        },
        Metric {
            name: "final_position_error",
            unit: "m",
            label: "final position error",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: None,
            get: |m| m.final_position_error,
        },
        Metric {
            name: "rms_heading_error",
            unit: "rad",
            label: "RMS heading error",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: Some(3),
            get: |m| m.rms_heading_error,
        },
        Metric {
            name: "iae_position",
            unit: "m s",
            label: "integrated position error",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: None,
            get: |m| m.iae_position,
        },
        Metric {
            name: "rms_position_error_before_change",
            unit: "m",
            label: "RMS before change",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: None,
            get: |m| m.rms_position_error_before_change,
        },
        Metric {
            name: "rms_position_error_after_change",
            unit: "m",
            label: "RMS after change",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: true,
            report_column: Some(2),
            get: |m| m.rms_position_error_after_change,
        },
        Metric {
            name: "max_position_error_after_change",
            unit: "m",
            label: "max after change",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: None,
            get: |m| m.max_position_error_after_change,
        },
        Metric {
            name: "control_effort",
            unit: "N^2 m^2 s",
            label: "control effort",
            better: Direction::LowerIsBetter,
            gated: false,
            in_summary: true,
            report_column: Some(4),
            get: |m| m.control_effort,
        },
        Metric {
            name: "max_abs_torque",
            unit: "N m",
            label: "max |torque|",
            better: Direction::LowerIsBetter,
            gated: false,
            in_summary: false,
            report_column: None,
            get: |m| m.max_abs_torque,
        },
        Metric {
            name: "nn_train_rmse",
            unit: "N m",
            label: "NN training RMSE",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: None,
            get: |m| m.nn_train_rmse,
        },
        Metric {
            name: "nn_validation_rmse",
            unit: "N m",
            label: "NN validation RMSE",
            better: Direction::LowerIsBetter,
            gated: true,
            in_summary: false,
            report_column: Some(5),
            get: |m| m.nn_validation_rmse,
        },
    ];

    /// The metric names, in [`Metrics::TABLE`] order.
    pub(crate) const NAMES: [&'static str; COUNT] = {
        let mut names = [""; COUNT];
        let mut i = 0;
        while i < COUNT {
            names[i] = Self::TABLE[i].name;
            i += 1;
        }
        names
    };

    /// The row of the metric called `name`, if it is one.
    pub fn metric(name: &str) -> Option<&'static Metric> {
        Self::TABLE.iter().find(|m| m.name == name)
    }

    /// The values, in [`Metrics::TABLE`] order.
    pub(crate) fn values(&self) -> [Option<f64>; COUNT] {
        Self::TABLE.map(|metric| (metric.get)(self))
    }

    /// The metrics of `values`, in [`Metrics::TABLE`] order (the inverse of
    /// [`Metrics::values`]).
    pub(crate) fn from_values(values: [Option<f64>; COUNT]) -> Self {
        let [
            rms_position_error,
            max_position_error,
            final_position_error,
            rms_heading_error,
            iae_position,
            rms_position_error_before_change,
            rms_position_error_after_change,
            max_position_error_after_change,
            control_effort,
            max_abs_torque,
            nn_train_rmse,
            nn_validation_rmse,
        ] = values;
        Self {
            rms_position_error,
            max_position_error,
            final_position_error,
            rms_heading_error,
            iae_position,
            rms_position_error_before_change,
            rms_position_error_after_change,
            max_position_error_after_change,
            control_effort,
            max_abs_torque,
            nn_train_rmse,
            nn_validation_rmse,
        }
    }
}

/// The running sums of [`MetricsAccumulator`] at any width (one run per
/// lane): the accumulation law of docs/model.md §12, written once for the scalar loop
/// and the lane kernel.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MetricSums<R> {
    pub sum_p2: R,
    pub max_p: R,
    pub last_p: R,
    pub sum_theta2: R,
    pub sum_p: R,
    /// Σ p² over k < k_c (every row without a mass change; then unused).
    pub before_p2: R,
    /// Σ p² and max p over k ≥ k_c.
    pub after_p2: R,
    pub after_max_p: R,
    pub effort: R,
    pub max_torque: R,
}

impl<R: Real> MetricSums<R> {
    /// Nothing added yet.
    pub(crate) fn zero() -> Self {
        let z = R::splat(0.0);
        Self {
            sum_p2: z,
            max_p: z,
            last_p: z,
            sum_theta2: z,
            sum_p: z,
            before_p2: z,
            after_p2: z,
            after_max_p: z,
            effort: z,
            max_torque: z,
        }
    }

    /// Add a row: p² = e_x² + e_y², p = √p², e_θ, the applied torques, and
    /// whether the row comes before the mass change (k < k_c).
    #[inline(always)]
    pub(crate) fn add(&mut self, p2: R, p: R, e_theta: R, tau: [R; 2], before: R::Mask) {
        let zero = R::splat(0.0);
        self.sum_p2 += p2;
        self.max_p = self.max_p.max(p);
        self.last_p = p;
        self.sum_theta2 += e_theta * e_theta;
        self.sum_p += p;
        // x + 0 = x for these sums of non-negative terms: the other window's
        // sum keeps its bits.
        self.before_p2 += R::select(before, p2, zero);
        self.after_p2 += R::select(before, zero, p2);
        self.after_max_p = R::select(before, self.after_max_p, self.after_max_p.max(p));
        self.effort += tau[0] * tau[0] + tau[1] * tau[1];
        self.max_torque = self.max_torque.max(tau[0].abs()).max(tau[1].abs());
    }

    /// Whether every metric of the rows added so far is finite (docs/model.md §11,
    /// extended: a run whose torque or a metric sum overflows or turns NaN
    /// diverges at that step). The window sums are bounded by `sum_p2`
    /// (sums of non-negative terms, rounded monotonically), the maxima by the
    /// sums (a non-finite |τ| makes `effort` non-finite, a NaN one too, which
    /// `f64::max` would skip), so four checks cover every field of
    /// [`MetricsAccumulator::finish`]; the sums scaled by Δt are checked as
    /// `finish` forms them.
    #[inline(always)]
    pub(crate) fn finite(&self, dt: R) -> R::Mask {
        self.sum_p2.is_finite()
            & self.sum_theta2.is_finite()
            & (self.sum_p * dt).is_finite()
            & (self.effort * dt).is_finite()
    }

    /// The sums of lane i.
    pub(crate) fn lane(&self, i: usize) -> MetricSums<f64> {
        MetricSums {
            sum_p2: self.sum_p2.lane(i),
            max_p: self.max_p.lane(i),
            last_p: self.last_p.lane(i),
            sum_theta2: self.sum_theta2.lane(i),
            sum_p: self.sum_p.lane(i),
            before_p2: self.before_p2.lane(i),
            after_p2: self.after_p2.lane(i),
            after_max_p: self.after_max_p.lane(i),
            effort: self.effort.lane(i),
            max_torque: self.max_torque.lane(i),
        }
    }
}

/// p² = e_x² + e_y² and the position error p = √p² [m] (docs/model.md §11, §12).
#[inline(always)]
pub(crate) fn position_error<R: Real>(e_x: R, e_y: R) -> (R, R) {
    let p2 = e_x * e_x + e_y * e_y;
    (p2, p2.sqrt())
}

/// Running sums for [`Metrics`] of one run.
#[derive(Debug, Clone)]
pub(crate) struct MetricsAccumulator {
    dt: f64,
    change_step: Option<usize>,
    count: usize,
    pub(crate) sums: MetricSums<f64>,
}

impl MetricsAccumulator {
    /// `change_step` is k_c of a mass change, if any.
    pub(crate) fn new(dt: f64, change_step: Option<usize>) -> Self {
        Self::from_sums(dt, change_step, 0, MetricSums::zero())
    }

    /// The sums of `count` rows 0 … count−1, accumulated elsewhere (a lane).
    pub(crate) fn from_sums(
        dt: f64,
        change_step: Option<usize>,
        count: usize,
        sums: MetricSums<f64>,
    ) -> Self {
        Self {
            dt,
            change_step,
            count,
            sums,
        }
    }

    /// Add row k with its errors and the applied torques.
    #[inline]
    pub(crate) fn add(
        &mut self,
        k: usize,
        e_x: f64,
        e_y: f64,
        e_theta: f64,
        tau_r: f64,
        tau_l: f64,
    ) {
        let (p2, p) = position_error(e_x, e_y);
        self.count += 1;
        let before = self.change_step.is_none_or(|kc| k < kc);
        self.sums.add(p2, p, e_theta, [tau_r, tau_l], before);
    }

    /// Whether every metric of the rows added so far is finite
    /// ([`MetricSums::finite`]).
    #[inline]
    pub(crate) fn finite(&self) -> bool {
        self.sums.finite(self.dt)
    }

    /// The metrics over every row added (all `None` when none was).
    pub(crate) fn finish(&self) -> Metrics {
        if self.count == 0 {
            return Metrics::default();
        }
        let s = &self.sums;
        let n = self.count as f64;
        let rms = |count: usize, sum: f64| (count > 0).then(|| (sum / count as f64).sqrt());
        // Rows are 0 … count−1: k_c of them come before the change.
        let before = self.change_step.map_or(self.count, |kc| kc.min(self.count));
        let after = self.count - before;
        let has_change = self.change_step.is_some();
        Metrics {
            rms_position_error: Some((s.sum_p2 / n).sqrt()),
            max_position_error: Some(s.max_p),
            final_position_error: Some(s.last_p),
            rms_heading_error: Some((s.sum_theta2 / n).sqrt()),
            iae_position: Some(s.sum_p * self.dt),
            rms_position_error_before_change: has_change
                .then(|| rms(before, s.before_p2))
                .flatten(),
            rms_position_error_after_change: has_change.then(|| rms(after, s.after_p2)).flatten(),
            max_position_error_after_change: (has_change && after > 0).then_some(s.after_max_p),
            control_effort: Some(s.effort * self.dt),
            max_abs_torque: Some(s.max_torque),
            nn_train_rmse: None,
            nn_validation_rmse: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A `Metrics` whose every field holds a different number: field i is i + 1.
    fn numbered() -> Metrics {
        Metrics {
            rms_position_error: Some(1.0),
            max_position_error: Some(2.0),
            final_position_error: Some(3.0),
            rms_heading_error: Some(4.0),
            iae_position: Some(5.0),
            rms_position_error_before_change: Some(6.0),
            rms_position_error_after_change: Some(7.0),
            max_position_error_after_change: Some(8.0),
            control_effort: Some(9.0),
            max_abs_torque: Some(10.0),
            nn_train_rmse: Some(11.0),
            nn_validation_rmse: Some(12.0),
        }
    }

    #[test]
    fn the_table_has_one_unique_row_per_field_in_spec_order() {
        let names: Vec<&str> = Metrics::TABLE.iter().map(|m| m.name).collect();
        assert_eq!(
            names,
            [
                "rms_position_error",
                "max_position_error",
                "final_position_error",
                "rms_heading_error",
                "iae_position",
                "rms_position_error_before_change",
                "rms_position_error_after_change",
                "max_position_error_after_change",
                "control_effort",
                "max_abs_torque",
                "nn_train_rmse",
                "nn_validation_rmse",
            ]
        );
        // One row per field: the struct holds exactly COUNT options.
        assert_eq!(
            std::mem::size_of::<Metrics>(),
            COUNT * std::mem::size_of::<Option<f64>>()
        );
        // Each accessor reads its own field (every field of `numbered` differs).
        let m = numbered();
        let values: Vec<f64> = Metrics::TABLE
            .iter()
            .map(|t| (t.get)(&m).unwrap())
            .collect();
        assert_eq!(values, (1..=12).map(f64::from).collect::<Vec<_>>());
        assert_eq!(Metrics::NAMES, names[..]);
        assert_eq!(m.values().map(Option::unwrap), values[..]);
        // And back: every value to its own field.
        assert_eq!(Metrics::from_values(m.values()), m);
    }

    #[test]
    fn units_follow_the_spec() {
        let unit = |name: &str| Metrics::TABLE.iter().find(|m| m.name == name).unwrap().unit;
        assert_eq!(unit("rms_position_error"), "m");
        assert_eq!(unit("max_position_error_after_change"), "m");
        assert_eq!(unit("rms_heading_error"), "rad");
        assert_eq!(unit("iae_position"), "m s");
        assert_eq!(unit("control_effort"), "N^2 m^2 s");
        assert_eq!(unit("max_abs_torque"), "N m");
        assert_eq!(unit("nn_validation_rmse"), "N m");
    }

    #[test]
    fn labels_and_defaults_are_those_the_reports_show() {
        // The report's table of runs: these headings, in this order (as in
        // the committed reports).
        let mut report: Vec<_> = Metrics::TABLE
            .iter()
            .filter_map(|m| m.report_column.map(|c| (c, m.title())))
            .collect();
        report.sort();
        let headings: Vec<_> = report.into_iter().map(|(_, t)| t).collect();
        assert_eq!(
            headings,
            [
                "RMS position error [m]",
                "max position error [m]",
                "RMS after change [m]",
                "RMS heading error [rad]",
                "control effort [N² m² s]",
                "NN validation RMSE [N m]",
            ]
        );
        let names = |keep: fn(&Metric) -> bool| -> Vec<&str> {
            Metrics::TABLE
                .iter()
                .filter(|m| keep(m))
                .map(|m| m.name)
                .collect()
        };
        assert_eq!(
            names(|m| m.in_summary),
            [
                "rms_position_error",
                "rms_position_error_after_change",
                "control_effort"
            ]
        );
        assert_eq!(names(|m| !m.gated), ["control_effort", "max_abs_torque"]);
        assert_eq!(names(|m| m.better == Direction::HigherIsBetter), [""; 0]);
        assert_eq!(
            Metrics::metric("max_abs_torque").map(Metric::title),
            Some("max |torque| [N m]".to_string())
        );
        assert!(Metrics::metric("diverged_at").is_none());
        // Every report column is used once.
        let mut columns: Vec<u8> = Metrics::TABLE
            .iter()
            .filter_map(|m| m.report_column)
            .collect();
        columns.sort_unstable();
        columns.dedup();
        assert_eq!(columns, [0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn hand_computed_metrics() {
        // Rows: p = 5 (3,4), p = 0, p = 1 (0,1); change at k = 1.
        let mut acc = MetricsAccumulator::new(0.1, Some(1));
        acc.add(0, 3.0, 4.0, 0.5, 1.0, -2.0);
        acc.add(1, 0.0, 0.0, 0.0, 0.0, 0.0);
        acc.add(2, 0.0, 1.0, -0.5, 3.0, 0.0);
        let m = acc.finish();
        assert_relative_eq!(m.rms_position_error.unwrap(), (26.0f64 / 3.0).sqrt());
        assert_eq!(m.max_position_error, Some(5.0));
        assert_eq!(m.final_position_error, Some(1.0));
        assert_relative_eq!(m.rms_heading_error.unwrap(), (0.5f64 / 3.0).sqrt());
        assert_relative_eq!(m.iae_position.unwrap(), 0.6);
        assert_eq!(m.rms_position_error_before_change, Some(5.0));
        assert_relative_eq!(m.rms_position_error_after_change.unwrap(), 0.5f64.sqrt());
        assert_eq!(m.max_position_error_after_change, Some(1.0));
        assert_relative_eq!(m.control_effort.unwrap(), (1.0 + 4.0 + 9.0) * 0.1);
        assert_eq!(m.max_abs_torque, Some(3.0));
        assert_eq!(m.nn_train_rmse, None);
    }

    #[test]
    fn an_overflowing_or_nan_sum_is_not_finite() {
        let mut acc = MetricsAccumulator::new(0.1, None);
        acc.add(0, 1.0, 0.0, 0.0, 1e150, 0.0);
        assert!(acc.finite(), "1e300 * 0.1 is finite");
        // τ = 4e305: τ² overflows although τ is finite (the case of issue 10).
        acc.add(1, 1.0, 0.0, 0.0, 4e305, 0.0);
        assert!(!acc.finite());
        let mut nan = MetricsAccumulator::new(0.1, None);
        nan.add(0, 0.0, 0.0, 0.0, f64::NAN, 0.0);
        assert!(!nan.finite(), "a NaN torque, which max() would skip");
        // Finite sums whose product with Δt overflows: Σ τ² Δt with Δt = 10.
        let mut scaled = MetricsAccumulator::new(10.0, None);
        scaled.add(0, 0.0, 0.0, 0.0, 1.0e154, 0.0);
        assert!(scaled.sums.effort.is_finite() && !scaled.finite());
        // A position error whose square overflows.
        let mut p = MetricsAccumulator::new(0.1, None);
        p.add(0, 1e200, 0.0, 0.0, 0.0, 0.0);
        assert!(!p.finite());
    }

    #[test]
    fn change_windows_are_null_without_a_change_or_when_empty() {
        let mut none = MetricsAccumulator::new(0.1, None);
        none.add(0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let m = none.finish();
        assert_eq!(m.rms_position_error_before_change, None);
        assert_eq!(m.rms_position_error_after_change, None);
        assert_eq!(m.max_position_error_after_change, None);
        // A change after the last row: the after-window is empty.
        let mut late = MetricsAccumulator::new(0.1, Some(10));
        late.add(0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let m = late.finish();
        assert_eq!(m.rms_position_error_before_change, Some(1.0));
        assert_eq!(m.rms_position_error_after_change, None);
        assert_eq!(m.max_position_error_after_change, None);
        // A change at k = 0: the before-window is empty.
        let mut early = MetricsAccumulator::new(0.1, Some(0));
        early.add(0, 1.0, 0.0, 0.0, 0.0, 0.0);
        assert_eq!(early.finish().rms_position_error_before_change, None);
    }
}
