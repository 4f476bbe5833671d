use super::*;
use crate::stats::{Verdict, describe};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One run of a synthetic `runs.parquet`.
struct Row {
    variant: &'static str,
    factor: f64,
    eta: Option<f64>,
    replicate: i64,
    status: &'static str,
    rms: Option<f64>,
    effort: Option<f64>,
}

fn row(
    variant: &'static str,
    factor: f64,
    replicate: i64,
    status: &'static str,
    rms: Option<f64>,
) -> Row {
    Row {
        variant,
        factor,
        eta: None,
        replicate,
        status,
        rms,
        effort: rms.map(|r| 10.0 * r),
    }
}

/// A `runs.parquet`-shaped frame of the rows (columns as the runner writes them).
fn frame(rows: &[Row]) -> DataFrame {
    let n = rows.len();
    DataFrame::new(
        n,
        vec![
            Column::new(
                "run_id".into(),
                (0..n).map(|i| format!("{i:016x}")).collect::<Vec<_>>(),
            ),
            Column::new("run_index".into(), (0..n as u64).collect::<Vec<_>>()),
            Column::new(
                "variant".into(),
                rows.iter().map(|r| r.variant).collect::<Vec<_>>(),
            ),
            Column::new(
                "replicate".into(),
                rows.iter().map(|r| Some(r.replicate)).collect::<Vec<_>>(),
            ),
            Column::new(
                "disturbance.mass_change.factor".into(),
                rows.iter().map(|r| Some(r.factor)).collect::<Vec<_>>(),
            ),
            Column::new(
                "controller.fuzzy.eta".into(),
                rows.iter().map(|r| r.eta).collect::<Vec<_>>(),
            ),
            Column::new(
                "status".into(),
                rows.iter().map(|r| r.status).collect::<Vec<_>>(),
            ),
            Column::new(
                "error".into(),
                rows.iter().map(|_| None::<&str>).collect::<Vec<_>>(),
            ),
            Column::new(
                "diverged_at".into(),
                rows.iter().map(|_| None::<f64>).collect::<Vec<_>>(),
            ),
            Column::new(
                "rms_position_error".into(),
                rows.iter().map(|r| r.rms).collect::<Vec<_>>(),
            ),
            Column::new(
                "control_effort".into(),
                rows.iter().map(|r| r.effort).collect::<Vec<_>>(),
            ),
            Column::new("wall_ms".into(), vec![1.0f64; n]),
        ],
    )
    .unwrap()
}

fn hand_table() -> DataFrame {
    frame(&[
        // (a, 1): 1, 2, 4 and one diverged.
        row("a", 1.0, 0, "ok", Some(1.0)),
        row("a", 1.0, 1, "ok", Some(2.0)),
        row("a", 1.0, 2, "ok", Some(4.0)),
        row("a", 1.0, 3, "diverged", None),
        // (a, 2): one value.
        row("a", 2.0, 0, "ok", Some(5.0)),
        // (b, 1): 2, 2, 2 and one failed.
        row("b", 1.0, 0, "ok", Some(2.0)),
        row("b", 1.0, 1, "failed", None),
        row("b", 1.0, 2, "ok", Some(2.0)),
        row("b", 1.0, 3, "ok", Some(2.0)),
        // (b, 2): diverged only.
        row("b", 2.0, 0, "diverged", None),
    ])
}

fn by_default(runs: &DataFrame) -> DataFrame {
    let resolved = Analysis::default().resolve(runs).unwrap();
    summarize(runs, &resolved.group_by).unwrap()
}

fn f(summary: &DataFrame, column: &str, row: usize) -> Option<f64> {
    summary
        .column(column)
        .unwrap()
        .get(row)
        .unwrap()
        .extract::<f64>()
}

fn u(summary: &DataFrame, column: &str, row: usize) -> u32 {
    summary
        .column(column)
        .unwrap()
        .u32()
        .unwrap()
        .get(row)
        .unwrap()
}

#[test]
fn default_grouping_is_every_axis_but_the_replicate() {
    let resolved = Analysis::default().resolve(&hand_table()).unwrap();
    assert_eq!(
        resolved.group_by,
        [
            "variant",
            "disturbance.mass_change.factor",
            "controller.fuzzy.eta"
        ]
    );
    let drawn = Analysis {
        drawn: vec!["controller.fuzzy.eta".into()],
        ..Analysis::default()
    };
    let resolved = drawn.resolve(&hand_table()).unwrap();
    assert_eq!(
        resolved.group_by,
        ["variant", "disturbance.mass_change.factor"]
    );
    assert_eq!(resolved.reference.as_deref(), Some("a"));
    // No mass-change metric in this table: the default metrics skip it.
    assert_eq!(resolved.metrics, ["rms_position_error", "control_effort"]);
}

