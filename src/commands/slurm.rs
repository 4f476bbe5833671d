//! `neurointerface slurm EXPERIMENT --shards N [--out DIR] [--partition P]
//! [--time T] [--cpus-per-task C] [--max-array-size M] [--submit]`: write
//! the batch scripts of a sharded run under DIR/<name>/slurm/ (their text:
//! `neurointerface::cluster::slurm`; the paths: `neurointerface::results::Layout`),
//! and with `--submit` submit them. The side effects of sharding on Slurm
//! live here; `scripts/slurm-testbed/` starts a local cluster to test them on.

use std::num::NonZeroU32;
use std::path::Path;
use std::process::{Command, ExitCode};

use anyhow::Context;
use neurointerface::cluster::slurm::{
    SlurmSetup, effective_max_array_size, generate, parse_job_id, parse_scontrol_config,
    sbatch_args,
};
use neurointerface::config::FeedforwardKind;
use neurointerface::experiment::Plan;
use neurointerface::results::Layout;
use neurointerface::runner::shard_balance;

use super::error::CommandError;
use crate::cli::SlurmArgs;

fn absolute(path: &Path) -> anyhow::Result<std::path::PathBuf> {
    std::path::absolute(path).with_context(|| format!("cannot resolve {}", path.display()))
}

/// The cluster's MaxArraySize, when `scontrol` answers.
fn cluster_max_array_size() -> Option<u32> {
    let out = Command::new("scontrol")
        .args(["show", "config"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    parse_scontrol_config(&String::from_utf8_lossy(&out.stdout))
        .ok()?
        .max_array_size
}

/// Run the command.
pub fn run(args: &SlurmArgs) -> Result<ExitCode, CommandError> {
    let plan = Plan::load(&args.experiment, &args.set)?;
    let shards = NonZeroU32::new(args.shards)
        .ok_or_else(|| CommandError::bad_input(anyhow::anyhow!("--shards must be at least 1")))?;
    // A shard with no run would be an array task that does nothing (and a
    // script per 1,000 of them): at most one shard per run.
    if shards.get() as usize > plan.runs.len() {
        return Err(CommandError::bad_input(anyhow::anyhow!(
            "--shards {shards}: {} has {} run{}, so at most {} shard{}; each shard needs a run",
            plan.name(),
            plan.runs.len(),
            if plan.runs.len() == 1 { "" } else { "s" },
            plan.runs.len(),
            if plan.runs.len() == 1 { "" } else { "s" },
        )));
    }
    super::paths::output_dir("--out", &args.out)?;
    let out = absolute(&args.out)?;
    let layout = Layout::under(&out, plan.name());
    let slurm_dir = layout.slurm_dir();
    let frozen = layout.slurm_experiment_file();
    let cap = effective_max_array_size(
        args.max_array_size.and_then(NonZeroU32::new),
        cluster_max_array_size(),
    )?;
    let setup = SlurmSetup {
        name: plan.name().to_owned(),
        binary: std::env::current_exe().context("cannot find this program's path")?,
        experiment: frozen.clone(),
        out: out.clone(),
        results: layout.dir().to_path_buf(),
        log_dir: layout.slurm_logs_dir(),
        cache_dir: Layout::cache_dir(&out),
        shards,
        partition: args.partition.clone(),
        time: args.time.clone(),
        cpus_per_task: NonZeroU32::new(args.cpus_per_task).ok_or_else(|| {
            CommandError::bad_input(anyhow::anyhow!("--cpus-per-task must be at least 1"))
        })?,
        max_array_size: cap,
        networks: plan
            .runs
            .iter()
            .any(|r| r.config().controller.feedforward == FeedforwardKind::Nn),
    };
    // Every argument is checked (by generating the scripts) before the
    // first file is written: a bad flag leaves the directory as it was.
    let scripts = generate(&setup)?;
    // It writes into the experiment directory: not while a run, merge or
    // report works there (the lock is released when the command ends).
    let _lock = neurointerface::runner::ResultsLock::acquire(
        layout.dir(),
        neurointerface::runner::LockMode::Exclusive,
    )?;
    // Every target is checked before the first is written.
    for path in [frozen.clone(), layout.experiment_file()]
        .into_iter()
        .chain(scripts.scripts.iter().map(|s| slurm_dir.join(&s.file_name)))
    {
        crate::atomic::refuse_special(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    std::fs::create_dir_all(&slurm_dir)
        .with_context(|| format!("cannot create {}", slurm_dir.display()))?;
    // The jobs run a frozen copy of the resolved experiment; the results
    // directory gets the same text, so shards and merge plan the same runs.
    let resolved = plan.resolved_yaml();
    // Each file is a new file renamed into place: a symlink, device or
    // FIFO found where one goes is refused, never written through.
    let snapshot = layout.experiment_file();
    for path in [&frozen, &snapshot] {
        crate::atomic::write_bytes_atomically(path, resolved.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    // Scripts of an earlier, larger split would be confusing: remove them.
    for entry in std::fs::read_dir(&slurm_dir)?.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with("shards-") && name.ends_with(".sh") {
            let _ = std::fs::remove_file(entry.path());
        }
    }
    std::fs::create_dir_all(&scripts.log_dir)?;
    for script in &scripts.scripts {
        let path = slurm_dir.join(&script.file_name);
        use std::io::Write;
        use std::os::unix::fs::PermissionsExt;
        // The mode is set on the new file before it is renamed into place.
        crate::atomic::write_atomically(&path, |f| {
            f.write_all(script.text.as_bytes())?;
            f.set_permissions(std::fs::Permissions::from_mode(0o755))
        })
        .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let (loads, imbalance) = shard_balance(&plan, shards);
    let busiest = loads.iter().max().copied().unwrap_or(0) as f64 / 1e12;
    outln!(
        "{}: {} runs in {} shards ({} array{} of at most {} tasks{}); expected cost of the busiest shard {:.3} s, {:.4} x the mean",
        plan.name(),
        plan.runs.len(),
        shards,
        scripts
            .steps
            .iter()
            .filter(|s| matches!(
                s.kind,
                neurointerface::cluster::slurm::JobKind::Shards { .. }
            ))
            .count(),
        if scripts.steps.len() > 2 + usize::from(setup.networks) {
            "s"
        } else {
            ""
        },
        cap,
        if setup.networks {
            ", after a network job"
        } else {
            ""
        },
        busiest,
        imbalance
    );
    outln!("  scripts: {}", slurm_dir.display());
    if !args.submit {
        outln!("  submit with {}", slurm_dir.join("submit.sh").display());
        return Ok(ExitCode::SUCCESS);
    }
    let mut ids: Vec<String> = Vec::new();
    for step in &scripts.steps {
        let script = slurm_dir.join(&step.script);
        let out = Command::new("sbatch")
            .args(sbatch_args(step, &ids, &script))
            .output()
            .context("cannot run sbatch (is Slurm installed here?)")?;
        if !out.status.success() {
            return Err(anyhow::anyhow!(
                "sbatch {} failed: {}",
                script.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            )
            .into());
        }
        let id = parse_job_id(&String::from_utf8_lossy(&out.stdout))?;
        let label = match step.kind {
            neurointerface::cluster::slurm::JobKind::Networks => "networks".to_owned(),
            neurointerface::cluster::slurm::JobKind::Shards { first, last } => {
                format!("shards {first}-{last}")
            }
            neurointerface::cluster::slurm::JobKind::Merge => "merge".to_owned(),
        };
        outln!("{label}: {id}");
        ids.push(id);
    }
    Ok(ExitCode::SUCCESS)
}
