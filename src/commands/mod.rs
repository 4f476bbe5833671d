//! One module per subcommand.

#[macro_use]
pub mod console;

pub mod compare;
pub mod completions;
pub mod merge;
pub mod plan;
pub mod progress;
pub mod report;
pub mod run;
pub mod simulate;
pub mod slurm;

use std::process::ExitCode;

use neurointerface::config::ConfigError;
use neurointerface::output::report::ReportError;

/// Exit status when the input (a file, a flag) is wrong.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status when a run or the batch failed.
pub const EXIT_FAILURE: u8 = 1;

/// Bad input → 2, anything else → 1.
pub fn exit_code_for(error: &anyhow::Error) -> ExitCode {
    if error.chain().any(|e| e.is::<ConfigError>())
        || error.chain().any(|e| {
            matches!(
                e.downcast_ref::<ReportError>(),
                Some(ReportError::Read { .. })
            )
        })
    {
        ExitCode::from(EXIT_BAD_INPUT)
    } else {
        ExitCode::from(EXIT_FAILURE)
    }
}