#[test]
fn hand_computed_summary_of_a_small_table() {
    let s = by_default(&hand_table());
    assert_eq!(s.height(), 4);
    // Group order: first appearance; axis columns keep their names and types.
    let variants: Vec<_> = s.column("variant").unwrap().str().unwrap().iter().collect();
    assert_eq!(variants, [Some("a"), Some("a"), Some("b"), Some("b")]);
    assert_eq!(
        s.column("disturbance.mass_change.factor").unwrap().dtype(),
        &DataType::Float64
    );
    assert_eq!(s.column("controller.fuzzy.eta").unwrap().null_count(), 4);
    let counts = |r| {
        (
            u(&s, N_RUNS, r),
            u(&s, N_OK, r),
            u(&s, N_DIVERGED, r),
            u(&s, N_FAILED, r),
        )
    };
    assert_eq!(counts(0), (4, 3, 1, 0));
    assert_eq!(counts(1), (1, 1, 0, 0));
    assert_eq!(counts(2), (4, 3, 0, 1));
    assert_eq!(counts(3), (1, 0, 1, 0));
    let m = |stat: &str, r: usize| f(&s, &metric_column("rms_position_error", stat), r);
    // (a, 1): x = 1, 2, 4 (the diverged run is counted, not averaged):
    // x̄ = 7/3; deviations −4/3, −1/3, 5/3; Σd² = 42/9; s² = 7/3;
    // SE = √(7/9); t_{0.975, 2} = 4.302652729749462 (SciPy).
    assert_eq!(u(&s, "rms_position_error_n", 0), 3);
    assert!((m("mean", 0).unwrap() - 7.0 / 3.0).abs() < 1e-15);
    assert!((m("std", 0).unwrap() - (7.0f64 / 3.0).sqrt()).abs() < 1e-15);
    assert!((m("se", 0).unwrap() - (7.0f64 / 9.0).sqrt()).abs() < 1e-15);
    let half = 4.302_652_729_749_462 * (7.0f64 / 9.0).sqrt();
    assert!((m("ci95_low", 0).unwrap() - (7.0 / 3.0 - half)).abs() < 1e-14);
    assert!((m("ci95_high", 0).unwrap() - (7.0 / 3.0 + half)).abs() < 1e-14);
    assert_eq!(
        (m("median", 0), m("min", 0), m("max", 0)),
        (Some(2.0), Some(1.0), Some(4.0))
    );
    // (a, 2): one value: mean, median, min, max; no std, SE or interval.
    assert_eq!(u(&s, "rms_position_error_n", 1), 1);
    assert_eq!(
        (m("mean", 1), m("median", 1), m("max", 1)),
        (Some(5.0), Some(5.0), Some(5.0))
    );
    assert_eq!(
        (m("std", 1), m("se", 1), m("ci95_low", 1)),
        (None, None, None)
    );
    // (b, 1): 2, 2, 2: std 0 and a zero-width interval.
    assert_eq!(
        (
            m("mean", 2),
            m("std", 2),
            m("ci95_low", 2),
            m("ci95_high", 2)
        ),
        (Some(2.0), Some(0.0), Some(2.0), Some(2.0))
    );
    // (b, 2): no ok run: n = 0, every statistic null.
    assert_eq!(u(&s, "rms_position_error_n", 3), 0);
    for stat in &STATISTICS[1..] {
        assert_eq!(m(stat, 3), None, "{stat}");
    }
    // control_effort = 10 × rms: mean 70/3.
    assert!((f(&s, "control_effort_mean", 0).unwrap() - 70.0 / 3.0).abs() < 1e-13);
}

#[test]
fn column_names_are_the_documented_ones() {
    let s = by_default(&hand_table());
    let names: Vec<String> = s.get_column_names().iter().map(|n| n.to_string()).collect();
    let mut expected: Vec<String> = [
        "variant",
        "disturbance.mass_change.factor",
        "controller.fuzzy.eta",
        "n_runs",
        "n_ok",
        "n_diverged",
        "n_failed",
    ]
    .map(String::from)
    .to_vec();
    for m in ["rms_position_error", "control_effort"] {
        for stat in STATISTICS {
            expected.push(format!("{m}_{stat}"));
        }
    }
    assert_eq!(names, expected);
}

