//! `neurointerface compare RESULTS BASELINE`: the regression gate. Exit 0
//! when nothing regressed, 1 when something did (or a run or metric went
//! missing, unless `--allow-missing`; or the baseline is of another model
//! version), 2 on bad input (a table that cannot be read or used, an empty
//! baseline without `--allow-empty`, a bad rule or tolerance).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use neurointerface::output::compare::classify::compare;
use neurointerface::output::compare::render::{self, Context};
use neurointerface::output::compare::rules::{
    RulePatch, RuleSet, Source, load_rules_file, parse_rule_arg, parse_rules_text,
};
use neurointerface::output::compare::{
    RunsTable, load_runs_table, replace_baseline, runs_table_path,
};

use super::{EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::cli::{CompareArgs, CompareFormat};

/// Run the command.
pub fn run(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    match gate(args) {
        Ok(code) => Ok(code),
        Err(GateError::Input(message)) => {
            errln!("error: {message}");
            Ok(ExitCode::from(EXIT_BAD_INPUT))
        }
        Err(GateError::Output(error)) => Err(error),
    }
}

/// Why the gate could not judge: bad input (exit status 2), or standard
/// output failing (an error, exit status 1).
enum GateError {
    Input(String),
    Output(anyhow::Error),
}

impl From<String> for GateError {
    fn from(message: String) -> Self {
        Self::Input(message)
    }
}

impl From<anyhow::Error> for GateError {
    fn from(error: anyhow::Error) -> Self {
        Self::Output(error)
    }
}

/// The directory of the results (where `experiment.yaml` is).
fn results_dir(results: &Path) -> PathBuf {
    if results.is_dir() {
        results.to_path_buf()
    } else {
        results
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }
}

/// Rules in their order of precedence (lowest first): defaults, the
/// experiment's `regression:`, the rules file, `--rtol`/`--atol`, `--rule`.
fn rules(args: &CompareArgs) -> Result<RuleSet, String> {
    for (name, value) in [("--rtol", args.rtol), ("--atol", args.atol)] {
        if let Some(v) = value
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(format!("{name} must be a finite number >= 0 (got {v})"));
        }
    }
    if args.strict {
        if !args.rules.is_empty() || args.rules_file.is_some() {
            return Err(
                "--strict judges every metric by one tolerance (--rtol, --atol); \
                 it takes no --rule or --rules"
                    .into(),
            );
        }
        return Ok(RuleSet::strict(
            args.rtol.unwrap_or(1e-9),
            args.atol.unwrap_or(0.0),
        ));
    }
    let mut set = RuleSet::default();
    let experiment = args.experiment.clone().or_else(|| {
        Some(results_dir(&args.results).join("experiment.yaml")).filter(|p| p.is_file())
    });
    if let Some(path) = experiment {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read the experiment file {file}: {e}"))?;
        let layer = parse_rules_text(&text, &file, "regression").map_err(|e| e.to_string())?;
        set.apply(&layer, Source::Experiment);
    }
    if let Some(path) = &args.rules_file {
        let layer = load_rules_file(path).map_err(|e| e.to_string())?;
        set.apply(&layer, Source::File);
    }
    set.apply_to_all(
        RulePatch {
            gate: None,
            rtol: args.rtol,
            atol: args.atol,
        },
        Source::CommandLine,
    );
    let mut layer = Vec::new();
    for text in &args.rules {
        layer.push(parse_rule_arg(text).map_err(|e| format!("--rule {e}"))?);
    }
    set.apply(&layer, Source::CommandLine);
    Ok(set)
}

fn gate(args: &CompareArgs) -> Result<ExitCode, GateError> {
    let rules = rules(args)?;
    let current = load_runs_table(&args.results).map_err(|e| e.to_string())?;
    let baseline_file = runs_table_path(&args.baseline);
    if args.accept && !baseline_file.exists() {
        outln!(
            "no baseline at {} yet: nothing to compare",
            args.baseline.display()
        );
        return Ok(accept(&current, &args.baseline));
    }
    let baseline = load_runs_table(&args.baseline).map_err(|e| e.to_string())?;
    if baseline.runs.is_empty() && !args.allow_empty {
        return Err(format!(
            "the baseline {} has no runs, so it cannot vouch for anything \
             (--allow-empty accepts that)",
            baseline.path.display()
        )
        .into());
    }
    let comparison = compare(&current, &baseline, &rules, args.strict);
    let results_name = args.results.display().to_string();
    let baseline_name = args.baseline.display().to_string();
    let ctx = Context {
        results: &results_name,
        baseline: &baseline_name,
        rules: &rules,
        allow_missing: args.allow_missing,
        strict: args.strict,
    };
    match args.format {
        CompareFormat::Text => out!("{}", render::text(&comparison, &ctx)),
        CompareFormat::Markdown => out!("{}", render::markdown(&comparison, &ctx)),
        CompareFormat::Json => outln!("{:#}", render::json(&comparison, &ctx)),
    }
    if args.accept {
        if !comparison.failed_runs.is_empty() {
            errln!(
                "not accepted: {} run(s) failed in the results ({}); a baseline must not \
                 record failures",
                comparison.failed_runs.len(),
                comparison.failed_runs.join(", ")
            );
            return Ok(ExitCode::from(EXIT_FAILURE));
        }
        return Ok(accept(&current, &args.baseline));
    }
    Ok(if comparison.fails(args.allow_missing) {
        ExitCode::from(EXIT_FAILURE)
    } else {
        ExitCode::SUCCESS
    })
}

/// Copy the results' runs.parquet over the baseline (a directory gets
/// `runs.parquet` inside; a path not there yet is a directory unless it
/// ends in `.parquet`). A failed run, or a file that cannot be written, is
/// exit status 1 and leaves the baseline as it was.
fn accept(current: &RunsTable, baseline: &Path) -> ExitCode {
    if current.runs.iter().any(|r| r.status == "failed") {
        errln!("not accepted: a run failed in the results; a baseline must not record failures");
        return ExitCode::from(EXIT_FAILURE);
    }
    let target = if baseline.is_dir()
        || (!baseline.exists() && baseline.extension().is_none_or(|e| e != "parquet"))
    {
        baseline.join("runs.parquet")
    } else {
        baseline.to_path_buf()
    };
    let copied = (|| -> Result<(), String> {
        let bytes = std::fs::read(&current.path)
            .map_err(|e| format!("cannot read {}: {e}", current.path.display()))?;
        if let Some(dir) = target.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        replace_baseline(&target, &bytes)
            .map_err(|e| format!("cannot write {}: {e}", target.display()))
    })();
    match copied {
        Ok(()) => {
            errln!(
                "baseline updated: {} copied to {}",
                current.path.display(),
                target.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            errln!("error: not accepted: {e}");
            ExitCode::from(EXIT_FAILURE)
        }
    }
}
