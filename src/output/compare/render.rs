//! A comparison as text (a terminal, a CI log), markdown (a pull-request
//! comment: a table of what moved, one line for the rest) or JSON.

use std::fmt::Write as _;

use serde_json::{Map, Value as J, json};

use super::classify::{BaselineComparison, Class, Finding, Subject};
use super::rules::{RuleSet, Source, short};

/// What a rendering says besides the comparison itself.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// The results table, as the user named it.
    pub results: &'a str,
    /// The baseline table, as the user named it.
    pub baseline: &'a str,
    /// The rules the values were judged by.
    pub rules: &'a RuleSet,
    /// Missing runs and metrics do not fail the gate.
    pub allow_missing: bool,
    /// `--strict`: every change fails.
    pub strict: bool,
}

/// `d` significant digits; scientific outside [10⁻³, 10⁶); `inf`, `-inf`, `NaN`.
pub fn significant(v: f64, d: usize) -> String {
    let d = d.max(1);
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else if v == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&v.abs()) {
        let decimals = (d as i32 - 1 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.prec$e}", prec = d - 1)
    }
}

fn signed(v: f64, d: usize) -> String {
    let s = significant(v, d);
    if v > 0.0 { format!("+{s}") } else { s }
}

/// Δ = now − base and Δ % = 100 Δ / |base|, where both are defined.
pub fn delta(baseline: Option<f64>, current: Option<f64>) -> (Option<f64>, Option<f64>) {
    match (baseline, current) {
        (Some(b), Some(n)) if b.is_finite() && n.is_finite() => {
            let d = n - b;
            (Some(d), (b != 0.0).then(|| 100.0 * d / b.abs()))
        }
        _ => (None, None),
    }
}

fn value_text(v: Option<f64>) -> String {
    v.map_or_else(|| "null".into(), |v| significant(v, 6))
}

/// The one line for a stale baseline.
pub fn stale_line(baseline: u32, current: u32) -> String {
    format!(
        "baseline made with MODEL_VERSION {baseline}, results with {current}: refresh the baseline \
         (neurointerface compare RESULTS BASELINE --accept)"
    )
}

/// Run counts in one line.
pub fn summary_line(c: &BaselineComparison) -> String {
    let n = c.counts();
    format!(
        "{} baseline runs: {} unchanged, {} regressed, {} improved, {} changed (info only), \
         {} missing; {} new runs only in the results",
        c.baseline_runs, n.unchanged, n.regressed, n.improved, n.changed, n.missing, n.new
    )
}

fn verdict(c: &BaselineComparison, ctx: &Context<'_>) -> String {
    if let Some((b, n)) = c.versions.stale() {
        return format!("FAIL: {}", stale_line(b, n));
    }
    let n = c.counts();
    let mut reasons = Vec::new();
    if n.regressed > 0 {
        reasons.push(format!("{} regressed", plural(n.regressed, "run")));
    }
    if n.missing > 0 {
        reasons.push(format!(
            "{} missing{}",
            plural(n.missing, "run"),
            if ctx.allow_missing { " (allowed)" } else { "" }
        ));
    }
    if c.fails(ctx.allow_missing) {
        format!("FAIL: {}", reasons.join(", "))
    } else if reasons.is_empty() {
        "PASS: nothing regressed".into()
    } else {
        format!("PASS: nothing regressed; {}", reasons.join(", "))
    }
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}

