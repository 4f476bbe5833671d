//! The completion stamp `DIR/.complete`: what lets a rerun with nothing to
//! do skip planning, reading the records and rebuilding the tables.
//!
//! A batch that ends with every run stored and ok or diverged (no failure,
//! not a shard, not `--networks-only`) writes, under the directory's
//! exclusive lock, one stamp: the key of what it ran (the experiment's
//! text and `--set` strings, [`crate::MODEL_VERSION`] and the digest of the
//! program itself) and one SHA-256 over every byte of the directory's
//! results as they were left ([`tree_digest`]), with the counts the run
//! printed. A later rerun with the same key, whose directory hashes to the
//! same digest, would find every record intact, run nothing and rebuild the
//! same tables: it prints the stamp's counts instead (see
//! `commands::run`). Any difference (a byte of a pack or a table, a file
//! added or taken away, another build of the program, an edited experiment)
//! and the rerun takes the whole path, which verifies each record as
//! always. So every per-record guarantee holds, with one hash over the
//! files in place of parsing and checking each of a million lines.
//!
//! The stamp is two lines: the JSON body and the SHA-256 of that line, so a
//! torn or hand-edited stamp is ignored, never believed. Every batch
//! removes it when it starts.

use std::fs;
use std::io::{self, Read};
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::lock::{LockMode, ResultsLock};
use crate::results::Layout;

/// The first field of every stamp; a stamp of another format is ignored.
const FORMAT: &str = "neurointerface completion stamp 1";

/// Largest stamp read, in bytes (a stamp holds at most a 30-group summary).
const MAX_STAMP_BYTES: u64 = 1 << 20;

/// What a rerun of a stamped directory would print: the counts of the
/// batch that wrote it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Completion {
    /// The plan's counts as `plan` words them (`commands::plan::counts`).
    pub counts: String,
    /// Runs in the plan.
    pub total: usize,
    /// Runs with status ok.
    pub ok: usize,
    /// Runs that diverged.
    pub diverged: usize,
    /// Groups of the summary table.
    pub groups: usize,
    /// The summary table as `run` prints it, when it is printed (at most
    /// 30 groups).
    pub summary: Option<String>,
}

/// What a stamp stands for: the inputs of the plan and the program that
/// ran it. Two equal keys plan the same runs with the same code.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RerunKey(String);

impl RerunKey {
    /// The key of the experiment `source` (its text and `--set` strings,
    /// [`crate::experiment::Plan::source_digest`]) run by this program: the
    /// digest of the running executable's bytes goes in, so a rebuild, even
    /// one that leaves [`crate::MODEL_VERSION`] alone, never trusts an older
    /// build's stamp.
    pub fn new(source_digest: &str) -> io::Result<Self> {
        let program = file_digest(&std::env::current_exe()?)?;
        Ok(Self::from_parts(source_digest, &program))
    }

    /// The key from its parts (tests use another program digest).
    fn from_parts(source_digest: &str, program_digest: &str) -> Self {
        let mut hasher = Sha256::new();
        for part in [
            FORMAT,
            &crate::MODEL_VERSION.to_string(),
            program_digest,
            source_digest,
        ] {
            hasher.update((part.len() as u64).to_le_bytes());
            hasher.update(part.as_bytes());
        }
        Self(crate::results::hex_digest(&hasher.finalize()))
    }
}

/// The stamp's first line.
#[derive(Debug, Serialize, Deserialize)]
struct Body {
    format: String,
    key: String,
    tree: String,
    completion: Completion,
}

/// The stamp of `lock`'s directory when it was written for `key` and the
/// directory still holds, byte for byte, what it held then; `None` in every
/// other case (no stamp, a torn or edited one, another key, any change).
/// Needs the exclusive lock, so that nothing changes while it looks.
pub fn completed(lock: &ResultsLock, key: &RerunKey) -> Option<Completion> {
    if lock.mode() != LockMode::Exclusive {
        return None;
    }
    let path = Layout::new(lock.dir()).completion_stamp();
    let file = crate::atomic::open_regular(&path).ok()?;
    let mut text = String::new();
    file.take(MAX_STAMP_BYTES).read_to_string(&mut text).ok()?;
    let (body, check) = text.strip_suffix('\n')?.split_once('\n')?;
    if crate::results::hex_digest(&Sha256::digest(body.as_bytes())) != check {
        return None;
    }
    let body: Body = serde_json::from_str(body).ok()?;
    if body.format != FORMAT || body.key != key.0 {
        return None;
    }
    (tree_digest(lock.dir())?.as_str() == body.tree).then_some(body.completion)
}

