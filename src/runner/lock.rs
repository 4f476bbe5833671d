//! One writer per experiment directory, with shards side by side.
//!
//! - An unsharded `run` and a `merge` take an **exclusive** lock on
//!   `DIR/<name>/.lock`.
//! - A shard K/N takes a **shared** lock on `.lock`, then an exclusive one
//!   on `.lock.shard-K-of-N`. Disjoint shards never block each other; the
//!   same shard twice, or a shard and an unsharded run or merge, do.
//!
//! Locks are `flock(2)` locks (std's [`File::try_lock`] and
//! [`File::try_lock_shared`]): the kernel drops them when the process ends,
//! however it ends, so a killed run never leaves a stale lock. Nothing
//! waits: a lock that is held is an error naming the holder. After taking a
//! lock, its holder writes `pid=… host=… holds=…` into the file it holds
//! exclusively (the shared `.lock` is left alone by shards), and the error
//! reads that back. On a cluster's shared filesystem flock works across
//! nodes on NFSv4 and on Lustre mounted with `flock`; the host tells which
//! node holds it.
//!
//! Lock files are never deleted while they may be in use (a deleted lock
//! file lets two processes lock two different files of one name). An
//! exclusive holder may delete the shard lock files
//! ([`ResultsLock::remove_shard_lock_files`]): no shard can hold one then.

use std::fmt;
use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{self, Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::cluster::ShardSpec;
use crate::results::Layout;

/// What the lock is taken for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LockMode {
    /// The whole directory: an unsharded `run`, or `merge`.
    Exclusive,
    /// One shard: shared on the directory, exclusive on the shard.
    Shard(ShardSpec),
}

/// Who holds a lock, as written into its file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Holder {
    /// Process id, when written.
    pub pid: Option<u32>,
    /// Host name, when written.
    pub host: Option<String>,
    /// `exclusive` or the shard `K/N`, when written.
    pub holds: Option<String>,
}

impl Holder {
    fn this_process(mode: LockMode) -> Self {
        Self {
            pid: Some(std::process::id()),
            host: host_name(),
            holds: Some(match mode {
                LockMode::Exclusive => "exclusive".to_owned(),
                LockMode::Shard(s) => s.to_string(),
            }),
        }
    }

    fn to_line(&self) -> String {
        let mut parts = Vec::new();
        if let Some(pid) = self.pid {
            parts.push(format!("pid={pid}"));
        }
        if let Some(host) = &self.host {
            parts.push(format!("host={host}"));
        }
        if let Some(holds) = &self.holds {
            parts.push(format!("holds={holds}"));
        }
        parts.join(" ") + "\n"
    }

    fn parse(text: &str) -> Self {
        let mut holder = Self {
            pid: None,
            host: None,
            holds: None,
        };
        for word in text.split_whitespace() {
            match word.split_once('=') {
                Some(("pid", v)) => holder.pid = v.parse().ok(),
                Some(("host", v)) => holder.host = Some(v.to_owned()),
                Some(("holds", v)) => holder.holds = Some(v.to_owned()),
                _ => {}
            }
        }
        holder
    }
}

impl fmt::Display for Holder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.holds.as_deref() {
            Some("exclusive") | None => f.write_str("a run or merge")?,
            Some(shard) => write!(f, "shard {shard}")?,
        }
        match self.pid {
            Some(pid) => write!(f, " (pid {pid}")?,
            None => f.write_str(" (pid not written yet")?,
        }
        if let Some(host) = &self.host {
            write!(f, " on {host}")?;
        }
        f.write_str(")")
    }
}

/// Why a lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Someone holds it.
    #[error("{} is in use by {} (lock file {}); wait for it to finish, or stop it", dir.display(), list(holders), path.display())]
    Busy {
        /// The experiment directory.
        dir: PathBuf,
        /// The lock file that is held.
        path: PathBuf,
        /// Who holds it, as far as known (at least one entry).
        holders: Vec<Holder>,
    },
    /// The lock file could not be created or locked.
    #[error("cannot lock {}: {source}", path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
}

fn list(holders: &[Holder]) -> String {
    let names: Vec<String> = holders.iter().map(Holder::to_string).collect();
    names.join(", ")
}

/// A held lock on an experiment directory; released when dropped (or when
/// the process ends).
#[derive(Debug)]
pub struct ResultsLock {
    dir: PathBuf,
    mode: LockMode,
    _main: File,
    _shard: Option<File>,
}

