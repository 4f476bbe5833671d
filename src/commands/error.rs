//! A command's error and the exit status it is told with: 2 when the input
//! (a file, a flag) is wrong, 1 when a run, the batch, or writing failed.
//!
//! The kind is decided where the error is made, by its type ([`Classify`]
//! for the library's errors), and carried with it: never guessed afterwards
//! from the message or from what the error wraps.

use std::process::ExitCode;

use neurointerface::cluster::slurm::SlurmError;
use neurointerface::config::ConfigError;
use neurointerface::output::compare::TableError;
use neurointerface::output::report::ReportError;
use neurointerface::output::reproduction::ReproductionError;
use neurointerface::output::summary::SummaryError;
use neurointerface::runner::{MergeError, RunnerError, TableCheckError};

/// Exit status when the input (a file, a flag) is wrong.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status when a run or the batch failed.
pub const EXIT_FAILURE: u8 = 1;

/// What kind of failure an error is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The input is wrong: the user must change a file or a flag (exit 2).
    BadInput,
    /// Something failed while doing the work: a run, the batch, a write,
    /// standard output (exit 1).
    Failure,
}

impl Kind {
    /// The documented exit status of this kind.
    pub fn exit_code(self) -> ExitCode {
        ExitCode::from(match self {
            Self::BadInput => EXIT_BAD_INPUT,
            Self::Failure => EXIT_FAILURE,
        })
    }
}

/// The kind of a library error, from its type (and variant).
pub trait Classify {
    /// Bad input or a failure.
    fn kind(&self) -> Kind;
}

/// A command's error: what to tell (printed `{:#}`, with its context) and
/// its [`Kind`].
#[derive(Debug)]
pub struct CommandError {
    /// Bad input or a failure.
    pub kind: Kind,
    /// The error with its context.
    pub error: anyhow::Error,
}

impl CommandError {
    /// The input is wrong, as `error` says.
    pub fn bad_input(error: impl Into<anyhow::Error>) -> Self {
        Self {
            kind: Kind::BadInput,
            error: error.into(),
        }
    }

    /// What to tell: the error and its chain of causes, joined by `: `,
    /// each cause told once. An error whose message already quotes its
    /// cause (`cannot write P: P is a FIFO…`, with the FIFO error as its
    /// source) is not followed by that cause again, as `{:#}` would.
    pub fn told(&self) -> String {
        let mut told = String::new();
        let mut last = String::new();
        for cause in self.error.chain() {
            let text = cause.to_string();
            if text.is_empty() || last.contains(&text) {
                continue;
            }
            if !told.is_empty() {
                told.push_str(": ");
            }
            told.push_str(&text);
            last = text;
        }
        told
    }

    /// This error, with `context` told before it; the kind stays.
    pub fn context(self, context: impl std::fmt::Display + Send + Sync + 'static) -> Self {
        Self {
            kind: self.kind,
            error: self.error.context(context),
        }
    }
}

impl<E> From<E> for CommandError
where
    E: Classify + std::error::Error + Send + Sync + 'static,
{
    fn from(error: E) -> Self {
        Self {
            kind: error.kind(),
            error: error.into(),
        }
    }
}

/// An error made without a type of its own (`anyhow`: standard output, a
/// file of the command's own, a thread pool) is a failure, never bad input:
/// bad input always has a type that says so.
impl From<anyhow::Error> for CommandError {
    fn from(error: anyhow::Error) -> Self {
        Self {
            kind: Kind::Failure,
            error,
        }
    }
}

/// Context for a classified error, keeping its kind (the counterpart of
/// `anyhow::Context` for [`CommandError`]).
pub trait WithKind<T> {
    /// The error with `context()` told before it.
    fn kind_context<C, F>(self, context: F) -> Result<T, CommandError>
    where
        C: std::fmt::Display + Send + Sync + 'static,
        F: FnOnce() -> C;
}

impl<T, E> WithKind<T> for Result<T, E>
where
    CommandError: From<E>,
{
    fn kind_context<C, F>(self, context: F) -> Result<T, CommandError>
    where
        C: std::fmt::Display + Send + Sync + 'static,
        F: FnOnce() -> C,
    {
        self.map_err(|e| CommandError::from(e).context(context()))
    }
}

/// A file or process of the command's own (scripts written, `sbatch` run).
impl Classify for std::io::Error {
    fn kind(&self) -> Kind {
        Kind::Failure
    }
}

impl Classify for ConfigError {
    fn kind(&self) -> Kind {
        Kind::BadInput
    }
}

impl Classify for ReportError {
    fn kind(&self) -> Kind {
        match self {
            // Missing or unreadable results: the directory given is wrong.
            Self::Read { .. } => Kind::BadInput,
            Self::Write { .. } => Kind::Failure,
            Self::Summary(e) => e.kind(),
        }
    }
}