/// Stamp `lock`'s directory as complete for `key`, as it is now. Needs the
/// exclusive lock. A directory that cannot be hashed (it holds a link or a
/// special file) gets no stamp (its reruns take the whole path).
pub fn stamp(lock: &ResultsLock, key: &RerunKey, completion: &Completion) -> io::Result<()> {
    if lock.mode() != LockMode::Exclusive {
        return Ok(());
    }
    let path = Layout::new(lock.dir()).completion_stamp();
    crate::atomic::remove_if_present(&path)?;
    let Some(tree) = tree_digest(lock.dir()) else {
        return Ok(());
    };
    let body = serde_json::to_string(&Body {
        format: FORMAT.into(),
        key: key.0.clone(),
        tree,
        completion: completion.clone(),
    })
    .map_err(io::Error::other)?;
    let check = crate::results::hex_digest(&Sha256::digest(body.as_bytes()));
    crate::atomic::write_bytes_replacing(&path, format!("{body}\n{check}\n").as_bytes())
}

/// Remove `dir`'s stamp, if any: a batch does before it changes anything.
pub(crate) fn unstamp(dir: &Path) -> io::Result<()> {
    crate::atomic::remove_if_present(&Layout::new(dir).completion_stamp())
}

/// Top-level entries of a results directory that a run neither reads nor
/// writes, left out of the digest: the locks, the stamp (and its
/// temporaries), and what other commands keep there (`report`'s
/// `importance.parquet`, `tune`'s `search/`, `slurm`'s `slurm/`).
fn outside_the_run(name: &str) -> bool {
    name == crate::results::LOCK_FILE
        || Layout::is_shard_lock_name(name)
        || Layout::is_stamp_name(name)
        || name == crate::results::IMPORTANCE_TABLE
        || Layout::is_other_commands_dir(name)
}

/// One SHA-256 over every file of the results directory `dir` (but those
/// [`outside_the_run`]): each file's relative path, length and content
/// digest, in path order; the files are hashed in parallel on the current
/// rayon pool. `None` when the directory holds anything but regular files
/// and directories (a link, a FIFO, a device), or cannot be read.
pub(crate) fn tree_digest(dir: &Path) -> Option<String> {
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    let mut pending: Vec<(String, PathBuf)> = vec![(String::new(), dir.to_path_buf())];
    while let Some((prefix, folder)) = pending.pop() {
        for entry in fs::read_dir(&folder).ok()? {
            let entry = entry.ok()?;
            let name = entry.file_name().into_string().ok()?;
            if prefix.is_empty() && outside_the_run(&name) {
                continue;
            }
            let relative = format!("{prefix}{name}");
            let kind = entry.file_type().ok()?;
            if kind.is_dir() {
                pending.push((format!("{relative}/"), entry.path()));
            } else if kind.is_file() {
                files.push((relative, entry.path()));
            } else {
                return None;
            }
        }
    }
    files.sort_unstable();
    let digests: Vec<(u64, String)> = files
        .par_iter()
        .map(|(_, path)| {
            Some((
                fs::symlink_metadata(path).ok()?.len(),
                file_digest(path).ok()?,
            ))
        })
        .collect::<Option<_>>()?;
    let mut hasher = Sha256::new();
    for ((relative, _), (len, digest)) in files.iter().zip(&digests) {
        hasher.update(relative.as_bytes());
        hasher.update([0]);
        hasher.update(len.to_le_bytes());
        hasher.update(digest.as_bytes());
    }
    Some(crate::results::hex_digest(&hasher.finalize()))
}