#[test]
fn no_grouping_axis_makes_one_group() {
    let s = summarize(&hand_table(), &[]).unwrap();
    assert_eq!(s.height(), 1);
    assert_eq!(u(&s, N_RUNS, 0), 10);
    assert_eq!(u(&s, "rms_position_error_n", 0), 7);
    // 1 + 2 + 4 + 5 + 2 + 2 + 2 = 18.
    assert!((f(&s, "rms_position_error_mean", 0).unwrap() - 18.0 / 7.0).abs() < 1e-15);
}

/// Relative distance, 0 for two zeros.
fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

#[test]
fn statistics_equal_stats_describe_bit_for_bit_on_random_groups() {
    // 40 groups of 1..=12 values of very different scales and offsets.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut rows = Vec::new();
    let mut samples: Vec<Vec<f64>> = Vec::new();
    for g in 0..40 {
        let n = 1 + g % 12;
        let scale = 10f64.powi(g % 7 - 3);
        let offset = if g % 3 == 0 { 100.0 * scale } else { 0.0 };
        let mut sample = Vec::new();
        for r in 0..n {
            let v = offset + scale * rng.random::<f64>();
            sample.push(v);
            rows.push(row(
                if g % 2 == 0 { "a" } else { "b" },
                g as f64,
                r as i64,
                "ok",
                Some(v),
            ));
        }
        samples.push(sample);
    }
    let s = summarize(
        &frame(&rows),
        &["disturbance.mass_change.factor".to_string()],
    )
    .unwrap();
    assert_eq!(s.height(), 40);
    let mut worst = 0.0f64;
    for (g, sample) in samples.iter().enumerate() {
        let d = describe(sample).unwrap().unwrap();
        let m = |stat: &str| f(&s, &metric_column("rms_position_error", stat), g);
        assert_eq!(u(&s, "rms_position_error_n", g) as usize, d.n);
        for (ours, theirs) in [
            (m("mean"), Some(d.mean)),
            (m("std"), d.std),
            (m("se"), d.std_error),
            (m("ci95_low"), d.ci95.map(|c| c.lo)),
            (m("ci95_high"), d.ci95.map(|c| c.hi)),
            (m("median"), Some(d.median)),
            (m("min"), Some(d.min)),
            (m("max"), Some(d.max)),
        ] {
            match (ours, theirs) {
                (Some(a), Some(b)) => worst = worst.max(rel(a, b)),
                (a, b) => assert_eq!(a, b, "group {g}"),
            }
        }
    }
    // The same bits: the statistics are `describe`'s on the rows polars grouped.
    assert_eq!(worst, 0.0, "worst relative difference {worst:e}");
}

// ---- paired comparisons ----

fn paired_rows() -> Vec<Row> {
    // ref: 1.0 + r/10; other: ref − 0.1 − r/100 (always lower), 8 replicates.
    let mut rows = Vec::new();
    for r in 0..8 {
        let base = 1.0 + r as f64 / 10.0;
        rows.push(row("ref", 1.0, r, "ok", Some(base)));
        rows.push(row(
            "other",
            1.0,
            r,
            "ok",
            Some(base - 0.1 - r as f64 / 100.0),
        ));
    }
    rows
}

/// The comparisons of `metrics` against `reference`, uncorrected.
fn compare4(
    runs: &DataFrame,
    group_by: &[String],
    reference: &str,
    metrics: &[String],
) -> PolarsResult<Vec<VariantComparison>> {
    compare_variants(
        runs,
        &ComparisonSpec {
            group_by,
            reference,
            metrics,
            correction: crate::stats::Correction::None,
            margins: &[],
        },
    )
}

fn comparisons(rows: &[Row], reference: &str) -> Vec<VariantComparison> {
    let runs = frame(rows);
    let resolved = Analysis::default().resolve(&runs).unwrap();
    compare4(
        &runs,
        &resolved.group_by,
        reference,
        &["rms_position_error".to_string()],
    )
    .unwrap()
}

