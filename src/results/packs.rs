//! Record packs: the records of one lane batch in one file,
//! `runs/batch-<hash>.jsonl`, instead of one file per run.
//!
//! A lane batch's runs end together, so their records are stored together:
//! one file created and renamed instead of up to [`crate::lanes::LANES`],
//! which on ext4 is most of what storing a record costs. The store writes
//! compact packs ([`super::compact`]: the configuration once, per run what
//! differs, each line checked on its own); packs of older builds, each line
//! byte for byte what `runs/<run_id>.json` would hold (compact JSON with its
//! own `checksum`), are read as well. Either way an edited, truncated or
//! garbled line makes only its run absent. The pack is written to a
//! temporary name and renamed into place, so a killed batch leaves either
//! the whole pack or none of it.
//!
//! `<hash>` is the first 16 hex digits of the SHA-256 of the records'
//! checksums, one per line (see [`pack_name_of`]): packs of different
//! batches (other shards, other machines, a resumed batch) never share a
//! name, and two with one name are the same file.
//!
//! Which record stands for a run, when several are on disk: its single file
//! `runs/<run_id>.json` when there is one (a run that already had a record
//! is stored that way when it runs again, so the single file is always the
//! newest); otherwise its pack lines, in pack-name and line order: the
//! first trusted one of this model version that did not fail, else one of
//! another version that did not fail, else a failed one, else the first
//! line's reason for distrust.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::checksum::{sha256_hex, sound_checksum};
use super::compact::{CompactPack, HEADER_START, WholePack};
use super::error::{Distrust, PackError, RecordError, RecordPlace};
use super::layout::pack_name;
use super::record::{RecordWithoutConfig, RunRecord, verify_record, verify_record_without_config};
use crate::config::RunConfig;
use crate::sim::RunStatus;

/// A pack's file name, from the checksums of its records: the first 16
/// hex digits of the SHA-256 of the checksums, one per line. The
/// checksums fix the records, so it names the content as a hash of the
/// bytes would, for a fraction of the hashing.
pub(super) fn pack_name_of(checksums: &[String]) -> String {
    let mut lines = String::new();
    for checksum in checksums {
        lines.push_str(checksum);
        lines.push('\n');
    }
    pack_name(&sha256_hex(lines.as_bytes())[..16])
}

/// A pack of single-record text (each record's bytes, then a newline), as
/// the store wrote them before compact packs, and its file name: what
/// older results directories hold, which are still read.
#[cfg(test)]
pub(super) fn encode_pack<'a>(
    records: impl IntoIterator<Item = (&'a [u8], &'a str)>,
) -> (Vec<u8>, String) {
    let mut bytes = Vec::new();
    let mut checksums = Vec::new();
    for (record, checksum) in records {
        debug_assert!(!record.contains(&b'\n'), "compact JSON has no raw newline");
        bytes.extend_from_slice(record);
        bytes.push(b'\n');
        checksums.push(checksum.to_string());
    }
    (bytes, pack_name_of(&checksums))
}

/// One record found in a pack.
#[derive(Debug, Clone)]
pub(crate) struct PackedRecord {
    /// The pack file (one allocation for all of its lines).
    pub pack: Arc<Path>,
    /// Its line, from 1.
    pub line: usize,
    /// The verified record (its configuration is the planned run's), or
    /// why it cannot be trusted.
    pub record: Result<RecordWithoutConfig, Distrust>,
}

impl PackedRecord {
    /// The verified record with `config`, its planned run's, or why it
    /// cannot be trusted, naming its pack and line
    /// (`DIR/runs/batch-….jsonl line N: …`).
    pub(crate) fn into_record(self, config: Arc<RunConfig>) -> Result<RunRecord, RecordError> {
        self.into_record_without_config()
            .map(|r| r.with_config(config))
    }

    /// [`PackedRecord::into_record`] without the configuration.
    pub(crate) fn into_record_without_config(self) -> Result<RecordWithoutConfig, RecordError> {
        self.record.map_err(|why| RecordError::Untrusted {
            place: RecordPlace::PackLine {
                pack: self.pack.to_path_buf(),
                line: self.line,
            },
            why,
        })
    }

    /// Rank among the lines of one run: lower is preferred.
    fn rank(&self) -> u8 {
        match &self.record {
            Ok(r) if r.status != RunStatus::Failed && r.model_version == crate::MODEL_VERSION => 0,
            Ok(r) if r.status != RunStatus::Failed => 1,
            Ok(_) => 2,
            Err(_) => 3,
        }
    }
}

/// What `runs/` holds of the wanted runs, from one listing: the ids with a
/// single record file, and the pack lines of the others.
#[derive(Debug, Default)]
pub(crate) struct Listing {
    /// Ids with a file `runs/<id>.json`.
    pub singles: HashSet<String>,
    /// For each id without a single file, its preferred pack line, boxed:
    /// the map's table holds a pointer a slot, not a record (its spare
    /// slots cost 8 bytes each, not the size of one, at a million runs
    /// hundreds of MB).
    pub packed: HashMap<String, Box<PackedRecord>>,
    /// Pack lines (or packs) that name no run: unreadable or not JSON
    /// (`DIR/runs/batch-….jsonl line 3: not a run record (…)`).
    pub unreadable: Vec<PackError>,
    /// Every pack read, with the run ids of all its lines, wanted or not
    /// (for [`super::Store::remove_shadowed_packs`]).
    pub packs: Vec<PackIds>,
}