/// SHA-256 of a regular file's bytes, streamed (a FIFO or device there is
/// an error, never a wait).
fn file_digest(path: &Path) -> io::Result<String> {
    let mut file = crate::atomic::open_regular(path)?;
    let mut hasher = Sha256::new();
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        match file.read(&mut buffer)? {
            0 => break,
            n => hasher.update(&buffer[..n]),
        }
    }
    Ok(crate::results::hex_digest(&hasher.finalize()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn completion() -> Completion {
        Completion {
            counts: "4 cells, 4 runs".into(),
            total: 4,
            ok: 3,
            diverged: 1,
            groups: 2,
            summary: Some("table\n".into()),
        }
    }

    fn results_dir() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        fs::create_dir_all(dir.path().join("runs")).unwrap();
        fs::write(dir.path().join("runs/batch-0.jsonl"), "a\nb\n").unwrap();
        fs::write(dir.path().join("runs.parquet"), "table").unwrap();
        dir
    }

    /// A results directory stamped for the key of ("source", "program"),
    /// under its exclusive lock (first, so that it is released before the
    /// directory is removed).
    fn stamped() -> (ResultsLock, RerunKey, tempfile::TempDir) {
        let dir = results_dir();
        let key = RerunKey::from_parts("source", "program");
        let lock = ResultsLock::acquire(dir.path(), LockMode::Exclusive).unwrap();
        stamp(&lock, &key, &completion()).unwrap();
        (lock, key, dir)
    }

    #[test]
    fn a_stamp_stands_while_nothing_changes() {
        let (lock, key, dir) = stamped();
        assert_eq!(completed(&lock, &key), Some(completion()));
        // What other commands keep there, and the locks, are not the run's.
        fs::write(dir.path().join(crate::results::IMPORTANCE_TABLE), "x").unwrap();
        fs::create_dir_all(dir.path().join("search")).unwrap();
        fs::write(dir.path().join("search/trials.parquet"), "x").unwrap();
        assert_eq!(completed(&lock, &key), Some(completion()));
        // Another key (another experiment text, another program) does not.
        assert_eq!(
            completed(&lock, &RerunKey::from_parts("source", "other")),
            None
        );
        assert_eq!(
            completed(&lock, &RerunKey::from_parts("edited", "program")),
            None
        );
    }

    #[test]
    fn any_change_to_the_results_voids_the_stamp() {
        type Change = fn(&Path);
        let changes: [(&str, Change); 6] = [
            ("a byte of a pack", |d| {
                fs::write(d.join("runs/batch-0.jsonl"), "a\nc\n").unwrap()
            }),
            ("a table's length", |d| {
                fs::write(d.join("runs.parquet"), "table!").unwrap()
            }),
            ("a file added", |d| {
                fs::write(d.join("runs/x.json"), "{}").unwrap()
            }),
            ("a file removed", |d| {
                fs::remove_file(d.join("runs.parquet")).unwrap()
            }),
            ("a file renamed", |d| {
                fs::rename(d.join("runs/batch-0.jsonl"), d.join("runs/batch-1.jsonl")).unwrap()
            }),
            ("a link in place of a file", |d| {
                fs::remove_file(d.join("runs.parquet")).unwrap();
                std::os::unix::fs::symlink("runs/batch-0.jsonl", d.join("runs.parquet")).unwrap()
            }),
        ];
        for (what, change) in changes {
            let (lock, key, dir) = stamped();
            change(dir.path());
            assert_eq!(completed(&lock, &key), None, "{what}");
        }
    }

    #[test]
    fn a_torn_or_edited_stamp_is_ignored() {
        let (lock, key, dir) = stamped();
        let path = Layout::new(dir.path()).completion_stamp();
        let text = fs::read_to_string(&path).unwrap();
        fs::write(&path, &text[..text.len() / 2]).unwrap();
        assert_eq!(completed(&lock, &key), None, "torn");
        fs::write(&path, text.replace("\"ok\":3", "\"ok\":4")).unwrap();
        assert_eq!(completed(&lock, &key), None, "edited");
        fs::write(&path, &text).unwrap();
        assert_eq!(completed(&lock, &key), Some(completion()), "restored");
        unstamp(dir.path()).unwrap();
        assert_eq!(completed(&lock, &key), None, "removed");
    }

    #[test]
    fn the_digest_is_the_sha256_of_its_lines() {
        // Independent of the walk: one file, hashed by hand.
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("runs.parquet"), "abc").unwrap();
        let file = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
        let mut hasher = Sha256::new();
        hasher.update(b"runs.parquet\0");
        hasher.update(3u64.to_le_bytes());
        hasher.update(file.as_bytes());
        let expected = crate::results::hex_digest(&hasher.finalize());
        assert_eq!(tree_digest(dir.path()), Some(expected));
    }
}