#[test]
fn hand_computed_paired_comparison() {
    let c = comparisons(&paired_rows(), "ref");
    assert_eq!(c.len(), 1);
    let p = c[0].result.as_ref().unwrap();
    assert_eq!(p.paired.n_pairs(), 8);
    // d_r = −0.1 − r/100: mean −0.1 − 0.035 = −0.135.
    assert!((p.paired.mean_difference().unwrap() + 0.135).abs() < 1e-15);
    // All 8 differences negative: W+ = 0, exact two-sided p = 2/2⁸.
    assert!((p.paired.p_value().unwrap() - 2.0 / 256.0).abs() < 1e-15);
    assert_eq!(p.paired.verdict, Verdict::Better);
    assert_eq!(c[0].verdict_text(), "better");
    // Reference mean 1.35: relative change −0.135/1.35 = −0.1.
    assert!((p.paired.relative_change.unwrap() + 0.1).abs() < 1e-14);
}

#[test]
fn pairing_uses_the_replicate_index_not_the_row_order() {
    let ordered = comparisons(&paired_rows(), "ref");
    // Reverse the reference's rows and rotate the other's: any pairing by
    // position would mix replicates and change every statistic.
    let rows = paired_rows();
    let (mut refs, mut others): (Vec<Row>, Vec<Row>) =
        rows.into_iter().partition(|r| r.variant == "ref");
    refs.reverse();
    others.rotate_left(3);
    let mut shuffled = others;
    shuffled.extend(refs);
    let c = comparisons(&shuffled, "ref");
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].result, ordered[0].result);
}

#[test]
fn effort_metrics_say_higher_or_lower() {
    let runs = frame(&paired_rows());
    let c = compare4(
        &runs,
        &["variant".into()],
        "ref",
        &["control_effort".into()],
    )
    .unwrap();
    assert_eq!(c[0].verdict_text(), "lower");
    let c = compare4(
        &runs,
        &["variant".into()],
        "other",
        &["control_effort".into()],
    )
    .unwrap();
    assert_eq!(c[0].verdict_text(), "higher");
    assert_eq!(
        metric_direction("rms_position_error_after_change"),
        (crate::stats::Direction::LowerIsBetter, false)
    );
}

#[test]
fn a_diverged_replicate_drops_out_of_the_pairs() {
    let mut rows = paired_rows();
    rows[5].status = "diverged"; // "other" of replicate 2
    rows[5].rms = None;
    let c = comparisons(&rows, "ref");
    let p = c[0].result.as_ref().unwrap();
    assert_eq!(p.paired.replicates, [0, 1, 3, 4, 5, 6, 7]);
}

#[test]
fn an_axis_that_does_not_apply_matches_every_value() {
    // `plain` has no η (null, as after dedupe); `fuzzy` has η 1 and 2.
    let mut rows = Vec::new();
    for r in 0..3 {
        for factor in [1.0, 2.0] {
            rows.push(row("plain", factor, r, "ok", Some(factor + r as f64)));
            for eta in [1.0, 2.0] {
                let mut x = row("fuzzy", factor, r, "ok", Some(factor + r as f64 - eta));
                x.eta = Some(eta);
                rows.push(x);
            }
        }
    }
    let c = comparisons(&rows, "plain");
    // fuzzy (factor, η) vs plain (factor): 4 comparisons, each d = −η.
    assert_eq!(c.len(), 4);
    for comparison in &c {
        let Some(KeyValue::Float(eta)) = comparison.axes[1].1 else {
            panic!("η is a float axis: {:?}", comparison.axes[1]);
        };
        let p = comparison.result.as_ref().unwrap();
        assert_eq!(p.paired.n_pairs(), 3);
        assert_eq!(p.paired.mean_difference(), Some(-eta));
    }
    // The other way round: plain (factor, η −) against each fuzzy η.
    let c = comparisons(&rows, "fuzzy");
    assert_eq!(c.len(), 4);
    assert!(
        c.iter()
            .all(|x| x.result.as_ref().unwrap().paired.n_pairs() == 3)
    );
}

#[test]
fn two_runs_of_one_replicate_in_a_group_is_explained() {
    let mut rows = Vec::new();
    for r in 0..3 {
        for factor in [1.0, 2.0] {
            rows.push(row("a", factor, r, "ok", Some(1.0)));
            rows.push(row("b", factor, r, "ok", Some(2.0)));
        }
    }
    let runs = frame(&rows);
    let c = compare4(
        &runs,
        &["variant".into()],
        "a",
        &["rms_position_error".into()],
    )
    .unwrap();
    let message = c[0].result.as_ref().unwrap_err().to_string();
    assert!(message.contains("group_by"), "{message}");
    assert_eq!(c[0].verdict_text(), "too few pairs");
    let frame = comparisons_frame(&c).unwrap();
    assert_eq!(
        frame.column("n_pairs").unwrap().u32().unwrap().get(0),
        Some(0)
    );
}

