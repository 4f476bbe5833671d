//! Writing to the terminal without panicking. `println!` panics when
//! standard output fails (a full disk, `> /dev/full`, a revoked terminal);
//! the commands write through [`out!`] and [`outln!`] instead, which turn
//! the failure into an error naming standard output (exit status 1). A
//! closed pipe still ends the process quietly through SIGPIPE (see `main`).
//! Messages on standard error go through [`errln!`], which drops a failed
//! write: standard error is where failures are told, so one there has
//! nowhere else to go, and the exit status still says what happened.

use std::fmt;
use std::io::Write;

use anyhow::Context;

/// Write `args` to standard output; a failure is an error.
pub fn stdout_fmt(args: fmt::Arguments<'_>) -> anyhow::Result<()> {
    std::io::stdout()
        .lock()
        .write_fmt(args)
        .context("cannot write to standard output")
}

/// Flush standard output (what `out!` left without a newline); a failure
/// is an error.
pub fn flush_stdout() -> anyhow::Result<()> {
    std::io::stdout()
        .lock()
        .flush()
        .context("cannot write to standard output")
}

/// Write `args` to standard error; a failure is dropped (see the module).
pub fn stderr_fmt(args: fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// `print!` that returns an error from the enclosing function when
/// standard output fails.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::commands::console::stdout_fmt(format_args!($($arg)*))?
    };
}

/// `println!` that returns an error from the enclosing function when
/// standard output fails.
macro_rules! outln {
    () => {
        $crate::commands::console::stdout_fmt(format_args!("\n"))?
    };
    ($($arg:tt)*) => {
        $crate::commands::console::stdout_fmt(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

/// `eprintln!` that never panics (a failed write to standard error is
/// dropped).
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::commands::console::stderr_fmt(format_args!("{}\n", format_args!($($arg)*)))
    };
}
