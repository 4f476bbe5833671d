//! Slurm batch scripts for a sharded experiment, as pure text.
//!
//! For an experiment `NAME` with results in `DIR/NAME/`, [`generate`] writes
//! (the caller saves them under `DIR/NAME/slurm/`):
//!
//! - `networks.sh` (only when some run has an NN feedforward): `run
//!   --networks-only`, which trains the networks the experiment needs into
//!   the shared cache `DIR/cache/nn/` once, so that no shard trains one;
//! - `shards-1.sh`, `shards-2.sh`, …: job arrays with one task per shard;
//!   task K runs `run EXPERIMENT --shard K/N --jobs $SLURM_CPUS_PER_TASK`.
//!   A cluster caps array indices at MaxArraySize − 1, so N shards become
//!   ⌈N / MaxArraySize⌉ arrays of at most MaxArraySize tasks each;
//! - `merge.sh`: `merge DIR/NAME`, which assembles `runs.parquet`;
//! - `submit.sh`: submits them in that order with `sbatch --parsable`, each
//!   array `--dependency=afterok:` on the network job, the merge job
//!   `afterok:` on every array (and `--kill-on-invalid-dep=yes`, so that a
//!   failed shard cancels the merge instead of leaving it pending forever).
//!
//! [`SubmitStep`] describes the same order for a caller that runs `sbatch`
//! itself; [`parse_scontrol_config`] reads the cluster's caps.

use std::fmt::Write as _;
use std::num::NonZeroU32;
use std::path::{Path, PathBuf};

/// Slurm's default MaxArraySize, used when neither the cluster nor the
/// user says otherwise: indices 0 to 1000.
pub const DEFAULT_MAX_ARRAY_SIZE: u32 = 1001;

/// What the scripts are generated from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlurmSetup {
    /// Experiment name: results go to `out/name/`.
    pub name: String,
    /// The `neurointerface` binary the jobs run (absolute path).
    pub binary: PathBuf,
    /// The experiment file the jobs run (absolute path; the resolved copy,
    /// so that editing the original after submission changes nothing).
    pub experiment: PathBuf,
    /// The results root `--out DIR` (absolute path).
    pub out: PathBuf,
    /// The experiment's results directory `DIR/NAME` (absolute path).
    pub results: PathBuf,
    /// Where the jobs' logs go, `DIR/NAME/slurm/logs` (absolute path).
    pub log_dir: PathBuf,
    /// The networks' shared cache, `DIR/cache` (absolute path).
    pub cache_dir: PathBuf,
    /// Number of shards N.
    pub shards: NonZeroU32,
    /// `--partition`, if any (default: the cluster's default partition).
    pub partition: Option<String>,
    /// `--time` of every job, if any (default: the partition's limit).
    pub time: Option<String>,
    /// `--cpus-per-task` of every job; each shard runs with that many threads.
    pub cpus_per_task: NonZeroU32,
    /// The cluster's MaxArraySize: an array's largest index is this − 1.
    pub max_array_size: NonZeroU32,
    /// Whether a network job must run first (some run has an NN feedforward).
    pub networks: bool,
}

/// One generated file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Script {
    /// File name within the slurm directory (`shards-1.sh`).
    pub file_name: String,
    /// Contents.
    pub text: String,
}

/// What a submitted job does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// `run --networks-only`.
    Networks,
    /// A job array running shards `first..=last` of N.
    Shards {
        /// First shard K of the array (task 0).
        first: u32,
        /// Last shard K of the array.
        last: u32,
    },
    /// `merge`.
    Merge,
}

/// One `sbatch` call of the submission, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SubmitStep {
    /// The script it submits (a [`Script::file_name`]).
    pub script: String,
    /// What the job does.
    pub kind: JobKind,
    /// Steps (indices into [`SlurmScripts::steps`], all earlier) whose jobs
    /// must succeed first (`--dependency=afterok:`).
    pub after: Vec<usize>,
}

/// The generated scripts and the order to submit them in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlurmScripts {
    /// Every file, `submit.sh` last.
    pub scripts: Vec<Script>,
    /// The submission, in order.
    pub steps: Vec<SubmitStep>,
    /// Directory of the job logs (`DIR/NAME/slurm/logs`); it must exist
    /// before submission, sbatch does not create it.
    pub log_dir: PathBuf,
}