#[test]
fn comparisons_table_has_the_documented_columns() {
    let c = comparisons(&paired_rows(), "ref");
    let frame = comparisons_frame(&c).unwrap();
    let names: Vec<String> = frame
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(
        names,
        [
            "disturbance.mass_change.factor",
            "controller.fuzzy.eta",
            "variant",
            "reference",
            "metric",
            "reference_ok",
            "reference_diverged",
            "reference_failed",
            "variant_ok",
            "variant_diverged",
            "variant_failed",
            "divergence_p",
            "n_pairs",
            "mean_difference",
            "ci95_low",
            "ci95_high",
            "hl_shift",
            "hl_ci_low",
            "hl_ci_high",
            "hl_ci_confidence",
            "hl_ci_method",
            "relative_change",
            "relative_ci_low",
            "relative_ci_high",
            "relative_ci_kind",
            "p_value",
            "p_adjusted",
            "correction",
            "family_size",
            "margin",
            "p_equivalence",
            "p_equivalence_adjusted",
            "p_beyond_margin",
            "p_beyond_margin_adjusted",
            "metric_verdict",
            "verdict",
            "note"
        ]
    );
}

// ---- markdown ----

#[test]
fn markdown_summary_says_which_groups_lost_replicates() {
    let runs = hand_table();
    let resolved = Analysis::default().resolve(&runs).unwrap();
    let s = summarize(&runs, &resolved.group_by).unwrap();
    let mut md = String::new();
    summary_table(&mut md, &s, &resolved);
    assert!(
        md.contains("| a | 1.000 | - | 3 of 4 (1 diverged) | 2.333 [-1.461, 6.128] |"),
        "{md}"
    );
    assert!(md.contains("| a | 2.000 | - | 1 | 5.000 |"), "{md}");
    assert!(
        md.contains("| b | 2.000 | - | 0 of 1 (1 diverged) | - |"),
        "{md}"
    );
    assert!(md.contains("- b, factor=1.000: 3 of 4 (1 failed)"), "{md}");
}

#[test]
fn pivot_fills_rows_for_a_variant_without_the_axis() {
    let mut rows = Vec::new();
    for r in 0..2 {
        rows.push(row("plain", 1.0, r, "ok", Some(1.0 + r as f64)));
        for eta in [1.0, 2.0] {
            let mut x = row("fuzzy", 1.0, r, "ok", Some(eta));
            x.eta = Some(eta);
            rows.push(x);
        }
    }
    let runs = frame(&rows);
    let analysis = Analysis {
        pivot: Some(PivotSpec {
            rows: Some("controller.fuzzy.eta".into()),
            ..PivotSpec::default()
        }),
        ..Analysis::default()
    };
    let resolved = analysis.resolve(&runs).unwrap();
    let s = summarize(&runs, &resolved.group_by).unwrap();
    let mut md = String::new();
    pivot_table(&mut md, &s, &resolved);
    // plain: 1, 2 → 1.5 ± 0.7071 in both η rows; fuzzy: η ± 0.
    assert!(
        md.contains("| 1.000 | 1.000 | 1.500 ± 0.7071 | 1.000 ± 0 |"),
        "{md}"
    );
    assert!(
        md.contains("| 2.000 | 1.000 | 1.500 ± 0.7071 | 2.000 ± 0 |"),
        "{md}"
    );
    assert!(!md.contains("| - |"), "{md}");
    let mut md = String::new();
    let best = Analysis {
        best: Some(BestSpec {
            over: Some("controller.fuzzy.eta".into()),
            per: Some(vec!["disturbance.mass_change.factor".into()]),
            ..BestSpec::default()
        }),
        ..Analysis::default()
    };
    let best = best.resolve(&runs).unwrap();
    let entries = best_entries(&runs, &s, &best).unwrap();
    best_table(&mut md, &s, &best, &entries);
    // Every group is a candidate, also `plain` (no η): the lowest mean is
    // fuzzy η = 1 (1.0, n = 2, std 0), the runner-up plain (1.5).
    assert!(
        md.contains("| 1.000 | fuzzy, eta=1.000 | 1.000 [1.000, 1.000] | 2 | plain | 1.500 [-4.853, 7.853] |"),
        "{md}"
    );
    assert!(md.contains("3 in the first row"), "{md}");
}