fn label(axes: &[(String, String)]) -> String {
    axes.iter()
        .map(|(name, value)| {
            if name == "variant" {
                value.clone()
            } else {
                format!("{}={value}", name.rsplit('.').next().unwrap_or(name))
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The cells (what, baseline, now) of a finding.
fn cells(f: &Finding) -> (String, String, String) {
    match &f.subject {
        Subject::Run if f.class == Class::Missing => {
            ("run".into(), "present".into(), "absent".into())
        }
        Subject::Run => ("run".into(), "absent".into(), "present".into()),
        Subject::Status { baseline, current } => {
            ("status".into(), baseline.clone(), current.clone())
        }
        Subject::Metric {
            name,
            baseline,
            current,
            ..
        } => (
            name.to_string(),
            value_text(*baseline),
            value_text(*current),
        ),
    }
}

fn delta_cells(f: &Finding) -> (String, String) {
    match &f.subject {
        Subject::Metric {
            baseline, current, ..
        } => {
            let (d, p) = delta(*baseline, *current);
            (
                d.map_or_else(|| "-".into(), |d| signed(d, 3)),
                p.map_or_else(|| "-".into(), |p| format!("{} %", signed(p, 3))),
            )
        }
        _ => ("-".into(), "-".into()),
    }
}

/// Findings worst first, keeping run order within a class.
fn sorted(c: &BaselineComparison) -> Vec<&Finding> {
    let mut f: Vec<&Finding> = c.findings.iter().collect();
    f.sort_by_key(|f| f.class);
    f
}

fn non_default_rules(rules: &RuleSet) -> Vec<String> {
    rules
        .iter()
        .filter(|(_, _, s)| *s != Source::Default)
        .map(|(q, r, s)| format!("{q} ({r}; {})", s.as_str()))
        .collect()
}

/// Plain text: one line per finding (worst first), the counts, the verdict.
pub fn text(c: &BaselineComparison, ctx: &Context<'_>) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{} against the baseline {}", ctx.results, ctx.baseline);
    if let Some((b, n)) = c.versions.stale() {
        let _ = writeln!(out, "{}", stale_line(b, n));
        let _ = writeln!(out, "{}", verdict(c, ctx));
        return out;
    }
    for f in sorted(c) {
        let (what, base, now) = cells(f);
        let (d, p) = delta_cells(f);
        let mut line = format!("{:<11}  {}", f.class.as_str(), f.run_id);
        let l = label(&f.axes);
        if !l.is_empty() {
            let _ = write!(line, "  [{l}]");
        }
        let _ = write!(line, "  {what}: {base} -> {now}");
        if d != "-" {
            let _ = write!(line, "  Δ {d}");
            if p != "-" {
                let _ = write!(line, " ({p})");
            }
        }
        if let Subject::Metric { rule, .. } = &f.subject {
            let _ = write!(line, "  (rule: {rule})");
        }
        let _ = writeln!(out, "{line}");
    }
    let rules = non_default_rules(ctx.rules);
    if !rules.is_empty() && !ctx.strict {
        let _ = writeln!(out, "rules other than the defaults: {}", rules.join(", "));
    }
    if ctx.strict {
        let rule = ctx.rules.get("rms_position_error");
        let _ = writeln!(
            out,
            "strict: any change fails (rtol {}, atol {})",
            short(rule.rtol),
            short(rule.atol)
        );
    }
    let _ = writeln!(out, "{}", summary_line(c));
    let _ = writeln!(out, "{}", verdict(c, ctx));
    out
}

fn md_cell(s: &str) -> String {
    crate::output::markdown_text(s)
}

/// Markdown for a pull request: the verdict, a table of every finding
/// (run id, axis values, metric, baseline, now, Δ, Δ %), one line for the
/// unchanged runs, and the rules in a folded section.
pub fn markdown(c: &BaselineComparison, ctx: &Context<'_>) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "### Regression check: {}\n", verdict(c, ctx));
    let version = match (c.versions.baseline, c.versions.current) {
        (Some(b), Some(n)) if b == n => format!(" (MODEL_VERSION {b})"),
        _ => String::new(),
    };
    let _ = writeln!(
        md,
        "`{}` against the baseline `{}`{version}.\n",
        ctx.results, ctx.baseline
    );
    if let Some((b, n)) = c.versions.stale() {
        let _ = writeln!(md, "{}", stale_line(b, n));
        return md;
    }
    let all = sorted(c);
    // A long list shows its worst TABLE_ROW_LIMIT findings (issue 24 §4).
    let findings: Vec<_> = all
        .iter()
        .copied()
        .take(crate::output::text::TABLE_ROW_LIMIT)
        .collect();
    if !findings.is_empty() {
        // One column per axis, in order of first appearance.
        let mut axes: Vec<&str> = Vec::new();
        for f in &findings {
            for (name, _) in &f.axes {
                if !axes.contains(&name.as_str()) {
                    axes.push(name);
                }
            }
        }
        let mut header = vec!["change".to_string(), "run".to_string()];
        header.extend(axes.iter().map(|a| format!("`{a}`")));
        header.extend(
            ["metric", "baseline", "now", "Δ", "Δ %"]
                .iter()
                .map(|s| s.to_string()),
        );
        let _ = writeln!(md, "| {} |", header.join(" | "));
        let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
        for &f in &findings {
            let (what, base, now) = cells(f);
            let (d, p) = delta_cells(f);
            let class = match f.class {
                Class::Regression | Class::Missing => format!("**{}**", f.class.as_str()),
                other => other.as_str().to_string(),
            };
            let mut row = vec![class, format!("`{}`", f.run_id)];
            for axis in &axes {
                let v = f
                    .axes
                    .iter()
                    .find(|(n, _)| n == axis)
                    .map_or("-", |(_, v)| v.as_str());
                row.push(md_cell(v));
            }
            row.extend([format!("`{what}`"), base, now, d, p]);
            let _ = writeln!(md, "| {} |", row.join(" | "));
        }
        if all.len() > findings.len() {
            let _ = writeln!(
                md,
                "\nThe first {} of {} findings, worst first; `--format text` or `--format json` lists every one.",
                findings.len(),
                all.len()
            );
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "{}.\n", summary_line(c));
    let _ = writeln!(md, "<details><summary>Rules</summary>\n");
    if ctx.strict {
        let _ = writeln!(md, "`--strict`: any change beyond the tolerance fails.\n");
    }
    let _ = writeln!(md, "| metric | direction | rtol | atol | from |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for (q, r, s) in ctx.rules.iter() {
        let _ = writeln!(
            md,
            "| `{q}` | {} | {} | {} | {} |",
            r.gate.as_str(),
            short(r.rtol),
            short(r.atol),
            s.as_str()
        );
    }
    let _ = writeln!(md, "\n</details>");
    md
}

/// A number, or its name when not finite (JSON has no ∞ or NaN).
fn number(v: Option<f64>) -> J {
    match v {
        None => J::Null,
        Some(v) if v.is_finite() => json!(v),
        Some(v) => J::String(significant(v, 1)),
    }
}

/// JSON for machines: verdict, versions, counts, every finding, every rule.
pub fn json(c: &BaselineComparison, ctx: &Context<'_>) -> J {
    let n = c.counts();
    let findings: Vec<J> = c
        .findings
        .iter()
        .map(|f| {
            let axes: Map<String, J> = f
                .axes
                .iter()
                .map(|(k, v)| (k.clone(), J::String(v.clone())))
                .collect();
            let mut o = json!({
                "run_id": f.run_id,
                "axes": axes,
                "class": f.class.as_str(),
            });
            let (subject, baseline, current, rule, d, p) = match &f.subject {
                Subject::Run => (
                    "run".to_string(),
                    J::Bool(f.class == Class::Missing),
                    J::Bool(f.class != Class::Missing),
                    J::Null,
                    None,
                    None,
                ),
                Subject::Status { baseline, current } => (
                    "status".to_string(),
                    J::String(baseline.clone()),
                    J::String(current.clone()),
                    J::Null,
                    None,
                    None,
                ),
                Subject::Metric {
                    name,
                    baseline,
                    current,
                    rule,
                } => {
                    let (d, p) = delta(*baseline, *current);
                    (
                        name.to_string(),
                        number(*baseline),
                        number(*current),
                        json!({"direction": rule.gate.as_str(), "rtol": rule.rtol, "atol": rule.atol}),
                        d,
                        p,
                    )
                }
            };
            o["subject"] = J::String(subject);
            o["baseline"] = baseline;
            o["current"] = current;
            o["delta"] = number(d);
            o["delta_percent"] = number(p);
            o["rule"] = rule;
            o
        })
        .collect();
    let rules: Map<String, J> = ctx
        .rules
        .iter()
        .map(|(q, r, s)| {
            (
                q.to_string(),
                json!({"direction": r.gate.as_str(), "rtol": r.rtol, "atol": r.atol, "source": s.as_str()}),
            )
        })
        .collect();
    json!({
        "results": ctx.results,
        "baseline": ctx.baseline,
        "pass": !c.fails(ctx.allow_missing),
        "verdict": verdict(c, ctx),
        "strict": ctx.strict,
        "allow_missing": ctx.allow_missing,
        "model_version": {"baseline": c.versions.baseline, "results": c.versions.current},
        "stale_baseline": c.versions.stale().is_some(),
        "runs": {
            "baseline": c.baseline_runs,
            "unchanged": n.unchanged,
            "regressed": n.regressed,
            "improved": n.improved,
            "changed": n.changed,
            "missing": n.missing,
            "new": n.new,
        },
        "findings": findings,
        "rules": rules,
    })
}

#[cfg(test)]
mod tests {
    use super::super::classify::Versions;
    use super::super::rules::{Gate, Rule};
    use super::*;

    #[test]
    fn numbers_keep_six_significant_digits() {
        assert_eq!(significant(0.0123456789, 6), "0.0123457");
        assert_eq!(significant(123.456789, 6), "123.457");
        assert_eq!(significant(1.5e-7, 3), "1.50e-7");
        assert_eq!(significant(2.5e7, 3), "2.50e7");
        assert_eq!(significant(0.0, 6), "0");
        assert_eq!(significant(f64::NEG_INFINITY, 6), "-inf");
        assert_eq!(significant(f64::NAN, 6), "NaN");
        assert_eq!(signed(0.25, 3), "+0.250");
        assert_eq!(signed(-0.25, 3), "-0.250");
    }

    #[test]
    fn delta_is_absolute_and_relative_to_the_baseline() {
        assert_eq!(delta(Some(2.0), Some(2.5)), (Some(0.5), Some(25.0)));
        assert_eq!(delta(Some(-2.0), Some(-2.5)), (Some(-0.5), Some(-25.0)));
        assert_eq!(delta(Some(0.0), Some(1.0)), (Some(1.0), None));
        assert_eq!(delta(Some(f64::INFINITY), Some(1.0)), (None, None));
        assert_eq!(delta(None, Some(1.0)), (None, None));
    }

    fn sample() -> BaselineComparison {
        let rule = Rule {
            gate: Gate::LOWER,
            rtol: 1e-3,
            atol: 1e-9,
        };
        let axes = vec![
            ("variant".to_string(), "ff|pd".to_string()),
            (
                "disturbance.mass_change.factor".to_string(),
                "2".to_string(),
            ),
        ];
        BaselineComparison {
            findings: vec![
                Finding {
                    run_id: "aaaa".into(),
                    axes: axes.clone(),
                    class: Class::Improvement,
                    subject: Subject::Metric {
                        name: "rms_position_error",
                        baseline: Some(0.02),
                        current: Some(0.01),
                        rule,
                    },
                },
                Finding {
                    run_id: "bbbb".into(),
                    axes: axes.clone(),
                    class: Class::Regression,
                    subject: Subject::Metric {
                        name: "max_position_error",
                        baseline: Some(0.1),
                        current: Some(f64::INFINITY),
                        rule,
                    },
                },
                Finding {
                    run_id: "cccc".into(),
                    axes: vec![],
                    class: Class::Missing,
                    subject: Subject::Run,
                },
            ],
            baseline_runs: 5,
            unchanged_runs: 2,
            versions: Versions {
                baseline: Some(1),
                current: Some(1),
            },
            failed_runs: vec![],
        }
    }

    fn ctx(rules: &RuleSet) -> Context<'_> {
        Context {
            results: "new",
            baseline: "old",
            rules,
            allow_missing: false,
            strict: false,
        }
    }

    #[test]
    fn markdown_lists_findings_worst_first_with_axis_columns() {
        let rules = RuleSet::default();
        let md = markdown(&sample(), &ctx(&rules));
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(
            lines[0],
            "### Regression check: FAIL: 1 run regressed, 1 run missing"
        );
        assert_eq!(
            lines[2],
            "`new` against the baseline `old` (MODEL_VERSION 1)."
        );
        assert_eq!(
            lines[4],
            "| change | run | `variant` | `disturbance.mass_change.factor` | metric | baseline | now | Δ | Δ % |"
        );
        assert_eq!(
            lines[6],
            "| **regression** | `bbbb` | ff\\|pd | 2 | `max_position_error` | 0.100000 | inf | - | - |"
        );
        assert_eq!(
            lines[7],
            "| **missing** | `cccc` | - | - | `run` | present | absent | - | - |"
        );
        assert_eq!(
            lines[8],
            "| improvement | `aaaa` | ff\\|pd | 2 | `rms_position_error` | 0.0200000 | 0.0100000 | -0.0100 | -50.0 % |"
        );
        assert_eq!(
            lines[10],
            "5 baseline runs: 2 unchanged, 1 regressed, 1 improved, 0 changed (info only), 1 missing; 0 new runs only in the results."
        );
        assert!(
            md.contains("| `control_effort` | info | 1e-3 | 1e-9 | default |"),
            "{md}"
        );
    }

    #[test]
    fn a_long_markdown_list_shows_its_worst_findings_and_says_so() {
        let rules = RuleSet::default();
        let mut c = sample();
        let improvement = c.findings[0].clone();
        for k in 0..200 {
            let mut f = improvement.clone();
            f.run_id = format!("i{k:03}");
            c.findings.push(f);
        }
        let md = markdown(&c, &ctx(&rules));
        let rows = md
            .lines()
            .filter(|l| l.starts_with("| ") && l.contains('`'))
            .count();
        // 50 finding rows (plus the rules table's rows, which hold backticks too).
        let findings = md
            .lines()
            .filter(|l| l.starts_with("| **") || l.starts_with("| improvement"))
            .count();
        assert_eq!(findings, crate::output::text::TABLE_ROW_LIMIT, "{md}");
        assert!(rows >= findings);
        // The regression and the missing run come first.
        assert!(md.contains("| **regression** | `bbbb`"), "{md}");
        assert!(
            md.contains("The first 50 of 203 findings, worst first"),
            "{md}"
        );
        // Text and JSON keep every one.
        assert_eq!(
            json(&c, &ctx(&rules))["findings"].as_array().unwrap().len(),
            203
        );
    }

    #[test]
    fn a_stale_baseline_is_one_line_in_every_format() {
        let rules = RuleSet::default();
        let mut c = sample();
        c.versions = Versions {
            baseline: Some(1),
            current: Some(2),
        };
        let line = "baseline made with MODEL_VERSION 1, results with 2: refresh the baseline";
        let t = text(&c, &ctx(&rules));
        assert!(t.contains(line), "{t}");
        assert!(!t.contains("bbbb"), "{t}");
        assert!(markdown(&c, &ctx(&rules)).contains(line));
        let j = json(&c, &ctx(&rules));
        assert_eq!(j["stale_baseline"], J::Bool(true));
        assert_eq!(j["pass"], J::Bool(false));
    }

    #[test]
    fn json_spells_non_finite_values_and_counts_runs() {
        let rules = RuleSet::default();
        let j = json(&sample(), &ctx(&rules));
        assert_eq!(j["findings"][1]["current"], J::String("inf".into()));
        assert_eq!(j["findings"][1]["delta"], J::Null);
        assert_eq!(j["findings"][0]["delta_percent"], json!(-50.0));
        assert_eq!(j["findings"][0]["axes"]["variant"], json!("ff|pd"));
        assert_eq!(j["runs"]["regressed"], json!(1));
        assert_eq!(j["rules"]["control_effort"]["direction"], json!("info"));
        let mut allowed = ctx(&rules);
        allowed.allow_missing = true;
        assert_eq!(json(&sample(), &allowed)["pass"], J::Bool(false));
    }
}