impl Classify for ReproductionError {
    fn kind(&self) -> Kind {
        match self {
            Self::Summary { source, .. } => source.kind(),
            Self::Missing { .. } | Self::Write { .. } => Kind::Failure,
        }
    }
}

impl Classify for SummaryError {
    fn kind(&self) -> Kind {
        match self {
            Self::Read { .. } | Self::Analysis { .. } | Self::Write(_) => Kind::Failure,
        }
    }
}

impl Classify for RunnerError {
    fn kind(&self) -> Kind {
        match self {
            Self::Store(_) | Self::Lock(_) | Self::WrongLock { .. } | Self::Threads { .. } => {
                Kind::Failure
            }
        }
    }
}

impl Classify for neurointerface::tuning::TuneError {
    fn kind(&self) -> Kind {
        use neurointerface::tuning::TuneError;
        match self {
            TuneError::NoSearch { .. } | TuneError::Config(_) | TuneError::Search { .. } => {
                Kind::BadInput
            }
            TuneError::Runner(e) => e.kind(),
            TuneError::Write { .. } => Kind::Failure,
        }
    }
}

/// Another process works in the directory, or its lock file cannot be made.
impl Classify for neurointerface::runner::LockError {
    fn kind(&self) -> Kind {
        Kind::Failure
    }
}

impl Classify for MergeError {
    fn kind(&self) -> Kind {
        match self {
            Self::NoExperiment { .. }
            | Self::Plan(_)
            | Self::DifferentExperiment { .. }
            | Self::Conflict { .. } => Kind::BadInput,
            Self::Lock(_) | Self::Store(_) | Self::Record(_) => Kind::Failure,
        }
    }
}

/// A table that cannot be trusted and cannot be rebuilt: bad input when
/// nothing beside it could rebuild it, a failure when runs are to be
/// computed again.
impl Classify for TableCheckError {
    fn kind(&self) -> Kind {
        match self {
            Self::Unverifiable { .. } | Self::Plan(_) => Kind::BadInput,
            Self::Incomplete { .. } => Kind::Failure,
        }
    }
}

impl Classify for neurointerface::runner::StoreError {
    fn kind(&self) -> Kind {
        Kind::Failure
    }
}

impl Classify for TableError {
    fn kind(&self) -> Kind {
        match self {
            Self::Unreadable { .. } | Self::Unusable { .. } => Kind::BadInput,
        }
    }
}

impl Classify for SlurmError {
    fn kind(&self) -> Kind {
        match self {
            // The flags and paths the scripts are generated from.
            Self::Path { .. } | Self::ScriptPath { .. } | Self::Time(_) | Self::Partition(_) => {
                Kind::BadInput
            }
            // What the cluster answered.
            Self::ArraysDisabled | Self::ConfigValue { .. } | Self::JobId(_) => Kind::Failure,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kind_is_carried_through_context_and_untyped_errors_are_failures() {
        let bad = ConfigError {
            file: "x.yaml".into(),
            problems: Vec::new(),
        };
        let e: Result<(), ConfigError> = Err(bad);
        let e = e.kind_context(|| "cannot run x.yaml").unwrap_err();
        assert_eq!(e.kind, Kind::BadInput);
        assert!(format!("{:#}", e.error).starts_with("cannot run x.yaml: "));
        let e = CommandError::from(anyhow::anyhow!("cannot write to standard output"));
        assert_eq!(e.kind, Kind::Failure);
        assert_eq!(Kind::BadInput.exit_code(), ExitCode::from(2));
        assert_eq!(Kind::Failure.exit_code(), ExitCode::from(1));
    }

    /// An error whose message quotes its source.
    #[derive(Debug, thiserror::Error)]
    #[error("cannot write p: {source}")]
    struct Quoting {
        source: std::io::Error,
    }

    #[test]
    fn a_cause_the_message_already_quotes_is_told_once() {
        let io = std::io::Error::other("p is a FIFO, not a regular file");
        let e = CommandError::from(anyhow::Error::new(Quoting { source: io }))
            .context("cannot run x.yaml");
        assert_eq!(
            format!("{:#}", e.error),
            "cannot run x.yaml: cannot write p: p is a FIFO, not a regular file: \
             p is a FIFO, not a regular file"
        );
        assert_eq!(
            e.told(),
            "cannot run x.yaml: cannot write p: p is a FIFO, not a regular file"
        );
        // A cause not quoted is told after its context, as before.
        let e = CommandError::from(anyhow::anyhow!("disk full").context("cannot store run 3"));
        assert_eq!(e.told(), "cannot store run 3: disk full");
    }
}
