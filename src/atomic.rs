//! Atomic file writes: write a sibling temporary file, then rename it into
//! place, so that a reader (or a killed process) never sees half a file.
//! A leaf shared by the lower layers (the network cache) and the higher
//! ones (results, tables, reports), so it lives beside neither.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A temporary path beside `path`, unique to this process and call.
pub(crate) fn temporary_sibling(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    // The process id, asked of the kernel once (a system call per file before).
    static PID: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let pid = *PID.get_or_init(std::process::id);
    path.with_file_name(format!(".{name}.tmp.{pid}.{n}"))
}

/// Write the file through `fill`, then move it into place atomically.
/// Creates parent directories as needed.
pub fn write_atomically<F>(path: &Path, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut fs::File) -> io::Result<()>,
{
    write_atomically_with(path, true, fill)
}

/// As [`write_bytes_atomically`], without forcing the data to the disk
/// first: still all-or-nothing when the process is killed (the rename is
/// atomic and the page cache survives the process), but not across a power
/// loss. An fsync per file costs milliseconds, more than a short run takes,
/// so per-run results use this.
///
/// An existing file is removed first: on ext4 (`auto_da_alloc`) a rename
/// *over* an existing file forces the new data to disk, which costs
/// milliseconds; a rename to a free name does not. In between, the file is
/// absent, never partial.
pub(crate) fn write_bytes_replacing(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_replacing_with(path, |f| f.write_all(bytes))
}

/// As [`write_bytes_replacing`], with the content written by `fill` into
/// the temporary file (so a large file is streamed, never held whole in
/// memory first).
pub(crate) fn write_replacing_with<F>(path: &Path, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut fs::File) -> io::Result<()>,
{
    write_atomically_with(path, false, |f| {
        fill(f)?;
        remove_if_present(path)
    })
}

/// As [`write_bytes_replacing`], for a file known not to be there: no
/// removal first. Were it there after all, the rename replaces it,
/// atomically as ever, only with ext4's forced write of the new data.
pub(crate) fn write_bytes_new(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomically_with(path, false, |f| f.write_all(bytes))
}

/// Remove a file; a file that is not there is not an error.
pub(crate) fn remove_if_present(path: &Path) -> io::Result<()> {
    match fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// What `path` is when it is there and not a regular file: "a symbolic
/// link", "a directory", "a FIFO", "a socket", "a device"; None when it is
/// absent or a regular file. The link itself is looked at, never followed.
pub(crate) fn special_kind(path: &Path) -> Option<&'static str> {
    let kind = fs::symlink_metadata(path).ok()?.file_type();
    (!kind.is_file()).then(|| kind_name(kind))
}

/// Open `path` for reading only when it is a regular file (a symbolic
/// link is followed to what it names). The open itself never blocks: it is
/// made with `O_NONBLOCK`, so a FIFO planted where the tool reads back one
/// of its own files (a pack, a record, a table, a cached network) is
/// opened, looked at through its handle and refused ("a FIFO, not a
/// regular file", [`io::ErrorKind::InvalidData`]) instead of waiting for a
/// writer for ever. A device, socket or directory is refused the same way.
/// The flag changes nothing for a regular file's reads.
pub(crate) fn open_regular(path: &Path) -> io::Result<fs::File> {
    let (file, kind) = open_without_waiting(path)?;
    if kind.is_file() {
        return Ok(file);
    }
    Err(io::Error::new(
        io::ErrorKind::InvalidData,
        // The path is the caller's to name (every caller's message does).
        format!("{}, not a regular file", kind_name(kind)),
    ))
}

/// Open `path` for reading with `O_NONBLOCK`, so that the open returns at
/// once whatever is there (a FIFO's open would otherwise wait for a
/// writer), and what it is, read through the handle (no race with a
/// rename between a look and the open).
pub(crate) fn open_without_waiting(path: &Path) -> io::Result<(fs::File, fs::FileType)> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let kind = file.metadata()?.file_type();
    Ok((file, kind))
}

/// The whole of the regular file at `path` ([`open_regular`]: a FIFO,
/// device, socket or directory there is an error, never a wait).
pub(crate) fn read_regular(path: &Path) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let mut file = open_regular(path)?;
    let mut bytes = Vec::with_capacity(file.metadata().map_or(0, |m| m.len() as usize));
    file.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// As [`read_regular`], as UTF-8 text (invalid UTF-8: `InvalidData`).
