//! `neurointerface plan EXPERIMENT.yaml [--set KEY=VALUE]...`: the expanded
//! runs as a table; nothing runs.

use std::process::ExitCode;

use neurointerface::experiment::Plan;
use neurointerface::output::value_text;

use super::CommandError;
use crate::cli::PlanArgs;

/// A table cell for an axis value: `-` where the axis does not apply.
fn show_value(value: Option<&serde_json::Value>) -> String {
    value.and_then(value_text).unwrap_or_else(|| "-".into())
}

/// `18 cells, 2 excluded, 3 merged as duplicates, 13 distinct runs`.
pub fn counts(plan: &Plan) -> String {
    let kept = plan.cells - plan.excluded;
    format!(
        "{} cell{}, {} excluded, {} merged as duplicates, {} distinct run{}",
        plan.cells,
        if plan.cells == 1 { "" } else { "s" },
        plan.excluded,
        kept - plan.runs.len(),
        plan.runs.len(),
        if plan.runs.len() == 1 { "" } else { "s" }
    )
}

/// The plan as an aligned text table: run index, run id, variant, axes, cells.
pub fn table(plan: &Plan) -> String {
    let mut header = vec!["run".to_string(), "run_id".to_string()];
    if plan.has_variants() {
        header.push("variant".into());
    }
    header.extend(plan.axis_names.iter().cloned());
    header.push("cells".into());
    let rows: Vec<Vec<String>> = plan
        .runs
        .iter()
        .map(|run| {
            let mut row = vec![run.index.to_string(), run.id.clone()];
            if plan.has_variants() {
                row.push(run.variant.clone().unwrap_or_default());
            }
            row.extend(run.axes.iter().map(|v| show_value(v.as_deref())));
            row.push(
                run.cells
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
            );
            row
        })
        .collect();
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            rows.iter()
                .map(|r| r[c].chars().count())
                .chain([header[c].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| {
        cells
            .iter()
            .zip(&widths)
            // Padded by hand: a `{:<w$}` width above 65,535 panics.
            .map(|(cell, w)| {
                let pad = w.saturating_sub(cell.chars().count());
                let mut padded = String::with_capacity(cell.len() + pad);
                padded.push_str(cell);
                padded.extend(std::iter::repeat_n(' ', pad));
                padded
            })
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_string()
    };
    let mut out = line(&header);
    for row in &rows {
        out.push('\n');
        out.push_str(&line(row));
    }
    out
}

/// A warning on standard error for each variant whose runs are all
/// another's (it is analysed under its own name, but compares nothing new).
pub fn warn_identical_variants(plan: &Plan) {
    for (b, a) in plan.identical_variants() {
        errln!(
            "warning: variant `{b}` has the same runs as `{a}`: its settings resolve to the \
             same configurations in every cell"
        );
    }
}

/// Run the command.
pub fn run(args: &PlanArgs) -> Result<ExitCode, CommandError> {
    let plan = super::progress::load_plan(
        &args.experiment,
        &args.set,
        super::progress::ProgressMode::Auto,
    )?;
    warn_identical_variants(&plan);
    outln!("{}: {}", plan.name(), counts(&plan));
    if let Some(search) = plan.search() {
        let searches =
            (plan.cells - plan.excluded) / plan.replicates().unwrap_or(1).max(1) as usize;
        outln!(
            "search: `{}` by {}, {} keys, at most {} runs for each of {} variant × cell searches, then {} held-out replicates per winner (`tune`)",
            search.objective,
            search.method.name(),
            search.keys.len(),
            search.budget,
            searches,
            search.holdout.count
        );
    }
    outln!();
    outln!("{}", table(&plan));
    Ok(ExitCode::SUCCESS)
}