/// Why scripts could not be generated, or a Slurm answer not read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SlurmError {
    /// A path that `#SBATCH` lines cannot carry.
    #[error(
        "{what} `{path}`: contains whitespace, a quote, a backslash or `%`, which #SBATCH lines \
         and Slurm's file-name patterns cannot carry; choose a path without them"
    )]
    Path {
        /// Which path.
        what: &'static str,
        /// The path.
        path: String,
    },
    /// A path the scripts cannot hold exactly: not valid UTF-8, or with a
    /// control character (a newline would end a comment or a command).
    #[error(
        "{what} `{path}`: {why}, which a batch script cannot hold exactly; \
         choose a path of printable UTF-8 text"
    )]
    ScriptPath {
        /// Which path.
        what: &'static str,
        /// The path, as printable text (control characters escaped).
        path: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// A bad `--time`.
    #[error(
        "--time `{0}`: expected minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS or UNLIMITED \
         (e.g. 30, 2:00:00, 1-12)"
    )]
    Time(String),
    /// A bad `--partition`.
    #[error(
        "--partition `{0}`: expected a partition name (letters, digits, `_`, `-`, `.`; a comma-separated list)"
    )]
    Partition(String),
    /// The cluster does not allow job arrays.
    #[error(
        "the cluster's MaxArraySize is 0, i.e. job arrays are disabled; ask the administrators or run the shards as separate jobs"
    )]
    ArraysDisabled,
    /// A value of `scontrol show config` that is not a number.
    #[error("scontrol show config: {key} = `{value}` is not a whole number")]
    ConfigValue {
        /// The key.
        key: &'static str,
        /// Its value.
        value: String,
    },
    /// `sbatch --parsable` printed no job id.
    #[error("sbatch printed `{0}`, not a job id")]
    JobId(String),
}

/// The caps `scontrol show config` reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClusterLimits {
    /// MaxArraySize: array indices go from 0 to this − 1 (0: no arrays).
    pub max_array_size: Option<u32>,
    /// MaxJobCount: jobs the controller holds at once. A pending array
    /// counts as one job until its tasks start, so this rarely binds.
    pub max_job_count: Option<u32>,
}

/// Reads MaxArraySize and MaxJobCount from the text of `scontrol show
/// config` (lines `Key = Value`); a key that is absent is `None`.
pub fn parse_scontrol_config(text: &str) -> Result<ClusterLimits, SlurmError> {
    let mut limits = ClusterLimits::default();
    for line in text.lines() {
        let Some((key, value)) = line.split_once('=') else {
            continue;
        };
        let (key, value) = (key.trim(), value.trim());
        let slot = match key {
            "MaxArraySize" => ("MaxArraySize", &mut limits.max_array_size),
            "MaxJobCount" => ("MaxJobCount", &mut limits.max_job_count),
            _ => continue,
        };
        let number = value.parse::<u32>().map_err(|_| SlurmError::ConfigValue {
            key: slot.0,
            value: value.to_owned(),
        })?;
        *slot.1 = Some(number);
    }
    Ok(limits)
}

/// The array cap to use: the smaller of the user's `--max-array-size` and
/// the cluster's MaxArraySize where both are known, whichever is known
/// otherwise, [`DEFAULT_MAX_ARRAY_SIZE`] when neither is.
pub fn effective_max_array_size(
    flag: Option<NonZeroU32>,
    cluster: Option<u32>,
) -> Result<NonZeroU32, SlurmError> {
    let cluster = match cluster {
        Some(0) => return Err(SlurmError::ArraysDisabled),
        Some(c) => NonZeroU32::new(c),
        None => None,
    };
    Ok(match (flag, cluster) {
        (Some(f), Some(c)) => f.min(c),
        (Some(v), None) | (None, Some(v)) => v,
        (None, None) => NonZeroU32::new(DEFAULT_MAX_ARRAY_SIZE).expect("non-zero"),
    })
}

/// The job id in what `sbatch --parsable` printed (`id` or `id;cluster`).
pub fn parse_job_id(stdout: &str) -> Result<String, SlurmError> {
    let line = stdout.trim();
    let id = line.split(';').next().unwrap_or("").trim();
    if !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()) {
        Ok(id.to_owned())
    } else {
        Err(SlurmError::JobId(line.to_owned()))
    }
}