/// A grid whose only axis is the variant (fig8): the pivot is one row,
/// and its heading names no row axis (it said "rows by , columns by").
#[test]
fn pivot_of_a_variant_only_grid_names_no_row_axis() {
    let rows = vec![
        row("nn", 1.0, 0, "ok", Some(2.0)),
        row("nn+pd", 1.0, 0, "ok", Some(0.5)),
    ];
    let runs = frame(&rows)
        .drop("disturbance.mass_change.factor")
        .unwrap()
        .drop("controller.fuzzy.eta")
        .unwrap()
        .drop("replicate")
        .unwrap();
    let resolved = Analysis::default().resolve(&runs).unwrap();
    let s = summarize(&runs, &resolved.group_by).unwrap();
    let mut md = String::new();
    pivot_table(&mut md, &s, &resolved);
    assert!(
        md.contains("mean ± std (n − 1), columns by `variant`:"),
        "{md}"
    );
    assert!(!md.contains("rows by"), "{md}");
    assert!(md.contains("| nn | nn+pd |"), "{md}");
    assert!(md.contains("| 2.000 | 0.5000 |"), "{md}");
}

#[test]
fn resolve_names_what_the_results_lack() {
    let runs = hand_table();
    let bad = Analysis {
        reference: Some("c".into()),
        ..Analysis::default()
    };
    let message = bad.resolve(&runs).unwrap_err().to_string();
    assert!(
        message.contains("analysis.reference") && message.contains("a, b"),
        "{message}"
    );
    let bad = Analysis {
        metrics: Some(vec!["rms".into()]),
        ..Analysis::default()
    };
    assert!(
        bad.resolve(&runs)
            .unwrap_err()
            .to_string()
            .contains("analysis.metrics")
    );
}

// ---- issue 20: divergence, margins, correction ----

#[test]
fn a_variant_that_diverges_more_says_so_whatever_its_p() {
    // `other` diverged in replicates 1, 4 and 6; the reference in none.
    let mut rows = paired_rows();
    for r in [1usize, 4, 6] {
        let at = 2 * r + 1; // the `other` row of replicate r
        rows[at].status = "diverged";
        rows[at].rms = None;
        rows[at].effort = None;
    }
    let c = comparisons(&rows, "ref");
    assert_eq!(c[0].verdict_text(), "diverges more: 3 of 8 vs 0 of 8");
    let d = c[0].divergence.as_ref().unwrap();
    assert_eq!((d.variant.diverged, d.reference.diverged), (3, 0));
    // Exact McNemar with 3 discordant pairs, all one way: 2 · (1/2)³.
    assert_eq!(d.p_value, 0.25);
    // The metric rows use the 5 pairs where both runs are ok: all lower,
    // but 5 pairs give at best p = 2/32 = 0.0625.
    assert_eq!(c[0].result.as_ref().unwrap().paired.n_pairs(), 5);
    assert_eq!(c[0].metric_verdict_text(), "no significant difference");
    let frame = comparisons_frame(&c).unwrap();
    assert_eq!(
        frame
            .column("variant_diverged")
            .unwrap()
            .u32()
            .unwrap()
            .get(0),
        Some(3)
    );
    assert_eq!(
        frame.column("divergence_p").unwrap().f64().unwrap().get(0),
        Some(0.25)
    );
}

#[test]
fn the_shift_and_its_interval_match_a_direct_hodges_lehmann() {
    let c = comparisons(&paired_rows(), "ref");
    let e = c[0].result.as_ref().unwrap();
    // d_r = −0.1 − r/100, r = 0..7, evenly spaced: HL = their mean −0.135.
    let differences: Vec<f64> = (0..8)
        .map(|r| {
            let base = 1.0 + r as f64 / 10.0;
            (base - 0.1 - r as f64 / 100.0) - base
        })
        .collect();
    let direct = crate::stats::hodges_lehmann(&differences, 0.95)
        .unwrap()
        .unwrap();
    assert_eq!(e.shift.as_ref().unwrap(), &direct);
    assert!((direct.estimate + 0.135).abs() < 1e-12);
    // 8 untied differences at 95 %: k = 4 (2·P(W⁺ ≤ 3) = 10/256 ≤ 0.05 <
    // 2·P(W⁺ ≤ 4) = 14/256), so the interval is the 4th smallest and 4th
    // largest Walsh average. The Walsh averages are −0.1 − 0.005(i + j),
    // i ≤ j ≤ 7: i + j = 14, 13, 12, 12 are the 4 smallest (−0.16) and
    // 0, 1, 2, 2 the 4 largest (−0.11).
    let ci = direct.interval.unwrap();
    assert!((ci.interval.lo + 0.16).abs() < 1e-12, "{ci:?}");
    assert!((ci.interval.hi + 0.11).abs() < 1e-12, "{ci:?}");
}

