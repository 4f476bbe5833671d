//! The paths a command is given, checked before it writes anything: an
//! output directory must be a directory or creatable as one, an input
//! directory must be there, and an output file must be a regular file or
//! a new one. A bad path is bad input (exit status 2), told with the flag
//! and the path.

use std::fs;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;

use super::CommandError;

/// What kind of file `meta` is, in words (for messages).
fn kind_of(file_type: fs::FileType) -> &'static str {
    if file_type.is_dir() {
        "a directory"
    } else if file_type.is_file() {
        "a file"
    } else if file_type.is_symlink() {
        "a symbolic link"
    } else if file_type.is_fifo() {
        "a FIFO"
    } else if file_type.is_socket() {
        "a socket"
    } else if file_type.is_char_device() {
        "a character device"
    } else if file_type.is_block_device() {
        "a block device"
    } else {
        "not a regular file"
    }
}

fn bad(flag: &str, path: &Path, why: String) -> CommandError {
    CommandError::bad_input(anyhow::anyhow!("{flag} {}: {why}", path.display()))
}

/// `path` (given as `flag`) is a directory, or can be created as one: the
/// nearest part of it that exists is a directory (a link to one counts).
pub fn output_dir(flag: &str, path: &Path) -> Result<(), CommandError> {
    for at in path.ancestors() {
        if at.as_os_str().is_empty() {
            break;
        }
        match fs::metadata(at) {
            Ok(meta) if meta.is_dir() => return Ok(()),
            Ok(meta) => {
                let why = if at == path {
                    format!("is {}, not a directory", kind_of(meta.file_type()))
                } else {
                    format!(
                        "cannot be created: {} is {}, not a directory",
                        at.display(),
                        kind_of(meta.file_type())
                    )
                };
                return Err(bad(flag, path, why));
            }
            Err(_) => continue,
        }
    }
    Ok(())
}

/// `path` (given as `flag`) is an existing directory (a link to one counts).
pub fn existing_dir(flag: &str, path: &Path) -> Result<(), CommandError> {
    match fs::metadata(path) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(meta) => Err(bad(
            flag,
            path,
            format!("is {}, not a directory", kind_of(meta.file_type())),
        )),
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            // Below a regular file: say which part is the file.
            output_dir(flag, path)?;
            Err(bad(flag, path, "does not exist".to_owned()))
        }
        Err(e) => Err(bad(flag, path, format!("cannot be read: {e}"))),
    }
}

/// `path` (given as `flag`) is a file the command may write: absent, or a
/// regular file, never followed through a link, never a directory, device,
/// FIFO or socket; its directory as [`output_dir`] requires.
pub fn output_file(flag: &str, path: &Path) -> Result<(), CommandError> {
    match fs::symlink_metadata(path) {
        Ok(meta) if meta.is_file() => {}
        Ok(meta) => {
            return Err(bad(
                flag,
                path,
                format!(
                    "is {}; give the path of a regular file or of a new one",
                    kind_of(meta.file_type())
                ),
            ));
        }
        Err(_) => {}
    }
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => output_dir(flag, parent),
        _ => Ok(()),
    }
}

/// `path` (given as `what`) is an existing directory holding an
/// experiment's results: its `experiment.yaml` or its `records/`.
pub fn results_dir(what: &str, path: &Path) -> Result<(), CommandError> {
    existing_dir(what, path)?;
    let layout = neurointerface::results::Layout::new(path);
    if layout.experiment_file().is_file() || layout.records_dir().is_dir() {
        Ok(())
    } else {
        Err(bad(
            what,
            path,
            "holds neither experiment.yaml nor records/: not an experiment's results directory"
                .to_owned(),
        ))
    }
}