/// The `sbatch` arguments of one step, given the job ids of the steps
/// before it (indexed like [`SlurmScripts::steps`]) and the script's path.
pub fn sbatch_args(step: &SubmitStep, job_ids: &[String], script: &Path) -> Vec<String> {
    let mut args = vec!["--parsable".to_owned()];
    if !step.after.is_empty() {
        let ids: Vec<&str> = step.after.iter().map(|&i| job_ids[i].as_str()).collect();
        args.push(format!("--dependency=afterok:{}", ids.join(":")));
    }
    if step.kind == JobKind::Merge {
        args.push("--kill-on-invalid-dep=yes".to_owned());
    }
    args.push(script.display().to_string());
    args
}

/// Checks `--time` against Slurm's formats.
pub fn check_time(time: &str) -> Result<(), SlurmError> {
    let bad = || SlurmError::Time(time.to_owned());
    if matches!(time, "UNLIMITED" | "INFINITE" | "unlimited" | "infinite") {
        return Ok(());
    }
    let numbers = |s: &str, parts: std::ops::RangeInclusive<usize>| {
        let fields: Vec<&str> = s.split(':').collect();
        parts.contains(&fields.len())
            && fields
                .iter()
                .all(|f| !f.is_empty() && f.bytes().all(|b| b.is_ascii_digit()))
    };
    let ok = match time.split_once('-') {
        Some((days, rest)) => {
            !days.is_empty() && days.bytes().all(|b| b.is_ascii_digit()) && numbers(rest, 1..=3)
        }
        None => numbers(time, 1..=3),
    };
    if ok { Ok(()) } else { Err(bad()) }
}

/// Checks `--partition`: names of letters, digits, `_`, `-`, `.`, comma-separated.
pub fn check_partition(partition: &str) -> Result<(), SlurmError> {
    let ok = !partition.is_empty()
        && partition.split(',').all(|p| {
            !p.is_empty()
                && p.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
        });
    if ok {
        Ok(())
    } else {
        Err(SlurmError::Partition(partition.to_owned()))
    }
}

fn check_sbatch_path(what: &'static str, path: &Path) -> Result<(), SlurmError> {
    let text = script_path(what, path)?;
    if text
        .chars()
        .any(|c| c.is_whitespace() || matches!(c, '"' | '\'' | '\\' | '%'))
    {
        return Err(SlurmError::Path {
            what,
            path: text.to_owned(),
        });
    }
    Ok(())
}

/// `path` as the exact text a script can hold: valid UTF-8 without control
/// characters (quotes are fine: [`shell_quote`] writes them exactly).
pub fn script_path<'a>(what: &'static str, path: &'a Path) -> Result<&'a str, SlurmError> {
    let Some(text) = path.to_str() else {
        return Err(SlurmError::ScriptPath {
            what,
            path: crate::config::printable(&path.to_string_lossy(), false).into_owned(),
            why: "not valid UTF-8",
        });
    };
    if text.chars().any(crate::config::is_unprintable) {
        return Err(SlurmError::ScriptPath {
            what,
            path: crate::config::printable(text, false).into_owned(),
            why: "holds a control character (such as a newline or ESC)",
        });
    }
    Ok(text)
}