#[test]
fn a_margin_turns_a_small_difference_into_equivalence() {
    // other = ref · 1.01: 1 % above in every replicate; margin 5 %.
    let mut rows = Vec::new();
    for r in 0..8 {
        let base = 1.0 + r as f64 / 10.0;
        rows.push(row("ref", 1.0, r, "ok", Some(base)));
        rows.push(row("other", 1.0, r, "ok", Some(1.01 * base)));
    }
    let runs = frame(&rows);
    let margins = [("rms_position_error".to_string(), 0.05)];
    let c = compare_variants(
        &runs,
        &ComparisonSpec {
            group_by: &["variant".into()],
            reference: "ref",
            metrics: &["rms_position_error".into(), "control_effort".into()],
            correction: crate::stats::Correction::Holm,
            margins: &margins,
        },
    )
    .unwrap();
    // Without a margin: significantly worse (p = 2/256, Holm × 2).
    assert_eq!(c[1].verdict_text(), "higher");
    assert_eq!(c[1].adjusted.p, Some(2.0 * 2.0 / 256.0));
    // With it: both one-sided tests at p = 1/256; one comparison with a
    // margin, so the adjusted equivalence p is the raw one.
    assert_eq!(c[0].verdict_text(), "equivalent within ±5 %");
    assert_eq!(c[0].adjusted.p_equivalence, Some(1.0 / 256.0));
    assert_eq!((c[0].family_size, c[1].family_size), (2, 2));
}

#[test]
fn holm_over_the_family_can_withdraw_an_uncorrected_verdict() {
    // Six pairs, all lower: raw p = 2/64 = 0.03125 < 0.05, but with two
    // metrics Holm's smallest adjusted p is 2 · 0.03125 = 0.0625.
    let rows: Vec<Row> = paired_rows()
        .into_iter()
        .filter(|r| r.replicate < 6)
        .collect();
    let runs = frame(&rows);
    let spec = |correction| ComparisonSpec {
        group_by: &[],
        reference: "ref",
        metrics: &[],
        correction,
        margins: &[],
    };
    let metrics = [
        "rms_position_error".to_string(),
        "control_effort".to_string(),
    ];
    let group_by = ["variant".to_string()];
    let run = |correction| {
        compare_variants(
            &runs,
            &ComparisonSpec {
                group_by: &group_by,
                metrics: &metrics,
                ..spec(correction)
            },
        )
        .unwrap()
    };
    let none = run(crate::stats::Correction::None);
    assert_eq!(none[0].verdict_text(), "better");
    let holm = run(crate::stats::Correction::Holm);
    assert_eq!(holm[0].adjusted.p, Some(0.0625));
    assert_eq!(holm[0].verdict_text(), "no significant difference");
    assert_eq!(holm[1].verdict_text(), "no significant difference");
}

