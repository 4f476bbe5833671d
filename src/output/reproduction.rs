//! The reproduction report (issue 22 §3): the paper's claims one by one,
//! each with the experiment that tests it, its numbers (mean and 95 % CI
//! over the replicates, the paired difference with its intervals and its
//! corrected p) and a verdict: *holds*, *holds only under reading X* or
//! *does not hold*.
//!
//! It reads the results of three experiments (`run` them first; the
//! `reproduce` command does both):
//! - `fig8_claim`: NN alone vs NN + PD (Fig. 8);
//! - `fig9_readings`: the Fig. 9 setting under every reading of Eq. 23;
//! - `antecedents`: consequent-only learning vs learned centres and widths.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::parquet::read_parquet;
use super::plot::{LinePlot, Series, VerticalMarker};
use super::summary::{
    KeyValue, MetricVerdict, Summaries, SummaryError, VariantComparison, summarize_results,
};
use super::text::{format_number, markdown_text};
use crate::atomic::write_bytes_atomically;
use crate::results::{ExperimentSnapshot, Layout};

/// The experiments the report reads, by name (their results directories
/// under the results root).
pub const EXPERIMENTS: [&str; 3] = ["fig8_claim", "fig9_readings", "antecedents"];

/// The experiment files of [`EXPERIMENTS`], relative to the repository.
pub const EXPERIMENT_FILES: [&str; 3] = [
    "experiments/reproduction/fig8_claim.yaml",
    "experiments/fig9_readings.yaml",
    "experiments/reproduction/antecedents.yaml",
];

/// The reading of Eq. 23 as printed, in SI units with the default range:
/// variant `m_E0.5` at `jacobian_dt` 2.
const SI_VARIANT: &str = "m_E0.5";
const JACOBIAN_AXIS: &str = "controller.fuzzy.jacobian_dt";
const AFTER_CHANGE: &str = "rms_position_error_after_change";

/// Why the report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReproductionError {
    /// An experiment's results are missing or unreadable.
    #[error("{experiment}: {source}")]
    Summary {
        /// The experiment.
        experiment: &'static str,
        /// The cause.
        #[source]
        source: SummaryError,
    },
    /// The results lack a comparison the claim needs.
    #[error(
        "{experiment}: no comparison of `{variant}` on `{metric}` (run the shipped {experiment}.yaml)"
    )]
    Missing {
        /// The experiment.
        experiment: &'static str,
        /// The variant.
        variant: String,
        /// The metric.
        metric: &'static str,
    },
    /// A file could not be written.
    #[error("cannot write {}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

/// A claim's verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum ClaimVerdict {
    /// The claim holds as stated.
    Holds,
    /// The claim holds only under these readings.
    HoldsOnlyUnder(Vec<String>),
    /// It does not hold (with what was found instead).
    DoesNotHold(String),
}

impl ClaimVerdict {
    fn text(&self) -> String {
        match self {
            Self::Holds => "**holds**".into(),
            Self::HoldsOnlyUnder(readings) => format!(
                "**holds only under {}**: {}",
                if readings.len() == 1 {
                    "the reading"
                } else {
                    "the readings"
                },
                readings.join("; ")
            ),
            Self::DoesNotHold(why) => format!("**does not hold**: {why}"),
        }
    }
}

/// The summaries of one experiment under `root`.
fn summaries(root: &Path, experiment: &'static str) -> Result<Summaries, ReproductionError> {
    let dir = root.join(experiment);
    let fail = |source| ReproductionError::Summary { experiment, source };
    let analysis = ExperimentSnapshot::analysis(&Layout::new(&dir)).map_err(|e| {
        fail(SummaryError::Read {
            path: dir.clone(),
            message: e.to_string(),
        })
    })?;
    summarize_results(&dir, &analysis).map_err(fail)
}

/// The comparison of `variant` on `metric` whose axes agree with `axes`
/// (name, value) where given.
fn find<'a>(
    s: &'a Summaries,
    experiment: &'static str,
    variant: &str,
    metric: &'static str,
    axes: &[(&str, KeyValue)],
) -> Result<&'a VariantComparison, ReproductionError> {
    s.comparisons
        .iter()
        .find(|c| {
            c.variant == variant
                && c.metric == metric
                && axes.iter().all(|(name, value)| {
                    c.axes
                        .iter()
                        .any(|(n, v)| n == name && v.as_ref() == Some(value))
                })
        })
        .ok_or_else(|| ReproductionError::Missing {
            experiment,
            variant: variant.to_string(),
            metric,
        })
}