/// A word for the shell, single-quoted unless it is plainly safe.
pub fn shell_quote(word: &str) -> String {
    let safe = !word.is_empty()
        && word
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@".contains(&b));
    if safe {
        word.to_owned()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// A job-name fragment from the experiment name: letters, digits, `_-.`
/// kept, anything else `_`.
fn job_name(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if cleaned.is_empty() {
        "experiment".to_owned()
    } else {
        cleaned
    }
}

/// Shard ranges `first..=last` of the arrays: at most `cap` shards each.
pub fn array_ranges(shards: NonZeroU32, cap: NonZeroU32) -> Vec<(u32, u32)> {
    let (n, cap) = (shards.get(), cap.get());
    (0..n.div_ceil(cap))
        .map(|j| {
            let first = j * cap + 1;
            (first, n.min(first - 1 + cap))
        })
        .collect()
}

/// Generates the scripts and the submission order of the module docs.
pub fn generate(setup: &SlurmSetup) -> Result<SlurmScripts, SlurmError> {
    let results = &setup.results;
    let log_dir = setup.log_dir.clone();
    check_sbatch_path("results directory", &log_dir)?;
    if let Some(p) = &setup.partition {
        check_partition(p)?;
    }
    if let Some(t) = &setup.time {
        check_time(t)?;
    }
    let name = job_name(&setup.name);
    let n = setup.shards.get();
    let binary = shell_quote(script_path("program", &setup.binary)?);
    let experiment = shell_quote(script_path("experiment file", &setup.experiment)?);
    let out = shell_quote(script_path("output directory", &setup.out)?);
    script_path("results directory", results)?;
    script_path("network cache", &setup.cache_dir)?;

    let header = |job: &str, log: &str, array: Option<(u32, u32)>| {
        let mut h = String::from("#!/bin/bash\n");
        let _ = writeln!(h, "#SBATCH --job-name={name}-{job}");
        if let Some((first, last)) = array {
            let _ = writeln!(h, "#SBATCH --array=0-{}", last - first);
        }
        let _ = writeln!(h, "#SBATCH --ntasks=1");
        let _ = writeln!(h, "#SBATCH --cpus-per-task={}", setup.cpus_per_task);
        let _ = writeln!(h, "#SBATCH --output={}/{log}", log_dir.display());
        if let Some(p) = &setup.partition {
            let _ = writeln!(h, "#SBATCH --partition={p}");
        }
        if let Some(t) = &setup.time {
            let _ = writeln!(h, "#SBATCH --time={t}");
        }
        h
    };

    let mut scripts = Vec::new();
    let mut steps = Vec::new();
    if setup.networks {
        let mut text = header("networks", "networks-%j.out", None);
        let _ = write!(
            text,
            "# Trains (or loads) every network experiment {name} needs into the shared\n\
             # cache {cache}, once, before the shard arrays start.\n\
             set -euo pipefail\n\
             exec {binary} run {experiment} --out {out} --networks-only --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
            cache = setup.cache_dir.display(),
        );
        scripts.push(Script {
            file_name: "networks.sh".into(),
            text,
        });
        steps.push(SubmitStep {
            script: "networks.sh".into(),
            kind: JobKind::Networks,
            after: vec![],
        });
    }
    let network_step: Vec<usize> = if setup.networks { vec![0] } else { vec![] };
    let ranges = array_ranges(setup.shards, setup.max_array_size);
    let mut arrays = Vec::new();
    for (j, &(first, last)) in ranges.iter().enumerate() {
        let file_name = format!("shards-{}.sh", j + 1);
        let job = if ranges.len() == 1 {
            "shards".to_owned()
        } else {
            format!("shards-{}", j + 1)
        };
        let mut text = header(&job, "shard-%A_%a.out", Some((first, last)));
        let _ = write!(
            text,
            "# Shards {first} to {last} of {n} of experiment {name}: array task i runs shard\n\
             # i + {first}. A shard runs only its runs, skips those already stored, and\n\
             # writes their records into {results}; merge.sh assembles the table.\n\
             set -euo pipefail\n\
             first={first}\n\
             count={n}\n\
             shard=$((SLURM_ARRAY_TASK_ID + first))\n\
             if (( shard < {first} || shard > {last} )); then\n\
             \x20 echo \"array task $SLURM_ARRAY_TASK_ID is outside shards {first} to {last}\" >&2\n\
             \x20 exit 2\n\
             fi\n\
             exec {binary} run {experiment} --out {out} --shard \"$shard/$count\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
            results = results.display(),
        );
        arrays.push(steps.len());
        steps.push(SubmitStep {
            script: file_name.clone(),
            kind: JobKind::Shards { first, last },
            after: network_step.clone(),
        });
        scripts.push(Script { file_name, text });
    }
    let mut text = header("merge", "merge-%j.out", None);
    let _ = write!(
        text,
        "# Assembles {results}/runs.parquet from the shards' records; exits 1 and\n\
         # lists the missing runs with their shards when some did not finish.\n\
         set -euo pipefail\n\
         exec {binary} merge {results_q}\n",
        results = results.display(),
        results_q = shell_quote(&results.display().to_string()),
    );
    scripts.push(Script {
        file_name: "merge.sh".into(),
        text,
    });
    steps.push(SubmitStep {
        script: "merge.sh".into(),
        kind: JobKind::Merge,
        after: arrays,
    });
    scripts.push(Script {
        file_name: "submit.sh".into(),
        text: submit_script(&steps, &log_dir),
    });
    Ok(SlurmScripts {
        scripts,
        steps,
        log_dir,
    })
}

/// `submit.sh`: the steps as `sbatch` calls, printing each job id.
fn submit_script(steps: &[SubmitStep], log_dir: &Path) -> String {
    let var = |i: usize| match steps[i].kind {
        JobKind::Networks => "networks".to_owned(),
        JobKind::Shards { .. } => format!("shards_{i}"),
        JobKind::Merge => "merge".to_owned(),
    };
    let mut text = String::from(
        "#!/bin/bash\n\
         # Submits the jobs in order, each after the ones it needs (afterok), and\n\
         # prints their ids. Run it again to resubmit: shards skip stored runs.\n\
         set -euo pipefail\n\
         cd \"$(dirname \"$0\")\"\n",
    );
    let _ = writeln!(
        text,
        "mkdir -p {}",
        shell_quote(&log_dir.display().to_string())
    );
    text.push_str(
        "submit() { local out; out=$(sbatch --parsable \"$@\"); echo \"${out%%;*}\"; }\n",
    );
    for (i, step) in steps.iter().enumerate() {
        let mut args = Vec::new();
        if !step.after.is_empty() {
            let ids: Vec<String> = step.after.iter().map(|&d| format!("${}", var(d))).collect();
            args.push(format!("--dependency=afterok:{}", ids.join(":")));
        }
        if step.kind == JobKind::Merge {
            args.push("--kill-on-invalid-dep=yes".to_owned());
        }
        args.push(step.script.clone());
        let label = match step.kind {
            JobKind::Networks => "networks".to_owned(),
            JobKind::Shards { first, last } => format!("shards {first}-{last}"),
            JobKind::Merge => "merge".to_owned(),
        };
        let _ = writeln!(text, "{}=$(submit {})", var(i), args.join(" "));
        let _ = writeln!(text, "echo \"{label}: ${}\"", var(i));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::process::Command;

    fn nz(v: u32) -> NonZeroU32 {
        NonZeroU32::new(v).unwrap()
    }

    fn setup(shards: u32, cap: u32, networks: bool) -> SlurmSetup {
        SlurmSetup {
            name: "fig9".into(),
            binary: "/opt/ni/bin/neurointerface".into(),
            experiment: "/data/results/fig9/slurm/experiment.yaml".into(),
            out: "/data/results".into(),
            results: "/data/results/fig9".into(),
            log_dir: "/data/results/fig9/slurm/logs".into(),
            cache_dir: "/data/results/cache".into(),
            shards: nz(shards),
            partition: Some("debug".into()),
            time: Some("1:00:00".into()),
            cpus_per_task: nz(4),
            max_array_size: nz(cap),
            networks,
        }
    }

    /// The `#SBATCH` options of a script, parsed back.
    fn sbatch_options(text: &str) -> BTreeMap<String, String> {
        let mut options = BTreeMap::new();
        for line in text.lines() {
            if let Some(rest) = line.strip_prefix("#SBATCH --") {
                let (k, v) = rest.split_once('=').expect("--key=value");
                assert!(
                    options.insert(k.to_owned(), v.to_owned()).is_none(),
                    "{k} twice"
                );
            }
        }
        options
    }

    fn script<'a>(s: &'a SlurmScripts, name: &str) -> &'a str {
        &s.scripts
            .iter()
            .find(|x| x.file_name == name)
            .unwrap_or_else(|| panic!("no {name}"))
            .text
    }

    /// Runs a generated script under bash with a stand-in binary that prints
    /// its arguments one per line; returns them (or the exit status).
    fn run_script(text: &str, env: &[(&str, &str)]) -> Result<Vec<String>, i32> {
        let dir = tempfile::tempdir().unwrap();
        let fake = dir.path().join("fake");
        std::fs::write(&fake, "#!/bin/sh\nprintf '%s\\n' \"$@\"\n").unwrap();
        let status = Command::new("chmod").arg("+x").arg(&fake).status().unwrap();
        assert!(status.success());
        let text = text.replace("/opt/ni/bin/neurointerface", &fake.display().to_string());
        let path = dir.path().join("job.sh");
        std::fs::write(&path, text).unwrap();
        let out = Command::new("bash")
            .arg(&path)
            .env_remove("SLURM_CPUS_PER_TASK")
            .env_remove("SLURM_ARRAY_TASK_ID")
            .envs(env.iter().copied())
            .output()
            .unwrap();
        if !out.status.success() {
            return Err(out.status.code().unwrap_or(-1));
        }
        Ok(String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(str::to_owned)
            .collect())
    }

    #[test]
    fn one_array_covers_every_shard_and_each_task_runs_its_own() {
        let s = generate(&setup(7, 1001, false)).unwrap();
        let names: Vec<&str> = s.scripts.iter().map(|x| x.file_name.as_str()).collect();
        assert_eq!(names, ["shards-1.sh", "merge.sh", "submit.sh"]);
        let text = script(&s, "shards-1.sh");
        let o = sbatch_options(text);
        assert_eq!(o["array"], "0-6");
        assert_eq!(o["cpus-per-task"], "4");
        assert_eq!(o["partition"], "debug");
        assert_eq!(o["time"], "1:00:00");
        assert_eq!(o["job-name"], "fig9-shards");
        assert_eq!(o["output"], "/data/results/fig9/slurm/logs/shard-%A_%a.out");
        for task in 0..7 {
            let args = run_script(
                text,
                &[
                    ("SLURM_ARRAY_TASK_ID", &task.to_string()),
                    ("SLURM_CPUS_PER_TASK", "4"),
                ],
            )
            .unwrap();
            assert_eq!(
                args,
                [
                    "run",
                    "/data/results/fig9/slurm/experiment.yaml",
                    "--out",
                    "/data/results",
                    "--shard",
                    &format!("{}/7", task + 1),
                    "--jobs",
                    "4"
                ]
            );
        }
        // A task index outside the array is refused, not run as shard 8.
        assert_eq!(run_script(text, &[("SLURM_ARRAY_TASK_ID", "7")]), Err(2));
        // Without SLURM_CPUS_PER_TASK one thread.
        let args = run_script(text, &[("SLURM_ARRAY_TASK_ID", "0")]).unwrap();
        assert_eq!(args.last().unwrap(), "1");
    }

    #[test]
    fn more_shards_than_the_cap_split_into_arrays_whose_largest_index_is_cap_minus_one() {
        for (n, cap) in [
            (2500u32, 1001u32),
            (1001, 1001),
            (1002, 1001),
            (10, 3),
            (7, 1),
            (5, 5),
        ] {
            let s = generate(&setup(n, cap, false)).unwrap();
            let ranges = array_ranges(nz(n), nz(cap));
            assert_eq!(ranges.len() as u32, n.div_ceil(cap), "{n}/{cap}");
            let mut covered = vec![0u32; n as usize + 1];
            for (j, &(first, last)) in ranges.iter().enumerate() {
                let text = script(&s, &format!("shards-{}.sh", j + 1));
                let o = sbatch_options(text);
                let (lo, hi) = o["array"].split_once('-').unwrap();
                let (lo, hi): (u32, u32) = (lo.parse().unwrap(), hi.parse().unwrap());
                assert_eq!(lo, 0);
                assert!(hi < cap, "{n}/{cap}: index {hi} over the cap − 1");
                assert_eq!(hi - lo, last - first);
                assert!(text.contains(&format!("first={first}\n")));
                for k in first..=last {
                    covered[k as usize] += 1;
                }
            }
            assert_eq!(covered[0], 0);
            assert!(covered[1..].iter().all(|&c| c == 1), "{n}/{cap}");
        }
        // The second of three arrays of (10 shards, cap 3): tasks 0..2 → shards 4..6.
        let s = generate(&setup(10, 3, false)).unwrap();
        let text = script(&s, "shards-2.sh");
        for (task, shard) in [(0, 4), (2, 6)] {
            let args = run_script(text, &[("SLURM_ARRAY_TASK_ID", &task.to_string())]).unwrap();
            assert_eq!(args[5], format!("{shard}/10"));
        }
        assert_eq!(run_script(text, &[("SLURM_ARRAY_TASK_ID", "3")]), Err(2));
        assert_eq!(
            script(&s, "shards-4.sh")
                .lines()
                .find(|l| l.contains("array")),
            Some("#SBATCH --array=0-0")
        );
    }

    #[test]
    fn merge_waits_for_every_array_and_arrays_for_the_network_job() {
        let s = generate(&setup(10, 3, true)).unwrap();
        let kinds: Vec<JobKind> = s.steps.iter().map(|x| x.kind).collect();
        assert_eq!(
            kinds,
            [
                JobKind::Networks,
                JobKind::Shards { first: 1, last: 3 },
                JobKind::Shards { first: 4, last: 6 },
                JobKind::Shards { first: 7, last: 9 },
                JobKind::Shards {
                    first: 10,
                    last: 10
                },
                JobKind::Merge
            ]
        );
        for step in &s.steps[1..5] {
            assert_eq!(step.after, [0]);
        }
        assert_eq!(s.steps[5].after, [1, 2, 3, 4]);
        let ids: Vec<String> = (100..106).map(|i| i.to_string()).collect();
        assert_eq!(
            sbatch_args(&s.steps[5], &ids, Path::new("/x/merge.sh")),
            [
                "--parsable",
                "--dependency=afterok:101:102:103:104",
                "--kill-on-invalid-dep=yes",
                "/x/merge.sh"
            ]
        );
        assert_eq!(
            sbatch_args(&s.steps[0], &ids, Path::new("/x/networks.sh")),
            ["--parsable", "/x/networks.sh"]
        );
        let networks =
            run_script(script(&s, "networks.sh"), &[("SLURM_CPUS_PER_TASK", "4")]).unwrap();
        assert_eq!(
            networks,
            [
                "run",
                "/data/results/fig9/slurm/experiment.yaml",
                "--out",
                "/data/results",
                "--networks-only",
                "--jobs",
                "4"
            ]
        );
        let merge = run_script(script(&s, "merge.sh"), &[]).unwrap();
        assert_eq!(merge, ["merge", "/data/results/fig9"]);
        assert!(!sbatch_options(script(&s, "merge.sh")).contains_key("array"));
    }

    #[test]
    fn submit_script_calls_sbatch_in_order_with_the_job_ids_it_got() {
        let s = generate(&setup(10, 3, true)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        // A stand-in sbatch: logs its arguments, answers ids 501, 502, … (with
        // a cluster name after the id, as --parsable may).
        let log = dir.path().join("calls");
        let sbatch = format!(
            "#!/bin/sh\necho \"$*\" >> {log}\nn=$(wc -l < {log})\necho \"$((500 + n));cluster\"\n",
            log = log.display()
        );
        std::fs::write(dir.path().join("sbatch"), sbatch).unwrap();
        assert!(
            Command::new("chmod")
                .arg("+x")
                .arg(dir.path().join("sbatch"))
                .status()
                .unwrap()
                .success()
        );
        let text = script(&s, "submit.sh").replace(
            &shell_quote(&s.log_dir.display().to_string()),
            &dir.path().join("logs").display().to_string(),
        );
        std::fs::write(dir.path().join("submit.sh"), text).unwrap();
        let path = format!(
            "{}:{}",
            dir.path().display(),
            std::env::var("PATH").unwrap()
        );
        let out = Command::new("bash")
            .arg(dir.path().join("submit.sh"))
            .env("PATH", path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let calls = std::fs::read_to_string(&log).unwrap();
        let calls: Vec<&str> = calls.lines().collect();
        assert_eq!(
            calls,
            [
                "--parsable networks.sh",
                "--parsable --dependency=afterok:501 shards-1.sh",
                "--parsable --dependency=afterok:501 shards-2.sh",
                "--parsable --dependency=afterok:501 shards-3.sh",
                "--parsable --dependency=afterok:501 shards-4.sh",
                "--parsable --dependency=afterok:502:503:504:505 --kill-on-invalid-dep=yes merge.sh",
            ]
        );
        let printed = String::from_utf8(out.stdout).unwrap();
        assert_eq!(
            printed,
            "networks: 501\nshards 1-3: 502\nshards 4-6: 503\nshards 7-9: 504\nshards 10-10: 505\nmerge: 506\n"
        );
        assert!(dir.path().join("logs").is_dir());
    }

    #[test]
    fn optional_options_are_left_out_and_odd_paths_are_quoted_or_refused() {
        let mut x = setup(2, 1001, false);
        x.partition = None;
        x.time = None;
        x.binary = "/opt/my tools/neurointerface".into();
        x.experiment = "/data/it's here.yaml".into();
        let s = generate(&x).unwrap();
        let o = sbatch_options(script(&s, "shards-1.sh"));
        assert!(!o.contains_key("partition") && !o.contains_key("time"));
        let text = script(&s, "shards-1.sh").replace(
            "'/opt/my tools/neurointerface'",
            "/opt/ni/bin/neurointerface",
        );
        let args = run_script(&text, &[("SLURM_ARRAY_TASK_ID", "1")]).unwrap();
        assert_eq!(args[1], "/data/it's here.yaml");
        assert_eq!(args[5], "2/2");
        let mut y = setup(2, 1001, false);
        y.log_dir = "/data/my results/fig9/slurm/logs".into();
        assert_eq!(
            generate(&y).unwrap_err().to_string(),
            "results directory `/data/my results/fig9/slurm/logs`: contains whitespace, a quote, a \
             backslash or `%`, which #SBATCH lines and Slurm's file-name patterns cannot carry; \
             choose a path without them"
        );
        y.log_dir = "/data/100%/fig9/slurm/logs".into();
        assert!(matches!(generate(&y), Err(SlurmError::Path { .. })));
    }

    #[test]
    fn time_and_partition_are_checked_against_slurms_formats() {
        for ok in [
            "30",
            "30:00",
            "2:00:00",
            "1-12",
            "1-12:30",
            "1-12:30:00",
            "UNLIMITED",
        ] {
            assert_eq!(check_time(ok), Ok(()), "{ok}");
        }
        for bad in ["", "1h", "1:2:3:4", "-1", "1-", "1-1:2:3:4", "1.5", "2 00"] {
            assert_eq!(check_time(bad), Err(SlurmError::Time(bad.into())), "{bad}");
        }
        for ok in ["debug", "gpu-a100,cpu", "short.q"] {
            assert_eq!(check_partition(ok), Ok(()));
        }
        for bad in ["", "a b", "a,", "x;y", "$(rm)"] {
            assert!(check_partition(bad).is_err(), "{bad}");
        }
        let mut x = setup(1, 1001, false);
        x.time = Some("soon".into());
        assert_eq!(generate(&x), Err(SlurmError::Time("soon".into())));
    }

    #[test]
    fn scontrol_config_gives_the_caps() {
        let text = "Configuration data as of 2024-05-01T10:00:00\n\
                    AccountingStorageType   = (null)\n\
                    MaxArraySize            = 1001\n\
                    MaxDBDMsgs              = 20000\n\
                    MaxJobCount             = 10000\n\
                    MaxJobId                = 67043328\n";
        assert_eq!(
            parse_scontrol_config(text),
            Ok(ClusterLimits {
                max_array_size: Some(1001),
                max_job_count: Some(10000)
            })
        );
        assert_eq!(
            parse_scontrol_config("Foo = 1\n"),
            Ok(ClusterLimits::default())
        );
        assert_eq!(
            parse_scontrol_config("MaxArraySize = lots\n"),
            Err(SlurmError::ConfigValue {
                key: "MaxArraySize",
                value: "lots".into()
            })
        );
    }

    #[test]
    fn array_cap_is_the_smaller_known_one_and_zero_means_no_arrays() {
        assert_eq!(effective_max_array_size(None, None), Ok(nz(1001)));
        assert_eq!(effective_max_array_size(Some(nz(50)), None), Ok(nz(50)));
        assert_eq!(effective_max_array_size(None, Some(4000)), Ok(nz(4000)));
        assert_eq!(
            effective_max_array_size(Some(nz(50)), Some(4000)),
            Ok(nz(50))
        );
        assert_eq!(
            effective_max_array_size(Some(nz(5000)), Some(4000)),
            Ok(nz(4000))
        );
        assert_eq!(
            effective_max_array_size(Some(nz(5)), Some(0)),
            Err(SlurmError::ArraysDisabled)
        );
    }

    #[test]
    fn job_ids_are_read_from_parsable_output() {
        assert_eq!(parse_job_id("1234\n"), Ok("1234".into()));
        assert_eq!(parse_job_id("1234;cluster\n"), Ok("1234".into()));
        assert_eq!(
            parse_job_id("sbatch: error: Batch job submission failed"),
            Err(SlurmError::JobId(
                "sbatch: error: Batch job submission failed".into()
            ))
        );
        assert!(parse_job_id("").is_err());
    }

    #[test]
    fn shell_quote_round_trips_through_the_shell() {
        for word in [
            "plain/path.yaml",
            "with space",
            "it's",
            "$HOME",
            "a\"b",
            "",
            "*",
        ] {
            let out = Command::new("bash")
                .arg("-c")
                .arg(format!("printf %s {}", shell_quote(word)))
                .output()
                .unwrap();
            assert_eq!(String::from_utf8(out.stdout).unwrap(), word);
        }
    }
}
