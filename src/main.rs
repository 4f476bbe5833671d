//! The `neurointerface` binary: parse arguments, call the library, map
//! errors to exit codes (0 success, 1 a run or batch failed, 2 bad input).

// The library's write-then-rename file writes, compiled into the binary
// too for its own files (Slurm scripts, man pages), so that they stay out
// of the library's API.
#[allow(dead_code)]
#[path = "atomic.rs"]
mod atomic;
mod cli;
#[macro_use]
mod commands;

use std::process::ExitCode;

use clap::Parser;

use cli::{Cli, Command};

/// mimalloc instead of the system allocator: planning and record encoding
/// build and drop many small JSON trees, and glibc's malloc/free took about a
/// quarter of planning (1,000 × 27 rules, `--jobs 1`: the whole process about
/// 4 % faster, paired). Without transparent huge pages (`no_thp`), so that
/// memory grows in small pages: 2,000 recorded runs peak at 56–69 MB
/// (47 MB with glibc). The results do not depend on the allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A closed stdout (`… | head`) ends the program quietly, as for any Unix
/// tool: restore the default SIGPIPE action, which Rust's runtime ignores
/// (then `println!` would panic with "Broken pipe"). The status is then the
/// shell's 141 (128 + SIGPIPE). Other write failures (a full disk) are
/// errors (`commands::console`).
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called once at the start of main, before any thread exists;
    // SIG_DFL is a valid handler for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    restore_default_sigpipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::Plan(args) => commands::plan::run(&args),
        Command::Run(args) => commands::run::run(&args),
        Command::Report(args) => commands::report::run(&args),
        Command::Compare(args) => commands::compare::run(&args),
        Command::Merge(args) => commands::merge::run(&args),
        Command::Slurm(args) => commands::slurm::run(&args),
        Command::Reproduce(args) => commands::reproduce::run(&args),
        Command::Tune(args) => commands::tune::run(&args),
        Command::Completions(args) => commands::completions::completions(&args).map_err(Into::into),
        Command::Man(args) => commands::completions::man(&args).map_err(Into::into),
    }
    // What is still buffered is written now, so that its failure is told.
    .and_then(|code| {
        commands::console::flush_stdout()?;
        Ok(code)
    });
    match result {
        Ok(code) => code,
        Err(failure) => {
            // A path or name quoted in the error cannot act on the terminal.
            let told = failure.told();
            errln!("error: {}", neurointerface::config::printable(&told, true));
            failure.kind.exit_code()
        }
    }
}