/// `mean [lo, hi]` of `metric` over the cells of `variant` (with `axes`).
fn group_mean(
    s: &Summaries,
    variant: &str,
    axes: &[(String, Option<KeyValue>)],
    metric: &str,
) -> String {
    let summary = &s.summary;
    let get = |column: &str, row: usize| -> Option<AnyValue<'_>> {
        summary.column(column).ok().and_then(|c| c.get(row).ok())
    };
    for row in 0..summary.height() {
        let variant_here = get("variant", row).and_then(|v| KeyValue::of(v));
        if variant_here != Some(KeyValue::Text(variant.to_string())) {
            continue;
        }
        let agrees = axes.iter().all(|(name, value)| match value {
            None => true,
            Some(v) => get(name, row).and_then(|x| KeyValue::of(x)).as_ref() == Some(v),
        });
        if !agrees {
            continue;
        }
        let f = |stat: &str| get(&format!("{metric}_{stat}"), row).and_then(|v| v.extract::<f64>());
        return match (f("mean"), f("ci95_low"), f("ci95_high")) {
            (Some(m), Some(lo), Some(hi)) => format!(
                "{} [{}, {}]",
                format_number(m),
                format_number(lo),
                format_number(hi)
            ),
            (Some(m), _, _) => format_number(m),
            _ => "-".into(),
        };
    }
    "-".into()
}

/// The relative change of `e` as a percentage with `decimals` decimals and
/// its Fieller interval, `unbounded` in parentheses when the interval is
/// not bounded, `-` without a relative change.
fn relative_text(e: &crate::output::summary::Effects, decimals: usize, unbounded: &str) -> String {
    let bounded = e
        .relative
        .as_ref()
        .and_then(|r| r.set)
        .and_then(|s| s.bounded());
    match (e.paired.relative_change, bounded) {
        (Some(r), Some(b)) => format!(
            "{:+.d$} % [{:+.d$}, {:+.d$} %]",
            100.0 * r,
            100.0 * b.lo,
            100.0 * b.hi,
            d = decimals
        ),
        (Some(r), None) => format!("{:+.d$} % ({unbounded})", 100.0 * r, d = decimals),
        _ => "-".into(),
    }
}

/// The paired numbers of a comparison in one line: difference (variant −
/// reference) with its t interval, shift with its interval, relative
/// change with its Fieller interval, p and adjusted p.
fn paired_numbers(c: &VariantComparison) -> String {
    let Ok(e) = &c.result else {
        return "no pairs".into();
    };
    let interval = |est: Option<f64>, lo: Option<f64>, hi: Option<f64>| match (est, lo, hi) {
        (Some(x), Some(l), Some(h)) => format!(
            "{} [{}, {}]",
            format_number(x),
            format_number(l),
            format_number(h)
        ),
        (Some(x), _, _) => format_number(x),
        _ => "-".into(),
    };
    let ci = e.paired.ci95();
    let shift = e.shift.as_ref();
    let shift_ci = shift.and_then(|s| s.interval).map(|i| i.interval);
    let relative = relative_text(e, 1, "CI unbounded");
    let p = |p: Option<f64>| p.map_or_else(|| "-".into(), |p| format!("{p:.2e}"));
    format!(
        "{} pairs; difference {} (95 % t CI); shift {} (Hodges–Lehmann, 95 % CI); relative \
         change {relative} (Fieller); p = {}, {}-adjusted p = {} (family of {})",
        e.paired.n_pairs(),
        interval(
            e.paired.mean_difference(),
            ci.map(|c| c.lo),
            ci.map(|c| c.hi)
        ),
        interval(
            shift.map(|s| s.estimate),
            shift_ci.map(|c| c.lo),
            shift_ci.map(|c| c.hi)
        ),
        p(e.paired.p_value()),
        c.correction.name(),
        p(c.adjusted.p),
        c.family_size
    )
}

/// Whether the comparison shows the variant lower (better) at α on the
/// adjusted p.
fn lower(c: &VariantComparison) -> bool {
    matches!(
        c.metric_verdict(),
        MetricVerdict::Significant { lower: true }
    )
}

/// The reading a fig9_readings comparison stands for, in words.
fn reading_name(c: &VariantComparison) -> String {
    let p = c
        .axes
        .iter()
        .find(|(n, _)| n == JACOBIAN_AXIS)
        .and_then(|(_, v)| v.as_ref())
        .map_or_else(|| "?".into(), |v| v.text(4));
    format!("{} with Δt^{p}", markdown_text(&c.variant))
}