impl ResultsLock {
    /// Takes the lock of `mode` on the experiment directory `dir` (created
    /// if missing), or says who holds it.
    pub fn acquire(dir: &Path, mode: LockMode) -> Result<Self, LockError> {
        let main_path = Layout::new(dir).lock_file();
        let io_error = |path: &Path| {
            let path = path.to_path_buf();
            move |source| LockError::Io { path, source }
        };
        fs::create_dir_all(dir).map_err(io_error(dir))?;
        let mut main = open(&main_path).map_err(io_error(&main_path))?;
        match mode {
            LockMode::Exclusive => {
                match main.try_lock() {
                    Ok(()) => {}
                    Err(TryLockError::WouldBlock) => {
                        return Err(LockError::Busy {
                            dir: dir.to_path_buf(),
                            holders: holders_of_main(dir, &main_path),
                            path: main_path,
                        });
                    }
                    Err(TryLockError::Error(e)) => return Err(io_error(&main_path)(e)),
                }
                write_holder(&mut main, mode).map_err(io_error(&main_path))?;
                Ok(Self {
                    dir: dir.to_path_buf(),
                    mode,
                    _main: main,
                    _shard: None,
                })
            }
            LockMode::Shard(shard) => {
                match main.try_lock_shared() {
                    Ok(()) => {}
                    Err(TryLockError::WouldBlock) => {
                        return Err(LockError::Busy {
                            dir: dir.to_path_buf(),
                            holders: vec![read_holder(&main_path)],
                            path: main_path,
                        });
                    }
                    Err(TryLockError::Error(e)) => return Err(io_error(&main_path)(e)),
                }
                let shard_path = shard_lock_path(dir, shard);
                let mut file = open(&shard_path).map_err(io_error(&shard_path))?;
                match file.try_lock() {
                    Ok(()) => {}
                    Err(TryLockError::WouldBlock) => {
                        return Err(LockError::Busy {
                            dir: dir.to_path_buf(),
                            holders: vec![read_holder(&shard_path)],
                            path: shard_path,
                        });
                    }
                    Err(TryLockError::Error(e)) => return Err(io_error(&shard_path)(e)),
                }
                write_holder(&mut file, mode).map_err(io_error(&shard_path))?;
                Ok(Self {
                    dir: dir.to_path_buf(),
                    mode,
                    _main: main,
                    _shard: Some(file),
                })
            }
        }
    }

    /// The experiment directory it locks.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// How it is held.
    pub fn mode(&self) -> LockMode {
        self.mode
    }

    /// Deletes the `.lock.shard-*` files of earlier shards. Only an
    /// exclusive holder may (no shard can hold one meanwhile); a shard's
    /// call does nothing. Returns how many were deleted.
    pub fn remove_shard_lock_files(&self) -> io::Result<usize> {
        if self.mode != LockMode::Exclusive {
            return Ok(0);
        }
        let mut removed = 0;
        for path in shard_lock_files(&self.dir)? {
            match fs::remove_file(&path) {
                Ok(()) => removed += 1,
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            }
        }
        Ok(removed)
    }
}

/// `DIR/.lock.shard-K-of-N`.
pub fn shard_lock_path(dir: &Path, shard: ShardSpec) -> PathBuf {
    Layout::new(dir).shard_lock_file(shard)
}

/// Opens (creating) the lock file with `O_NOFOLLOW`: a symbolic link
/// there is refused, never followed (an outside file was overwritten
/// before), and so is anything but a regular file (a FIFO, a device, a
/// socket, a directory); `O_NONBLOCK` keeps a FIFO from hanging the open.
fn open(path: &Path) -> io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| {
            if e.raw_os_error() == Some(libc::ELOOP) {
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "it is a symbolic link, which the lock never follows; remove it",
                )
            } else {
                e
            }
        })?;
    if !file.metadata()?.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "it is not a regular file (a FIFO, device, socket or directory); remove it",
        ));
    }
    Ok(file)
}

fn write_holder(file: &mut File, mode: LockMode) -> io::Result<()> {
    file.set_len(0)?;
    file.rewind()?;
    file.write_all(Holder::this_process(mode).to_line().as_bytes())?;
    file.flush()
}

fn read_holder(path: &Path) -> Holder {
    let mut text = String::new();
    let opened = {
        use std::os::unix::fs::OpenOptionsExt;
        OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
            .open(path)
    };
    if let Ok(mut f) = opened
        && f.metadata().is_ok_and(|m| m.is_file())
    {
        let _ = f.read_to_string(&mut text);
    }
    Holder::parse(&text)
}