/// Past 50 comparisons, the table shows the 50 with the smallest adjusted
/// p and the headline the 25 best and 25 worst, each saying so.
#[test]
fn long_comparison_lists_are_cut_and_say_so() {
    let one = comparisons(&paired_rows(), "ref");
    assert!(!one.is_empty());
    let mut many = Vec::new();
    for k in 0..60 {
        for c in &one {
            let mut c = c.clone();
            c.variant = format!("{}-{k:02}", c.variant);
            many.push(c);
        }
    }
    let mut md = String::new();
    super::markdown::comparisons_table(&mut md, &many);
    assert!(
        md.contains(&format!(
            "{} comparisons: the 50 with the smallest adjusted p",
            many.len()
        )),
        "{md}"
    );
    let rows = md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| `"))
        .count();
    assert!(rows <= 52, "{rows} rows: {md}");
    let mut md = String::new();
    super::markdown::verdicts_list(&mut md, &many);
    assert!(
        md.contains("comparisons: the 25 with the best relative change"),
        "{md}"
    );
    assert_eq!(
        md.lines().filter(|l| l.starts_with("- ")).count(),
        50,
        "{md}"
    );
}

/// The address of a Float64 column's values (one chunk).
fn values_at(column: &Column) -> usize {
    let ca = column.f64().unwrap();
    assert_eq!(ca.chunks().len(), 1);
    ca.downcast_iter().next().unwrap().values().as_ptr() as usize
}

#[test]
fn an_equal_column_shares_the_earlier_ones_buffers_under_its_own_name() {
    let a = Column::new("a".into(), [Some(1.0), None, Some(-0.0)]);
    let b = shared_if_equal(
        Column::new("b".into(), [Some(1.0), None, Some(-0.0)]),
        [&a].into_iter(),
    );
    assert_eq!(b.name().as_str(), "b");
    assert_eq!(values_at(&b), values_at(&a), "not shared");
    assert!(b.f64().unwrap().iter().eq(a.f64().unwrap().iter()));
    // Equal as numbers but not bit for bit, nulls elsewhere, another
    // length or type: kept apart.
    for other in [
        Column::new("c".into(), [Some(1.0), None, Some(0.0)]),
        Column::new("c".into(), [Some(1.0), Some(0.0), None]),
        Column::new("c".into(), [Some(1.0), None]),
    ] {
        let kept = shared_if_equal(other.clone(), [&a].into_iter());
        assert_ne!(values_at(&kept), values_at(&a));
        assert_eq!(values_at(&kept), values_at(&other));
    }
    let nan = Column::new("n".into(), [f64::NAN, 1.0]);
    let other_nan = Column::new("m".into(), [-f64::NAN, 1.0]);
    let kept = shared_if_equal(other_nan.clone(), [&nan].into_iter());
    assert_eq!(values_at(&kept), values_at(&other_nan));
    let counts = Column::new("n1".into(), [1u32, 0, 1]);
    let same = shared_if_equal(
        Column::new("n2".into(), [1u32, 0, 1]),
        [&counts].into_iter(),
    );
    assert_eq!(same.name().as_str(), "n2");
    assert_eq!(
        same.u32()
            .unwrap()
            .downcast_iter()
            .next()
            .unwrap()
            .values()
            .as_ptr(),
        counts
            .u32()
            .unwrap()
            .downcast_iter()
            .next()
            .unwrap()
            .values()
            .as_ptr()
    );
}

#[test]
fn groups_of_one_run_have_their_value_as_mean_median_min_and_max_and_share_them() {
    let runs = frame(&[
        row("a", 1.0, 0, "ok", Some(0.25)),
        row("a", 2.0, 0, "ok", Some(-0.0)),
        row("b", 1.0, 0, "diverged", None),
        row("b", 2.0, 0, "ok", Some(3.5)),
    ]);
    let summary = by_default(&runs);
    // The mean of the one value -0.0 is +0.0 (a sum from 0.0), its median,
    // min and max -0.0: bit for bit the mean is another column.
    let bits = |values: [Option<f64>; 4]| values.map(|v| v.map(f64::to_bits));
    for (stat, expected) in [
        ("mean", [Some(0.25), Some(0.0), None, Some(3.5)]),
        ("median", [Some(0.25), Some(-0.0), None, Some(3.5)]),
        ("min", [Some(0.25), Some(-0.0), None, Some(3.5)]),
        ("max", [Some(0.25), Some(-0.0), None, Some(3.5)]),
    ] {
        let column = format!("rms_position_error_{stat}");
        let got = [0, 1, 2, 3].map(|g| f(&summary, &column, g));
        assert_eq!(bits(got), bits(expected), "{column}");
    }
    let at = |stat: &str| {
        values_at(
            summary
                .column(&format!("rms_position_error_{stat}"))
                .unwrap(),
        )
    };
    assert_ne!(at("mean"), at("median"), "-0.0 and 0.0 shared");
    assert_eq!(at("min"), at("median"), "min not shared");
    assert_eq!(at("max"), at("median"), "max not shared");
    // The std of one value is null in every group: one null column.
    let std = summary.column("rms_position_error_std").unwrap();
    assert_eq!(std.null_count(), 4);
    // The metrics' `n` (1, 1, 0, 1 for both: `row` gives the effort the
    // rms value) are one column too.
    let n = |m: &str| {
        let c = summary
            .column(&format!("{m}_n"))
            .unwrap()
            .u32()
            .unwrap()
            .clone();
        (
            c.iter().collect::<Vec<_>>(),
            c.downcast_iter().next().unwrap().values().as_ptr(),
        )
    };
    let (rms, at) = n("rms_position_error");
    assert_eq!(rms, [Some(1), Some(1), Some(0), Some(1)]);
    assert_eq!(n("control_effort"), (rms, at));
}