/// A pack and the runs its lines are of.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct PackIds {
    /// The pack file.
    pub path: PathBuf,
    /// The run id of each line; `None` when a line names no run (a pack
    /// with such a line is never removed: what it held is unknown).
    pub ids: Option<Vec<String>>,
}

impl Listing {
    /// Whether `id` has a record on disk (trusted or not).
    pub(crate) fn contains(&self, id: &str) -> bool {
        self.singles.contains(id) || self.packed.contains_key(id)
    }

    /// Add a pack read by [`PackRead::of`] (the packs are added in name
    /// order, whatever order they were read in: of two lines of one run,
    /// the one that ranks first is kept, the earlier one on a tie).
    /// `preferred` hears of each line as it becomes its run's preferred
    /// one (a later pack's line may still replace it, when it ranks
    /// first).
    pub(super) fn add_read(
        &mut self,
        read: PackRead,
        preferred: &mut dyn FnMut(&str, &PackedRecord),
    ) {
        self.unreadable.extend(read.unreadable);
        for (id, entry) in read.entries {
            match self.packed.get(&id) {
                Some(kept) if kept.rank() <= entry.rank() => {}
                _ => {
                    preferred(&id, &entry);
                    self.packed.insert(id, entry);
                }
            }
        }
        self.packs.push(read.ids);
    }
}

/// What one pack holds, read and checked on its own (so that packs can be
/// read in parallel and then added to a [`Listing`] in name order).
pub(crate) struct PackRead {
    /// Its lines that name no run.
    unreadable: Vec<PackError>,
    /// The lines of wanted runs without a single file, in line order.
    entries: Vec<(String, Box<PackedRecord>)>,
    /// The pack and the runs of all its lines.
    ids: PackIds,
}

impl PackRead {
    /// Read the pack at `path` with `bytes`: the lines of `wanted` runs that
    /// are not in `singles` (those have a file of their own) are checked.
    pub(crate) fn of(
        path: &Path,
        bytes: &[u8],
        wanted: &HashSet<&str>,
        singles: &HashSet<String>,
    ) -> Self {
        // Every line ends in a newline; a last line without one was cut
        // short (by hand: the writer renames whole files) and is checked
        // like the others.
        let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
        let mut lines = body.split(|&b| b == b'\n').enumerate();
        // A compact pack: its header first (see `super::compact`).
        let compact = if bytes.starts_with(HEADER_START) {
            lines.next().map(|(_, header)| CompactPack::open(header))
        } else {
            None
        };
        let mut unreadable = Vec::new();
        let mut entries = Vec::new();
        let mut ids = Some(Vec::new());
        let pack: Arc<Path> = Arc::from(path);
        for (n, line) in lines {
            let id = match &compact {
                Some(_) => CompactPack::run_id_of(line),
                None => run_id_of(line),
            };
            let Some(id) = id else {
                unreadable.push(PackError::NamesNoRun {
                    pack: path.to_path_buf(),
                    line: n + 1,
                });
                ids = None;
                continue;
            };
            if let Some(ids) = &mut ids {
                ids.push(id.clone());
            }
            if !wanted.contains(id.as_str()) || singles.contains(&id) {
                continue;
            }
            let record = match &compact {
                Some(Ok(header)) => header.record(line, &id),
                Some(Err(why)) => Err(why.clone()),
                None => verify_record_without_config(line, &id),
            };
            entries.push((
                id,
                Box::new(PackedRecord {
                    pack: Arc::clone(&pack),
                    line: n + 1,
                    record,
                }),
            ));
        }
        // A pack with no line of a run (only a header: not as the store
        // writes one) is kept, as one with a line that names no run is.
        if ids.as_ref().is_some_and(Vec::is_empty) {
            ids = None;
        }
        PackRead {
            unreadable,
            entries,
            ids: PackIds {
                path: path.to_path_buf(),
                ids,
            },
        }
    }
}

/// Reads records out of packs for `merge`, which copies each packed record
/// in as a file of its own; holds the last pack read, since a pack's runs
/// mostly come one after another.
#[derive(Debug, Default)]
pub(crate) struct PackLines {
    last: Option<(PathBuf, Vec<u8>)>,
    /// The last pack's header read whole, when it is a compact pack (read
    /// once for all the lines copied out of it).
    whole: Option<Result<WholePack, Distrust>>,
}

