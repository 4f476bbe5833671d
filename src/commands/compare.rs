//! `neurointerface compare RESULTS BASELINE`: the regression gate. Exit 0
//! when nothing regressed, 1 when something did (or a run or metric went
//! missing, unless `--allow-missing`; or the baseline is of another model
//! version), 2 on bad input (a table that cannot be read or used, an empty
//! baseline without `--allow-empty`, a bad rule or tolerance).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use neurointerface::output::compare::classify::compare;
use neurointerface::output::compare::render::{self, Context};
use neurointerface::output::compare::rules::{
    RulePatch, RuleSet, Source, load_rules_file, parse_rule_arg, parse_rules_text,
};
use neurointerface::output::compare::{RunsTable, load_runs_table, replace_baseline};
use neurointerface::results::{Layout, baseline_table, results_dir_of, runs_table_in};

use super::error::{Classify, CommandError, EXIT_FAILURE, Kind};
use crate::cli::{CompareArgs, CompareFormat};

/// Bad input of the gate's own (the tables and the rules files have
/// errors of their own): exit status 2.
#[derive(Debug, thiserror::Error)]
enum InputError {
    /// `--rtol` or `--atol` out of range.
    #[error("{flag} must be a finite number >= 0 (got {value})")]
    Tolerance { flag: &'static str, value: f64 },
    /// `--strict` with rules.
    #[error(
        "--strict judges every metric by one tolerance (--rtol, --atol); \
         it takes no --rule or --rules"
    )]
    StrictWithRules,
    /// The experiment file of the results cannot be read.
    #[error("cannot read the experiment file {}: {source}", path.display())]
    Experiment {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A `--rule` that does not parse (the rules' own message).
    #[error("--rule {0}")]
    Rule(String),
    /// An empty baseline without `--allow-empty`.
    #[error(
        "the baseline {} has no runs, so it cannot vouch for anything \
         (--allow-empty accepts that)",
        path.display()
    )]
    EmptyBaseline { path: PathBuf },
}

impl Classify for InputError {
    fn kind(&self) -> Kind {
        Kind::BadInput
    }
}

/// Run the command.
pub fn run(args: &CompareArgs) -> Result<ExitCode, CommandError> {
    let rules = rules(args)?;
    let current = load_verified(&args.results, args.allow_unverified)?;
    let baseline_file = runs_table_in(&args.baseline);
    if args.accept && !baseline_file.exists() {
        outln!(
            "no baseline at {} yet: nothing to compare",
            args.baseline.display()
        );
        return Ok(accept(&current, &args.baseline));
    }
    let baseline = load_verified(&args.baseline, args.allow_unverified)?;
    if baseline.runs.is_empty() && !args.allow_empty {
        return Err(InputError::EmptyBaseline {
            path: baseline.path.clone(),
        }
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

/// The runs table at `path`, checked against the records it was built from
/// (a stale or edited one is rebuilt from them) or, with none beside it,
/// against its own digest. A file that is no runs table at all (a
/// trajectory, missing columns) is told as such rather than as untrusted.
fn load_verified(path: &Path, allow_unverified: bool) -> Result<RunsTable, CommandError> {
    match super::tables::check_results_path(path, allow_unverified) {
        Ok(()) => Ok(load_runs_table(path)?),
        Err(untrusted) => match load_runs_table(path) {
            Err(unusable) => Err(unusable.into()),
            Ok(_) => Err(untrusted),
        },
    }
}

/// Rules in their order of precedence (lowest first): defaults, the
/// experiment's `regression:`, the rules file, `--rtol`/`--atol`, `--rule`.
fn rules(args: &CompareArgs) -> Result<RuleSet, CommandError> {
    for (flag, value) in [("--rtol", args.rtol), ("--atol", args.atol)] {
        if let Some(value) = value
            && !(value.is_finite() && value >= 0.0)
        {
            return Err(InputError::Tolerance { flag, value }.into());
        }
    }
    if args.strict {
        if !args.rules.is_empty() || args.rules_file.is_some() {
            return Err(InputError::StrictWithRules.into());
        }
        return Ok(RuleSet::strict(
            args.rtol.unwrap_or(1e-9),
            args.atol.unwrap_or(0.0),
        ));
    }
    let mut set = RuleSet::default();
    let experiment = args.experiment.clone().or_else(|| {
        Some(Layout::new(results_dir_of(&args.results)).experiment_file()).filter(|p| p.is_file())
    });
    if let Some(path) = experiment {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(&path)
            .map_err(|source| InputError::Experiment { path, source })?;
        let layer = parse_rules_text(&text, &file, "regression")?;
        set.apply(&layer, Source::Experiment);
    }
    if let Some(path) = &args.rules_file {
        let layer = load_rules_file(path)?;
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
        layer.push(parse_rule_arg(text).map_err(|e| InputError::Rule(e.to_string()))?);
    }
    set.apply(&layer, Source::CommandLine);
    Ok(set)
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
    let target = baseline_table(baseline);
    let copied = (|| -> anyhow::Result<()> {
        let bytes = std::fs::read(&current.path)
            .with_context(|| format!("cannot read {}", current.path.display()))?;
        if let Some(dir) = target.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        replace_baseline(&target, &bytes)
            .with_context(|| format!("cannot write {}", target.display()))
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
            errln!("error: not accepted: {e:#}");
            ExitCode::from(EXIT_FAILURE)
        }
    }
}