/// Who blocks an exclusive lock on `.lock`: an exclusive holder (whose
/// line is in `.lock`), or shards (each in its own held shard file).
fn holders_of_main(dir: &Path, main_path: &Path) -> Vec<Holder> {
    let probe = open(main_path);
    let shared_ok = probe.as_ref().is_ok_and(|f| f.try_lock_shared().is_ok());
    drop(probe);
    if !shared_ok {
        return vec![read_holder(main_path)];
    }
    let mut holders: Vec<Holder> = shard_lock_files(dir)
        .unwrap_or_default()
        .into_iter()
        .filter(|path| {
            // Held if we cannot lock it ourselves.
            open(path).is_ok_and(|f| matches!(f.try_lock(), Err(TryLockError::WouldBlock)))
        })
        .map(|path| read_holder(&path))
        .collect();
    if holders.is_empty() {
        // Released in between, or a shard between its two locks.
        holders.push(Holder {
            pid: None,
            host: None,
            holds: Some("a shard".to_owned()),
        });
    }
    holders.sort_by(|a, b| a.holds.cmp(&b.holds).then(a.pid.cmp(&b.pid)));
    holders
}

fn shard_lock_files(dir: &Path) -> io::Result<Vec<PathBuf>> {
    let mut paths = Vec::new();
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        if Layout::is_shard_lock_name(&entry.file_name().to_string_lossy()) {
            paths.push(entry.path());
        }
    }
    paths.sort();
    Ok(paths)
}