impl PackLines {
    /// The bytes of line `line` (from 1) of the pack at `path` as
    /// `runs/<id>.json` would hold them, and that record's checksum, when
    /// it is still a trusted record of run `id`: a line of single-record
    /// text as it is; a compact pack's line (see `super::compact`) as its
    /// whole record encoded again.
    pub(crate) fn trusted_line(
        &mut self,
        path: &Path,
        line: usize,
        id: &str,
    ) -> Result<(Vec<u8>, String), RecordError> {
        if self.last.as_ref().is_none_or(|(p, _)| p != path) {
            let bytes =
                crate::atomic::read_regular(path).map_err(|source| RecordError::Unreadable {
                    path: path.to_path_buf(),
                    source,
                })?;
            self.whole = bytes.starts_with(HEADER_START).then(|| {
                let header = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
                WholePack::open(header)
            });
            self.last = Some((path.to_path_buf(), bytes));
        }
        let bytes = self.last.as_ref().map_or(&[][..], |(_, b)| b.as_slice());
        let text = bytes
            .split(|&b| b == b'\n')
            .nth(line.saturating_sub(1))
            .filter(|_| line > 0)
            .ok_or_else(|| RecordError::NoLine {
                pack: path.to_path_buf(),
                line,
            })?;
        let untrusted = |why| RecordError::Untrusted {
            place: RecordPlace::PackLine {
                pack: path.to_path_buf(),
                line,
            },
            why,
        };
        if let Some(whole) = &self.whole {
            let whole = whole.as_ref().map_err(|why| untrusted(why.clone()))?;
            let mut record = whole.full_record(text, id).map_err(untrusted)?;
            let encoded = record
                .encode()
                .map_err(|e| untrusted(Distrust::NotARecord(e.to_string())))?;
            return Ok((encoded, record.checksum.unwrap_or_default()));
        }
        // As this writer writes it: its checksum read off it; otherwise (or
        // damaged) the full check says whether it holds, and which.
        let checksum = match sound_checksum(text, id) {
            Some(checksum) => checksum.to_string(),
            None => verify_record(text, id)
                .map_err(untrusted)?
                .checksum
                .unwrap_or_default(),
        };
        Ok((text.to_vec(), checksum))
    }
}

/// The `run_id` of a record's JSON, if it is JSON with one: read off the
/// start of a line as the store writes it (`{"run_id":"<id>",`, an id of
/// letters and digits), else parsed.
fn run_id_of(line: &[u8]) -> Option<String> {
    const PREFIX: &[u8] = b"{\"run_id\":\"";
    // A whole line as written ends the record's object with its checksum's
    // closing quote; a line cut short is parsed (and names no run).
    if line.ends_with(b"\"}")
        && let Some(rest) = line.strip_prefix(PREFIX)
        && let Some(end) = rest.iter().position(|&b| b == b'"')
        && rest.get(end + 1) == Some(&b',')
        && rest[..end].iter().all(u8::is_ascii_alphanumeric)
    {
        // Only letters and digits: the same text the parser would give.
        return std::str::from_utf8(&rest[..end]).ok().map(str::to_owned);
    }
    run_id_of_parsed(line)
}

fn run_id_of_parsed(line: &[u8]) -> Option<String> {
    #[derive(serde::Deserialize)]
    struct Id {
        run_id: String,
    }
    serde_json::from_slice::<Id>(line).ok().map(|i| i.run_id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::layout::is_pack_name;

    #[test]
    fn a_run_id_is_read_off_the_start_or_parsed() {
        assert_eq!(
            run_id_of(b"{\"run_id\":\"ab12\",\"x\":1}").as_deref(),
            Some("ab12")
        );
        // Not as the store writes it: parsed.
        assert_eq!(
            run_id_of(b"{ \"run_id\": \"ab12\" }").as_deref(),
            Some("ab12")
        );
        assert_eq!(
            run_id_of(b"{\"run_id\":\"a\\u0062\",\"x\":1}").as_deref(),
            Some("ab")
        );
        assert_eq!(run_id_of(b"{\"run_id\":\"ab12\"").as_deref(), None);
        assert_eq!(run_id_of(b"not json").as_deref(), None);
    }

    #[test]
    fn pack_names_are_recognised_and_nothing_else() {
        let (_, name) = encode_pack([(b"{}".as_slice(), "00")]);
        assert!(is_pack_name(&name), "{name}");
        assert_eq!(name.len(), "batch-".len() + 16 + ".jsonl".len());
        for other in [
            "batch-.jsonl",
            "batch-xyz.jsonl",
            "batch-0123.json",
            ".batch-0123.jsonl.tmp.1.0",
            "0123.json",
            "notes.jsonl",
        ] {
            assert!(!is_pack_name(other), "{other}");
        }
    }

    #[test]
    fn a_pack_is_its_records_one_per_line_and_named_by_their_checksums() {
        let records = [
            (b"{\"a\":1}".as_slice(), "c1"),
            (b"{\"b\":2}".as_slice(), "c2"),
        ];
        let (bytes, name) = encode_pack(records);
        assert_eq!(bytes, b"{\"a\":1}\n{\"b\":2}\n");
        // SHA-256 of "c1\nc2\n", by Python's hashlib.
        assert_eq!(name, "batch-a61ce11799a93485.jsonl");
        // Other records, another name.
        let (_, other) = encode_pack([records[0]]);
        assert_ne!(name, other);
    }
}