pub(crate) fn read_regular_text(path: &Path) -> io::Result<String> {
    String::from_utf8(read_regular(path)?)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

/// What a file type is, in words, for a message.
fn kind_name(kind: fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_file() {
        "a regular file"
    } else if kind.is_symlink() {
        "a symbolic link"
    } else if kind.is_dir() {
        "a directory"
    } else if kind.is_fifo() {
        "a FIFO"
    } else if kind.is_socket() {
        "a socket"
    } else if kind.is_block_device() || kind.is_char_device() {
        "a device"
    } else {
        "not a regular file"
    }
}

/// An error when `path` is there and not a regular file: every file the
/// tool writes is a new file renamed into place, and a symlink, device,
/// FIFO, socket or directory in its place is refused (never written
/// through, never replaced).
pub fn refuse_special(path: &Path) -> io::Result<()> {
    match special_kind(path) {
        None => Ok(()),
        Some(kind) => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} is {kind}, not a regular file; refusing to write through it or replace it \
                 (remove it, or write elsewhere)",
                path.display()
            ),
        )),
    }
}

/// A new temporary file at `tmp`, created exclusively (`O_CREAT | O_EXCL`:
/// never an existing file or a link planted at its name).
pub(crate) fn create_new(tmp: &Path) -> io::Result<fs::File> {
    fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(tmp)
}

/// Write through `fill` to a sibling temporary file (created exclusively),
/// optionally fsync it, then rename it over `path`. A `path` that is a
/// symlink, directory, FIFO, socket or device is refused
/// ([`refuse_special`]), before and again just before the rename.
pub(crate) fn write_atomically_with<F>(path: &Path, sync: bool, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut fs::File) -> io::Result<()>,
{
    refuse_special(path)?;
    let tmp = temporary_sibling(path);
    let result = (|| {
        // The parent directories are made only when the file cannot be
        // created without them (one system call per file saved when they exist).
        let mut file = match create_new(&tmp) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                match path.parent().filter(|p| !p.as_os_str().is_empty()) {
                    Some(parent) => fs::create_dir_all(parent)?,
                    None => return Err(e),
                }
                create_new(&tmp)?
            }
            other => other?,
        };
        fill(&mut file)?;
        file.flush()?;
        if sync {
            file.sync_all()?;
        }
        refuse_special(path)?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Write `bytes` to `path` atomically.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomically(path, |f| f.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_regular_file_is_read_back_and_a_fifo_is_refused_without_waiting() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("f");
        fs::write(&file, b"bytes").unwrap();
        assert_eq!(read_regular(&file).unwrap(), b"bytes");
        let link = dir.path().join("l");
        std::os::unix::fs::symlink(&file, &link).unwrap();
        assert_eq!(read_regular_text(&link).unwrap(), "bytes");
        let fifo = dir.path().join("p");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: a valid NUL-terminated path; mkfifo only makes a node.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        // No writer ever opens it: a blocking open would wait for ever.
        for (path, kind) in [
            (&fifo, "a FIFO"),
            (&dir.path().to_path_buf(), "a directory"),
        ] {
            let e = read_regular(path).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidData, "{kind}");
            assert_eq!(e.to_string(), format!("{kind}, not a regular file"));
        }
        assert_eq!(
            read_regular(&dir.path().join("absent")).unwrap_err().kind(),
            io::ErrorKind::NotFound
        );
    }

    #[test]
    fn writes_the_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/out.txt");
        write_bytes_atomically(&path, b"hello").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"hello");
        let entries: Vec<_> = fs::read_dir(path.parent().unwrap()).unwrap().collect();
        assert_eq!(entries.len(), 1);
    }

    #[test]
    fn a_symlink_or_fifo_in_the_place_of_the_file_is_refused_and_left_as_it_was() {
        let dir = tempfile::tempdir().unwrap();
        let outside = dir.path().join("outside.txt");
        fs::write(&outside, "keep me").unwrap();
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink(&outside, &link).unwrap();
        let err = write_bytes_atomically(&link, b"new").unwrap_err();
        assert!(
            err.to_string()
                .contains("is a symbolic link, not a regular file"),
            "{err}"
        );
        assert_eq!(fs::read_to_string(&outside).unwrap(), "keep me");
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: a valid NUL-terminated path; mkfifo only creates a node.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        let err = write_bytes_replacing(&fifo, b"x").unwrap_err();
        assert!(err.to_string().contains("is a FIFO"), "{err}");
        let err = write_bytes_atomically(dir.path(), b"x").unwrap_err();
        assert!(err.to_string().contains("is a directory"), "{err}");
        // Nothing is left behind: the outside file, the link, the FIFO.
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 3);
    }

    #[test]
    fn a_failed_fill_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        write_bytes_atomically(&path, b"old").unwrap();
        let err = write_atomically(&path, |_| Err(io::Error::other("boom")));
        assert!(err.is_err());
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