/// This machine's host name, from the kernel (Linux) or `$HOSTNAME`.
fn host_name() -> Option<String> {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_owned())
        .filter(|h| !h.is_empty() && !h.contains(char::is_whitespace))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::{Child, Command, Stdio};

    fn shard(k: u32, n: u32) -> LockMode {
        LockMode::Shard(ShardSpec::new(k, n).unwrap())
    }

    fn busy(result: Result<ResultsLock, LockError>) -> (PathBuf, Vec<Holder>, String) {
        match result {
            Err(e @ LockError::Busy { .. }) => {
                let message = e.to_string();
                let LockError::Busy { path, holders, .. } = e else {
                    unreachable!()
                };
                (path, holders, message)
            }
            other => panic!("expected Busy, got {other:?}"),
        }
    }

    #[test]
    fn a_second_exclusive_lock_is_refused_naming_the_holders_pid_until_the_first_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let first = ResultsLock::acquire(dir.path(), LockMode::Exclusive).unwrap();
        let (path, holders, message) = busy(ResultsLock::acquire(dir.path(), LockMode::Exclusive));
        assert_eq!(path, dir.path().join(".lock"));
        assert_eq!(holders.len(), 1);
        assert_eq!(holders[0].pid, Some(std::process::id()));
        assert_eq!(holders[0].holds.as_deref(), Some("exclusive"));
        let pid = std::process::id();
        assert!(
            message.starts_with(&format!(
                "{} is in use by a run or merge (pid {pid}",
                dir.path().display()
            )),
            "{message}"
        );
        assert!(
            message.ends_with("; wait for it to finish, or stop it"),
            "{message}"
        );
        // Shards are refused too, naming the same holder.
        let (_, holders, _) = busy(ResultsLock::acquire(dir.path(), shard(1, 2)));
        assert_eq!(holders[0].pid, Some(pid));
        drop(first);
        ResultsLock::acquire(dir.path(), LockMode::Exclusive).unwrap();
    }

    #[test]
    fn disjoint_shards_hold_together_and_block_an_exclusive_lock_which_names_them() {
        let dir = tempfile::tempdir().unwrap();
        let one = ResultsLock::acquire(dir.path(), shard(1, 3)).unwrap();
        let three = ResultsLock::acquire(dir.path(), shard(3, 3)).unwrap();
        // Shards of another N are disjoint files too.
        let other = ResultsLock::acquire(dir.path(), shard(2, 7)).unwrap();
        let (path, holders, message) = busy(ResultsLock::acquire(dir.path(), LockMode::Exclusive));
        assert_eq!(path, dir.path().join(".lock"));
        let held: Vec<&str> = holders
            .iter()
            .map(|h| h.holds.as_deref().unwrap())
            .collect();
        assert_eq!(held, ["1/3", "2/7", "3/3"]);
        let pid = std::process::id();
        assert!(
            message.contains(&format!("shard 1/3 (pid {pid}")),
            "{message}"
        );
        assert!(
            message.contains(&format!("shard 3/3 (pid {pid}")),
            "{message}"
        );
        // The same shard twice is refused, naming it.
        let (path, holders, _) = busy(ResultsLock::acquire(dir.path(), shard(3, 3)));
        assert_eq!(path, dir.path().join(".lock.shard-3-of-3"));
        assert_eq!(holders[0].holds.as_deref(), Some("3/3"));
        drop((one, three, other));
        let exclusive = ResultsLock::acquire(dir.path(), LockMode::Exclusive).unwrap();
        // An exclusive holder may clear the shard files; a shard may not.
        assert_eq!(exclusive.remove_shard_lock_files().unwrap(), 3);
        assert!(!dir.path().join(".lock.shard-1-of-3").exists());
        drop(exclusive);
        let s = ResultsLock::acquire(dir.path(), shard(1, 3)).unwrap();
        assert_eq!(s.remove_shard_lock_files().unwrap(), 0);
        assert!(dir.path().join(".lock.shard-1-of-3").exists());
    }

    #[test]
    fn the_holder_is_written_into_the_file_it_holds_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let _lock = ResultsLock::acquire(dir.path(), shard(2, 5)).unwrap();
        let text = fs::read_to_string(dir.path().join(".lock.shard-2-of-5")).unwrap();
        assert!(
            text.starts_with(&format!("pid={} ", std::process::id())),
            "{text}"
        );
        assert!(text.trim_end().ends_with("holds=2/5"), "{text}");
        // Shards leave the shared file alone.
        assert_eq!(fs::read_to_string(dir.path().join(".lock")).unwrap(), "");
        let parsed = Holder::parse("pid=42 host=node7 holds=3/7\n");
        assert_eq!(parsed.to_string(), "shard 3/7 (pid 42 on node7)");
        assert_eq!(
            Holder::parse("").to_string(),
            "a run or merge (pid not written yet)"
        );
    }

    /// A child process (util-linux `flock`, which takes the same flock(2)
    /// locks) holds `file` in `mode` after writing `line` into it, until
    /// killed. Returns once it holds the lock.
    fn child_holding(dir: &Path, file: &str, flag: &str, line: &str) -> Child {
        let ready = dir.join(format!("{file}.ready"));
        let script = format!(
            "exec 9<>'{f}'; flock {flag} 9; printf '{line}' > '{f}'; touch '{r}'; exec sleep 60",
            f = dir.join(file).display(),
            r = ready.display()
        );
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(script)
            .stdin(Stdio::null())
            .spawn()
            .expect("sh and flock(1) are available");
        for _ in 0..500 {
            if ready.exists() {
                return child;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        let _ = child.kill();
        let _ = child.wait();
        panic!("child never took the lock");
    }

    #[test]
    fn locks_held_by_another_process_are_seen_and_released_when_it_dies() {
        let dir = tempfile::tempdir().unwrap();
        let mut child = child_holding(
            dir.path(),
            ".lock",
            "-x",
            "pid=4242 host=elsewhere holds=exclusive\\n",
        );
        let (_, holders, message) = busy(ResultsLock::acquire(dir.path(), LockMode::Exclusive));
        assert_eq!(holders[0].pid, Some(4242));
        assert!(
            message.contains("a run or merge (pid 4242 on elsewhere)"),
            "{message}"
        );
        busy(ResultsLock::acquire(dir.path(), shard(1, 2)));
        child.kill().unwrap();
        child.wait().unwrap();
        // The kernel dropped the dead process's lock.
        ResultsLock::acquire(dir.path(), LockMode::Exclusive).unwrap();

        // A child shard (shared on .lock, exclusive on its shard file).
        let mut main = child_holding(dir.path(), ".lock", "-s", "");
        let mut own = child_holding(
            dir.path(),
            ".lock.shard-2-of-2",
            "-x",
            "pid=777 host=n2 holds=2/2\\n",
        );
        let _mine = ResultsLock::acquire(dir.path(), shard(1, 2)).unwrap();
        let (_, holders, _) = busy(ResultsLock::acquire(dir.path(), shard(2, 2)));
        assert_eq!(holders[0].pid, Some(777));
        let (_, holders, message) = busy(ResultsLock::acquire(dir.path(), LockMode::Exclusive));
        let pids: Vec<Option<u32>> = holders.iter().map(|h| h.pid).collect();
        assert_eq!(pids, [Some(std::process::id()), Some(777)], "{message}");
        for c in [&mut main, &mut own] {
            c.kill().unwrap();
            c.wait().unwrap();
        }
    }
}
