//! One module per subcommand.

pub mod plan;
pub mod run;
pub mod simulate;

use std::process::ExitCode;

use neurointerface::config::ConfigError;

/// Exit status when the input (a file, a flag) is wrong.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status when a run or the batch failed.
pub const EXIT_FAILURE: u8 = 1;

/// Bad input → 2, anything else → 1.
pub fn exit_code_for(error: &anyhow::Error) -> ExitCode {
    if error.chain().any(|e| e.is::<ConfigError>()) {
        ExitCode::from(EXIT_BAD_INPUT)
    } else {
        ExitCode::from(EXIT_FAILURE)
    }
}