/// The mean position error ‖(e_x, e_y)‖ over time over the replicates of
/// (variant, p): (t, mean) from the stored trajectories, if any.
fn mean_error_over_time(
    dir: &Path,
    s: &Summaries,
    variant: &str,
    p: Option<i64>,
) -> Vec<(f64, f64)> {
    let cells = &s.cells;
    let (Ok(variants), Ok(ids)) = (cells.column("variant"), cells.column("run_id")) else {
        return Vec::new();
    };
    let (Ok(variants), Ok(ids)) = (variants.str(), ids.str()) else {
        return Vec::new();
    };
    let ps: Option<Vec<Option<i64>>> = cells
        .column(JACOBIAN_AXIS)
        .ok()
        .and_then(|c| c.i64().ok().map(|c| c.iter().collect()));
    let layout = Layout::new(dir);
    let mut sum: Vec<(f64, f64)> = Vec::new();
    let mut count = 0usize;
    let mut seen = std::collections::HashSet::new();
    for row in 0..cells.height() {
        if variants.get(row) != Some(variant) {
            continue;
        }
        if let (Some(want), Some(ps)) = (p, &ps)
            && ps[row].is_some_and(|x| x != want)
        {
            continue;
        }
        let Some(id) = ids.get(row) else { continue };
        if !seen.insert(id.to_string()) {
            continue;
        }
        let Ok(frame) = read_parquet(&layout.trajectory(id)) else {
            continue;
        };
        let column = |name: &str| -> Option<Vec<f64>> {
            frame
                .column(name)
                .ok()?
                .f64()
                .ok()
                .map(|c| c.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
        };
        let (Some(t), Some(ex), Some(ey)) = (column("t"), column("e_x"), column("e_y")) else {
            continue;
        };
        if sum.is_empty() {
            sum = t.iter().map(|&t| (t, 0.0)).collect();
        }
        if t.len() != sum.len() {
            continue;
        }
        for (k, (x, y)) in ex.iter().zip(&ey).enumerate() {
            sum[k].1 += x.hypot(*y);
        }
        count += 1;
    }
    if count == 0 {
        return Vec::new();
    }
    sum.into_iter()
        .map(|(t, s)| (t, s / count as f64))
        .collect()
}

/// Write `reports/reproduction`-style README.md and its plot into
/// `out_dir`, from the results of [`EXPERIMENTS`] under `results_root`.
/// Its path.
pub fn write_reproduction(
    results_root: &Path,
    out_dir: &Path,
) -> Result<PathBuf, ReproductionError> {
    let fig8 = summaries(results_root, "fig8_claim")?;
    let readings = summaries(results_root, "fig9_readings")?;
    let antecedents = summaries(results_root, "antecedents")?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# The paper, claim by claim\n\n\
         Regenerate with `cargo run --release -- reproduce` (runs the three experiments below \
         into `results/` and writes this report; about 2.5 minutes on 2 cores, most of it the 592 runs of `fig9_readings`).\n\n\
         Every number is over the replicates of its experiment (16 in the shipped files), which differ in the network's seed (common random \
         numbers: replicate r trains one network, used by every variant of its experiment); \
         means with their 95 % Student t intervals, paired differences variant − reference \
         with their 95 % t interval, the Hodges–Lehmann shift with its signed-rank interval, \
         the relative change with its Fieller interval, and the two-sided Wilcoxon p adjusted \
         by Holm's method over every comparison of the experiment. Verdicts at α = 0.05 on \
         the adjusted p. The statistics are described in [docs/analysis.md](../../docs/analysis.md); \
         the readings of Eq. 23 in [docs/model.md §10](../../docs/model.md#readings-of-eq-23).\n"
    );

    // Claim 1: Fig. 8.
    let c1 = find(&fig8, "fig8_claim", "nn", "rms_position_error", &[])?;
    let v1 = if matches!(
        c1.metric_verdict(),
        MetricVerdict::Significant { lower: false }
    ) {
        ClaimVerdict::Holds
    } else {
        ClaimVerdict::DoesNotHold(format!("NN alone vs NN + PD: {}", c1.verdict_text()))
    };
    // Claim 2: Fig. 9 under every reading.
    let after: Vec<&VariantComparison> = readings
        .comparisons
        .iter()
        .filter(|c| c.metric == AFTER_CHANGE)
        .collect();
    let si = find(
        &readings,
        "fig9_readings",
        SI_VARIANT,
        AFTER_CHANGE,
        &[(JACOBIAN_AXIS, KeyValue::Int(2))],
    )?;
    let better: Vec<&VariantComparison> = after.iter().copied().filter(|c| lower(c)).collect();
    let v2 = if lower(si) {
        ClaimVerdict::Holds
    } else if better.is_empty() {
        ClaimVerdict::DoesNotHold(format!(
            "no reading of Eq. 23 with η = 0.1 is significantly better than NN + PD after the \
             change ({} readings tried); Eq. 23 as printed in SI units: {}",
            after.len(),
            si.verdict_text()
        ))
    } else {
        ClaimVerdict::HoldsOnlyUnder(better.iter().map(|c| reading_name(c)).collect())
    };
    let shift_of = |c: &VariantComparison| {
        c.result
            .as_ref()
            .ok()
            .and_then(|e| e.shift.as_ref().map(|s| s.estimate))
            .unwrap_or(f64::INFINITY)
    };
    // The best reading: the largest shift below NN + PD among the readings
    // whose runs all finished (one that diverged in some replicate is no
    // candidate), else among all.
    let finished = |c: &&VariantComparison| {
        c.divergence
            .as_ref()
            .is_some_and(|d| d.variant.diverged == 0 && d.variant.failed == 0)
    };
    let pool: Vec<&VariantComparison> = if after.iter().any(finished) {
        after.iter().copied().filter(finished).collect()
    } else {
        after.clone()
    };
    let best = pool
        .into_iter()
        .min_by(|a, b| shift_of(a).total_cmp(&shift_of(b)));
    // Claim 3: learned antecedents.
    let c3 = find(
        &antecedents,
        "antecedents",
        "antecedents",
        AFTER_CHANGE,
        &[],
    )?;
    let c3_pd = find(&antecedents, "antecedents", "nn+pd", AFTER_CHANGE, &[])?;
    let v3 = match c3.metric_verdict() {
        MetricVerdict::Significant { lower: true } => ClaimVerdict::Holds,
        _ => ClaimVerdict::DoesNotHold(format!(
            "learned centres and widths vs consequents only: {}",
            c3.verdict_text()
        )),
    };

    let _ = writeln!(md, "| claim | experiment | verdict |\n|---|---|---|");
    let _ = writeln!(
        md,
        "| 1. Fig. 8: the NN feedforward alone deviates; NN + PD is better | `experiments/reproduction/fig8_claim.yaml` | {} |",
        v1.text()
    );
    let _ = writeln!(
        md,
        "| 2. Fig. 9: adding the fuzzy compensator (η = 0.1) gives a better response after the mass change | `experiments/fig9_readings.yaml` | {} |",
        v2.text()
    );
    let _ = writeln!(
        md,
        "| 3. Antecedent learning (the paper's future work) improves on learning the consequents alone | `experiments/reproduction/antecedents.yaml` | {} |\n",
        v3.text()
    );

    let _ = writeln!(
        md,
        "## 1. Fig. 8: NN alone vs NN + PD\n\n\
         The network trained on other motions drives the robot on the figure-eight alone, and \
         with the PD compensator (k_p = 1, k_d = 2, paper §V.A). RMS position error [m] over the \
         run: NN + PD {}, NN alone {}.\n\n\
         NN alone − NN + PD: {}.\n\nVerdict: {}.\n",
        group_mean(&fig8, "nn+pd", &[], "rms_position_error"),
        group_mean(&fig8, "nn", &[], "rms_position_error"),
        paired_numbers(c1),
        v1.text()
    );

    let _ = writeln!(
        md,
        "## 2. Fig. 9: the fuzzy compensator with η = 0.1, under every reading of Eq. 23\n\n\
         NN + PD with the mass doubled at t = 20 s, world-frame inputs [e_x, e_y, e_θ], 3 \
         labels, η = 0.1 fixed. Each reading: the power p of Δt in G (`jacobian_dt`), the unit \
         of the term's lengths (`length_unit`), the input range E (0.5, 0.05 or 0.005 m, \
         written in the unit) and, for `etaprime_*`, the remark under Eq. 23 (η' = η/(m̂ r̂) = \
         0.2). RMS position error after the change [m]: NN + PD {}. \
         Eq. 23 as printed in SI units (`{SI_VARIANT}`, p = 2): {}; {}.\n",
        group_mean(&readings, "nn+pd", &[], AFTER_CHANGE),
        group_mean(&readings, SI_VARIANT, &si.axes, AFTER_CHANGE),
        si.verdict_text()
    );
    let _ = writeln!(
        md,
        "| reading | p | mean after the change [95 % CI] | relative change vs NN + PD [95 % CI] | adjusted p | verdict |\n|---|---|---|---|---|---|"
    );
    for c in &after {
        let p = c
            .axes
            .iter()
            .find(|(n, _)| n == JACOBIAN_AXIS)
            .and_then(|(_, v)| v.as_ref())
            .map_or_else(|| "-".into(), |v| v.text(4));
        let relative = match &c.result {
            Ok(e) => relative_text(e, 2, "unbounded"),
            Err(_) => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {p} | {} | {relative} | {} | {} |",
            markdown_text(&c.variant),
            group_mean(&readings, &c.variant, &c.axes, AFTER_CHANGE),
            c.adjusted
                .p
                .map_or_else(|| "-".into(), |p| format!("{p:.2e}")),
            markdown_text(&c.verdict_text())
        );
    }
    if let Some(best) = best {
        let _ = writeln!(
            md,
            "\nThe best reading (the largest Hodges–Lehmann shift below NN + PD among the readings \
             whose runs all finished): {}: {}.\n",
            reading_name(best),
            paired_numbers(best)
        );
    }
    let _ = writeln!(md, "Verdict: {}.\n", v2.text());

    // The plot: NN + PD, the SI reading and the best reading over time.
    let dir = results_root.join("fig9_readings");
    let mut series = Vec::new();
    let mut lines: Vec<(String, &str, Option<i64>)> = vec![
        ("NN + PD (reference)".into(), "nn+pd", None),
        (
            format!("{SI_VARIANT}, Δt² (Eq. 23 as printed, SI)"),
            SI_VARIANT,
            Some(2),
        ),
    ];
    if let Some(best) = best {
        let p = best
            .axes
            .iter()
            .find(|(n, _)| n == JACOBIAN_AXIS)
            .and_then(|(_, v)| match v {
                Some(KeyValue::Int(p)) => Some(*p),
                _ => None,
            });
        lines.push((
            format!(
                "{}, Δt^{} (best reading)",
                best.variant,
                p.map_or("?".into(), |p| p.to_string())
            ),
            best.variant.as_str(),
            p,
        ));
    }
    for (i, (label, variant, p)) in lines.iter().enumerate() {
        let points = mean_error_over_time(&dir, &readings, variant, *p);
        if !points.is_empty() {
            let mut s = Series::line(label.clone(), super::plot::decimate(&points, 2000));
            s.colour = Some(i);
            s.is_reference = i == 0;
            series.push(s);
        }
    }
    let plot_file = "error_over_time.svg";
    if !series.is_empty() {
        let plot = LinePlot {
            title: "Fig. 9 setting: position error over time, mean over the replicates".into(),
            x_label: "t [s]".into(),
            y_label: "‖(e_x, e_y)‖ [m]".into(),
            series,
            vertical_markers: vec![VerticalMarker {
                x: 20.0,
                label: "mass × 2".into(),
            }],
            ..LinePlot::default()
        };
        let svg = plot
            .to_svg(900, 550)
            .map_err(|e| ReproductionError::Write {
                path: out_dir.join(plot_file),
                message: e.to_string(),
            })?;
        write(out_dir, plot_file, &svg)?;
        let _ = writeln!(
            md,
            "![position error over time: NN + PD, the SI reading and the best reading]({plot_file})\n"
        );
    }

    let _ = writeln!(
        md,
        "## 3. Learning the antecedents (the paper's future work)\n\n\
         The tuned consequent-only setting (robot-frame inputs, E = 0.05 m, η = 150) against \
         the same with centres and widths learning (η_c = 3, η_wd = 10⁶), mass × 2 at 20 s. RMS \
         position error after the change [m]: consequents only {}, with antecedents {}, NN + \
         PD {}.\n\nWith antecedents − consequents only: {}.\n\n\
         NN + PD − consequents only: {}.\n\nVerdict: {}.\n",
        group_mean(&antecedents, "consequents", &[], AFTER_CHANGE),
        group_mean(&antecedents, "antecedents", &[], AFTER_CHANGE),
        group_mean(&antecedents, "nn+pd", &[], AFTER_CHANGE),
        paired_numbers(c3),
        paired_numbers(c3_pd),
        v3.text()
    );
    let _ = writeln!(
        md,
        "The full tables of each experiment: `neurointerface report results/<experiment>`."
    );
    write(out_dir, "README.md", &md)?;
    Ok(out_dir.join("README.md"))
}

fn write(out_dir: &Path, file: &str, text: &str) -> Result<(), ReproductionError> {
    let path = out_dir.join(file);
    if let Err(e) = std::fs::create_dir_all(out_dir) {
        return Err(ReproductionError::Write {
            path: out_dir.to_path_buf(),
            message: e.to_string(),
        });
    }
    write_bytes_atomically(&path, text.as_bytes()).map_err(|e| ReproductionError::Write {
        path,
        message: e.to_string(),
    })
}
