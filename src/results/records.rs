//! The run records of a results directory (`runs/`): each run's record
//! stored the moment it ends, atomically, as a file of its own or as a line
//! of its lane batch's pack ([`super::packs`]); read back through one
//! listing of the folder, each record verified against its checksum.

use std::collections::HashSet;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rayon::prelude::*;

use super::checksum::verify_file;
use super::compact;
use super::error::{Distrust, PackError, RecordError, RecordPlace, StoreError, TrajectoryError};
use super::id_set::IdSet;
use super::layout::{Layout, is_pack_name, single_record_id};
use super::manifest::ShardManifest;
use super::packs::{Listing, PackIds, PackRead, PackedRecord, pack_name_of};
use super::record::{RecordWithoutConfig, RunRecord, verify_record, verify_record_without_config};
use crate::atomic::{temporary_sibling, write_bytes_new, write_bytes_replacing};
use crate::cluster::ShardSpec;
use crate::config::RunConfig;

/// The results directory of one experiment, as a store of run records.
#[derive(Debug, Clone)]
pub(crate) struct Store {
    layout: Layout,
    /// Run ids that had no record in `runs/` when the batch listed it
    /// ([`Store::with_absent`]): [`Store::save`] writes theirs without first
    /// removing an old file (one system call less per run).
    absent: Option<Arc<IdSet>>,
}

fn io_error(path: &Path) -> impl FnOnce(io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Packs read and checked in parallel at a time by [`Store::listing`] (a
/// pack of a lane batch is a few kB, so a chunk holds about a MB).
const PACKS_READ_AT_ONCE: usize = 256;

impl Store {
    /// Open (creating) `dir` with its `runs/` and `trajectories/` folders.
    pub(crate) fn open(dir: &Path) -> Result<Self, StoreError> {
        let store = Self::at(dir);
        store.create(&[store.layout.records_dir(), store.layout.trajectories_dir()])?;
        store.remove_stale_temporaries();
        Ok(store)
    }

    /// `dir` to read from, creating nothing.
    pub(crate) fn at(dir: &Path) -> Self {
        Self {
            layout: Layout::new(dir),
            absent: None,
        }
    }

    /// Open (creating) `dir` as one of several writers (a shard): as
    /// [`Store::open`], but leaves every temporary file alone, since other
    /// shards, maybe on other machines, may be writing theirs.
    pub(crate) fn open_shared(dir: &Path) -> Result<Self, StoreError> {
        let store = Self::at(dir);
        let l = &store.layout;
        store.create(&[l.records_dir(), l.trajectories_dir(), l.shards_dir()])?;
        Ok(store)
    }

    fn create(&self, dirs: &[PathBuf]) -> Result<(), StoreError> {
        for path in dirs {
            fs::create_dir_all(path).map_err(io_error(path))?;
        }
        Ok(())
    }

    /// The paths of the directory.
    pub(crate) fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Write `experiment.yaml` only when there is none (a shard: the first
    /// one writes it, by an atomic hard link, the others leave it).
    pub(crate) fn write_experiment_if_absent(&self, text: &str) -> Result<(), StoreError> {
        let path = self.layout.experiment_file();
        if path.exists() {
            return Ok(());
        }
        let temporary = temporary_sibling(&path);
        crate::atomic::create_new(&temporary)
            .and_then(|mut f| std::io::Write::write_all(&mut f, text.as_bytes()))
            .map_err(io_error(&temporary))?;
        let linked = fs::hard_link(&temporary, &path);
        let _ = fs::remove_file(&temporary);
        match linked {
            Err(e) if e.kind() != io::ErrorKind::AlreadyExists => Err(io_error(&path)(e)),
            _ => Ok(()),
        }
    }

    /// Write the shard's manifest `shards/shard-K-of-N.json`: its run
    /// count, and, once finished, its counts of ok, diverged and failed runs.
    pub(crate) fn write_manifest(
        &self,
        shard: ShardSpec,
        runs: usize,
        finished: Option<[usize; 3]>,
    ) -> Result<(), StoreError> {
        let path = self.layout.shard_manifest(shard);
        let manifest = ShardManifest {
            shard: shard.to_string(),
            runs,
            finished: finished.is_some(),
            ok: finished.map(|c| c[0]),
            diverged: finished.map(|c| c[1]),
            failed: finished.map(|c| c[2]),
        };
        let bytes = serde_json::to_vec(&manifest).map_err(|source| StoreError::Encode {
            path: path.clone(),
            source,
        })?;
        write_bytes_replacing(&path, &bytes).map_err(io_error(&path))
    }

    /// Remove temporary files left by a process that was killed mid-write
    /// (`.<name>.tmp.<pid>.<n>` whose pid is no longer running), so that a
    /// killed batch's partial trajectory does not linger. Temporaries of a
    /// live process (another batch on the same directory) are left alone;
    /// where liveness cannot be told (no `/proc`), nothing is removed.
    fn remove_stale_temporaries(&self) {
        if !Path::new("/proc/self").exists() {
            return;
        }
        for sub in [self.layout.records_dir(), self.layout.trajectories_dir()] {
            let Ok(entries) = fs::read_dir(sub) else {
                continue;
            };
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                let Some(rest) = name.strip_prefix('.').and_then(|n| n.split_once(".tmp.")) else {
                    continue;
                };
                let pid = rest.1.split('.').next().and_then(|p| p.parse::<u32>().ok());
                if let Some(pid) = pid
                    && !Path::new(&format!("/proc/{pid}")).exists()
                {
                    let _ = fs::remove_file(entry.path());
                }
            }
        }
    }

    /// The experiment's directory.
    pub(crate) fn dir(&self) -> &Path {
        self.layout.dir()
    }

    /// `runs/<id>.json`.
    pub(crate) fn record_path(&self, id: &str) -> PathBuf {
        self.layout.record(id)
    }

    /// `trajectories/<id>.parquet`.
    pub(crate) fn trajectory_path(&self, id: &str) -> PathBuf {
        self.layout.trajectory(id)
    }

    /// What `runs/` holds of the runs in `wanted`, from one listing of the
    /// folder: the ids with a record file (`<id>.json`; temporaries and other
    /// files are left out) and the records of the others found in packs
    /// (`batch-<hash>.jsonl`, each read once, in name order), so that
    /// records of runs no longer planned cost no memory: `None` when the
    /// folder cannot be listed.
    pub(crate) fn listing(&self, wanted: &HashSet<&str>) -> Option<Listing> {
        self.listing_observed(wanted, &mut |_, _| {})
    }

    /// [`Store::listing`], telling `preferred` of each pack line as it
    /// becomes its run's preferred one, pack by pack as they are read (a
    /// batch lets go of what a run no longer needs once its stored record
    /// is found, while the rest are still being read).
    pub(crate) fn listing_observed(
        &self,
        wanted: &HashSet<&str>,
        preferred: &mut dyn FnMut(&str, &PackedRecord),
    ) -> Option<Listing> {
        let entries = fs::read_dir(self.layout.records_dir()).ok()?;
        let mut listing = Listing::default();
        let mut packs = Vec::new();
        for entry in entries {
            let name = entry.ok()?.file_name();
            let Some(name) = name.to_str() else { continue };
            if let Some(id) = single_record_id(name)
                && wanted.contains(id)
            {
                listing.singles.insert(id.to_string());
            } else if is_pack_name(name) {
                packs.push(self.layout.pack(name));
            }
        }
        packs.sort();
        // Packs are read and checked in parallel, a chunk at a time (so at
        // most a chunk's bytes are held at once), and added in name order:
        // the listing is the same whatever the number of threads.
        for chunk in packs.chunks(PACKS_READ_AT_ONCE) {
            let read: Vec<Result<PackRead, PackError>> = chunk
                .par_iter()
                .map(|pack| match crate::atomic::read_regular(pack) {
                    Ok(bytes) => Ok(PackRead::of(pack, &bytes, wanted, &listing.singles)),
                    Err(source) => Err(PackError::Unreadable {
                        path: pack.clone(),
                        source,
                    }),
                })
                .collect();
            for pack in read {
                match pack {
                    Ok(read) => listing.add_read(read, preferred),
                    Err(why) => listing.unreadable.push(why),
                }
            }
        }
        Some(listing)
    }

    /// Remove the packs every line of which is of a run that now has a
    /// file of its own (which stands for it instead: see
    /// [`super::packs`]), e.g. after `--force` reran a grid stored in
    /// packs; the number removed. Only under the exclusive lock (no other
    /// writer): a shard never calls it. Packs with a line that names no run
    /// are kept.
    pub(crate) fn remove_shadowed_packs(&self, packs: &[PackIds]) -> usize {
        let Ok(entries) = fs::read_dir(self.layout.records_dir()) else {
            return 0;
        };
        let singles: HashSet<String> = entries
            .flatten()
            .filter_map(|e| single_record_id(e.file_name().to_str()?).map(String::from))
            .collect();
        packs
            .iter()
            .filter(|pack| {
                pack.ids
                    .as_ref()
                    .is_some_and(|ids| ids.iter().all(|id| singles.contains(id)))
            })
            .filter(|pack| fs::remove_file(&pack.path).is_ok())
            .count()
    }

    /// As [`Store::load_listed`], moving a packed record out of `listing`
    /// instead of copying it (so that a resumed batch holds each stored
    /// record once).
    pub(crate) fn take_listed(
        &self,
        listing: &mut Listing,
        id: &str,
        config: &Arc<RunConfig>,
    ) -> Result<Option<RunRecord>, RecordError> {
        Ok(self
            .take_listed_without_config(listing, id)?
            .map(|r| r.with_config(Arc::clone(config))))
    }

    /// [`Store::take_listed`] without the configuration: what a batch keeps
    /// of a stored record (the plan's run has the configuration, until the
    /// batch frees it).
    pub(crate) fn take_listed_without_config(
        &self,
        listing: &mut Listing,
        id: &str,
    ) -> Result<Option<RecordWithoutConfig>, RecordError> {
        if listing.singles.contains(id) {
            return self.load_planned_without_config(id);
        }
        listing.packed.remove(id).map_or(Ok(None), |packed| {
            packed.into_record_without_config().map(Some)
        })
    }

    /// The stored record of a planned run as [`Store::load_planned`], where
    /// `listing` says it is: its single file, else its pack line (`Err`
    /// naming the pack and line).
    pub(crate) fn load_listed(
        &self,
        listing: &Listing,
        id: &str,
        config: &Arc<RunConfig>,
    ) -> Result<Option<RunRecord>, RecordError> {
        if listing.singles.contains(id) {
            return self.load_planned(id, config);
        }
        listing.packed.get(id).cloned().map_or(Ok(None), |packed| {
            packed.into_record(Arc::clone(config)).map(Some)
        })
    }

    /// This store, told that the records of `ids` are not on disk (a
    /// listing of this batch's, under its lock), so that [`Store::save`]
    /// renames theirs into place without first removing an old file. Were
    /// one written meanwhile, the rename still replaces it atomically, only
    /// more slowly (see [`write_bytes_replacing`]).
    pub(crate) fn with_absent(self, ids: impl Into<IdSet>) -> Self {
        Self {
            absent: Some(Arc::new(ids.into())),
            ..self
        }
    }

    /// The stored record of a run: `Ok(None)` when there is none, `Err`
    /// with the reason when there is one that cannot be trusted (unreadable,
    /// not JSON, another run's, no checksum or a checksum that does not match
    /// its content; see [`RunRecord::checksum`]).
    pub(crate) fn load(&self, id: &str) -> Result<Option<RunRecord>, RecordError> {
        self.load_with(id, verify_record)
    }

    /// [`Store::load`] of a planned run, with `config`, the plan's
    /// configuration of the run (which its id stands for): the stored
    /// configuration is covered by the checksum but not parsed.
    pub(crate) fn load_planned(
        &self,
        id: &str,
        config: &Arc<RunConfig>,
    ) -> Result<Option<RunRecord>, RecordError> {
        Ok(self
            .load_planned_without_config(id)?
            .map(|r| r.with_config(Arc::clone(config))))
    }

    /// [`Store::load_planned`] without the configuration.
    pub(crate) fn load_planned_without_config(
        &self,
        id: &str,
    ) -> Result<Option<RecordWithoutConfig>, RecordError> {
        self.load_with(id, verify_record_without_config)
    }

    /// The stored record of run `id`, read by `verify`.
    fn load_with<R>(
        &self,
        id: &str,
        verify: impl FnOnce(&[u8], &str) -> Result<R, Distrust>,
    ) -> Result<Option<R>, RecordError> {
        let path = self.record_path(id);
        let text = match crate::atomic::read_regular(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(RecordError::Unreadable { path, source }),
        };
        verify(&text, id)
            .map(Some)
            .map_err(|why| RecordError::Untrusted {
                place: RecordPlace::File(path),
                why,
            })
    }

    /// Whether the part file of `record` is there with the bytes it was
    /// written with (`Err`: why not).
    pub(crate) fn verify_trajectory<C>(
        &self,
        record: &RunRecord<C>,
    ) -> Result<(), TrajectoryError> {
        let path = self.trajectory_path(&record.run_id);
        verify_file(&path, record.trajectory_sha256.as_deref())
            .map_err(|why| TrajectoryError { path, why })
    }

    /// Store a record atomically (see [`write_bytes_replacing`]), first
    /// setting its [`RunRecord::checksum`].
    pub(crate) fn save(&self, record: &mut RunRecord) -> Result<(), StoreError> {
        let bytes = self.encode(record)?;
        self.write_single(&record.run_id, &bytes)
    }

    /// Store the records of one lane batch, first setting their checksums:
    /// those of runs with no record on disk (see [`Store::with_absent`]) in
    /// one compact pack `runs/batch-<hash>.jsonl` written atomically
    /// (`super::compact`), when there are two or more; every other one as
    /// [`Store::save`] does. The outcome of each, in the order of `records`.
    pub(crate) fn save_batch(&self, records: &mut [RunRecord]) -> Vec<Result<(), StoreError>> {
        let mut packed: Vec<usize> = (0..records.len())
            .filter(|&i| self.is_absent(&records[i].run_id))
            .collect();
        if packed.len() < 2 {
            packed.clear();
        }
        let mut outcomes: Vec<Result<(), StoreError>> = Vec::with_capacity(records.len());
        for (i, record) in records.iter_mut().enumerate() {
            outcomes.push(if packed.contains(&i) {
                Ok(())
            } else {
                self.save(record)
            });
        }
        if packed.is_empty() {
            return outcomes;
        }
        let in_pack: Vec<&RunRecord> = packed.iter().map(|&i| &records[i]).collect();
        let written = compact::encode(&in_pack)
            .map_err(|e| (self.layout.records_dir(), io::Error::from(e)))
            .and_then(|encoded| {
                let path = self.layout.pack(&pack_name_of(&encoded.checksums));
                write_bytes_new(&path, &encoded.bytes)
                    .map(|()| encoded.checksums)
                    .map_err(|e| (path, e))
            });
        match written {
            Ok(checksums) => {
                for (&i, checksum) in packed.iter().zip(checksums) {
                    records[i].checksum = Some(checksum);
                }
            }
            Err((path, e)) => {
                // One error for each run of the pack (an io::Error is not Clone).
                let message = e.to_string();
                for &i in &packed {
                    outcomes[i] = Err(StoreError::Io {
                        path: path.clone(),
                        source: io::Error::new(e.kind(), message.clone()),
                    });
                }
            }
        }
        outcomes
    }

    /// The bytes of `record`'s file, after setting its checksum.
    fn encode(&self, record: &mut RunRecord) -> Result<Vec<u8>, StoreError> {
        record.encode().map_err(|source| StoreError::Encode {
            path: self.record_path(&record.run_id),
            source,
        })
    }

    /// Whether the listing found no record of run `id` on disk
    /// ([`Store::with_absent`]).
    fn is_absent(&self, id: &str) -> bool {
        self.absent.as_ref().is_some_and(|ids| ids.contains(id))
    }

    /// Write `runs/<id>.json` atomically: without removing an old file first
    /// when the listing found none ([`Store::with_absent`]).
    fn write_single(&self, id: &str, bytes: &[u8]) -> Result<(), StoreError> {
        let path = self.record_path(id);
        if self.is_absent(id) {
            write_bytes_new(&path, bytes)
        } else {
            write_bytes_replacing(&path, bytes)
        }
        .map_err(io_error(&path))
    }

    /// Write `experiment.yaml` atomically (see [`write_bytes_replacing`]).
    pub(crate) fn write_experiment(&self, text: &str) -> Result<PathBuf, StoreError> {
        let path = self.layout.experiment_file();
        write_bytes_replacing(&path, text.as_bytes()).map_err(io_error(&path))?;
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::config::RunConfig;
    use crate::metrics::Metrics;
    use crate::results::checksum::{record_checksum, sha256_hex};
    use crate::results::error::Distrust;
    use crate::results::packs::encode_pack;
    use crate::sim::RunStatus;

    /// The plan's configuration of every test run (the records' own).
    fn planned() -> Arc<RunConfig> {
        Arc::new(RunConfig::default())
    }

    fn record(id: &str, values: &[f64; 15]) -> RunRecord {
        let v = |i: usize| Some(values[i]);
        RunRecord {
            run_id: id.into(),
            model_version: crate::MODEL_VERSION,
            status: RunStatus::Ok,
            error: None,
            diverged_at: v(0),
            steps: 3,
            metrics: Metrics {
                rms_position_error: v(1),
                max_position_error: v(2),
                final_position_error: v(3),
                rms_heading_error: v(4),
                iae_position: v(5),
                rms_position_error_before_change: v(6),
                rms_position_error_after_change: v(7),
                max_position_error_after_change: v(8),
                control_effort: v(9),
                max_abs_torque: v(10),
                nn_train_rmse: v(11),
                nn_validation_rmse: v(12),
            },
            wall_ms: values[13],
            sim_ms: values[14],
            trajectory: None,
            config: Arc::new(RunConfig::default()),
            trajectory_sha256: None,
            checksum: None,
        }
    }

    /// 100,005 finite f64 (random bit patterns, so subnormals and every
    /// exponent, plus ±0, MIN_POSITIVE, the smallest subnormal, ±MAX)
    /// through `save` and `load` of a real store: bit-identical.
    #[test]
    fn every_finite_f64_comes_back_from_a_record_bit_identical() {
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        let mut values = vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            f64::from_bits(1),
            f64::MAX,
            f64::MIN,
            1.3100618183836515e-2,
        ];
        while values.len() < 100_005 {
            let x = f64::from_bits(rng.next_u64());
            if x.is_finite() {
                values.push(x);
            }
            // Subnormals are rare among random bit patterns: add some.
            if values.len() % 7 == 0 {
                values.push(f64::from_bits(rng.next_u64() & 0x800f_ffff_ffff_ffff));
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        for (n, chunk) in values.chunks(15).enumerate() {
            let mut chunk_values = [1.0; 15];
            chunk_values[..chunk.len()].copy_from_slice(chunk);
            let id = format!("r{}", n % 64);
            let mut written = record(&id, &chunk_values);
            store.save(&mut written).unwrap();
            let read = store.load(&id).unwrap().expect("stored");
            let bits = |r: &RunRecord| {
                let m = &r.metrics;
                [
                    r.diverged_at,
                    m.rms_position_error,
                    m.max_position_error,
                    m.final_position_error,
                    m.rms_heading_error,
                    m.iae_position,
                    m.rms_position_error_before_change,
                    m.rms_position_error_after_change,
                    m.max_position_error_after_change,
                    m.control_effort,
                    m.max_abs_torque,
                    m.nn_train_rmse,
                    m.nn_validation_rmse,
                    Some(r.wall_ms),
                    Some(r.sim_ms),
                ]
                .map(|x| x.unwrap().to_bits())
            };
            assert_eq!(bits(&read), bits(&written), "chunk {n}");
            assert_eq!(bits(&read), chunk_values.map(f64::to_bits));
        }
    }

    /// `save` serialises once and splices the checksum in; the file must be
    /// byte for byte what the three-pass way (tree, canonical text, record
    /// with its checksum) writes.
    #[test]
    fn the_spliced_record_is_the_three_pass_record() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let mut values = [0.0; 15];
        for (i, v) in values.iter_mut().enumerate() {
            *v = (i as f64 + 0.1) * 1.3100618183836515e-2 - 0.05;
        }
        let mut written = record("s", &values);
        written.error = Some("a \"quoted\" message, with \\ and \u{e9}".into());
        store.save(&mut written).unwrap();
        let on_disk = fs::read(store.record_path("s")).unwrap();
        let mut slow = written.clone();
        slow.checksum = None;
        let checksum = record_checksum(serde_json::to_value(&slow).unwrap()).unwrap();
        assert_eq!(written.checksum.as_deref(), Some(checksum.as_str()));
        slow.checksum = Some(checksum);
        assert_eq!(
            String::from_utf8(on_disk).unwrap(),
            String::from_utf8(serde_json::to_vec(&slow).unwrap()).unwrap()
        );
    }

    /// The fast check (the bytes as written, hashed, parsed once) and the
    /// full one (through a JSON value, serialised again) agree: the same
    /// record from the store's bytes, and a record of the same content in
    /// another layout (pretty-printed, so the fast check does not apply)
    /// still verifies, through the full check.
    #[test]
    fn the_fast_and_the_full_record_checks_agree() {
        let mut values = [0.0; 15];
        for (i, v) in values.iter_mut().enumerate() {
            *v = (i as f64 + 0.3) * 7.1e-3 - 0.02;
        }
        let mut written = record("f", &values);
        written.error = Some("a \"quoted\" message".into());
        let bytes = written.encode().unwrap();
        assert!(crate::results::checksum::is_sound_as_written(&bytes, "f"));
        let fast = crate::results::record::verify_record(&bytes, "f").unwrap();
        let value = crate::results::checksum::verified_record_json(&bytes).unwrap();
        let full: RunRecord = serde_json::from_value(value).unwrap();
        assert_eq!(fast, full);
        assert_eq!(fast, written);
        let pretty = serde_json::to_vec_pretty(
            &serde_json::from_slice::<serde_json::Value>(&bytes).unwrap(),
        )
        .unwrap();
        assert!(!crate::results::checksum::is_sound_as_written(&pretty, "f"));
        assert_eq!(
            crate::results::record::verify_record(&pretty, "f").unwrap(),
            written
        );
        // Another run's id: refused by both.
        assert!(crate::results::record::verify_record(&bytes, "g").is_err());
    }

    fn stored_text(store: &Store) -> String {
        let mut written = record("a", &[0.0018; 15]);
        store.save(&mut written).unwrap();
        assert!(store.load("a").unwrap().is_some());
        fs::read_to_string(store.record_path("a")).unwrap()
    }

    /// Each edit of a stored record makes it untrusted (each was reported
    /// as is before records had checksums).
    #[test]
    fn an_edited_record_is_not_trusted() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let text = stored_text(&store);
        let edits = [
            text.replacen(
                "\"rms_position_error\":0.0018",
                "\"rms_position_error\":123.456",
                1,
            ),
            text.replacen("\"status\":\"ok\"", "\"status\":\"diverged\"", 1),
            text.replacen("\"max_abs_torque\":0.0018,", "", 1),
            text.replacen("\"mass\":10.0", "\"mass\":11.0", 1),
        ];
        for edited in edits {
            assert_ne!(edited, text);
            fs::write(store.record_path("a"), &edited).unwrap();
            let why = store.load("a").unwrap_err();
            assert!(
                matches!(
                    &why,
                    RecordError::Untrusted {
                        why: Distrust::Mismatch,
                        ..
                    }
                ),
                "{why}"
            );
            assert!(why.to_string().contains("checksum does not match"), "{why}");
        }
        // A record of an older build (no checksum) is not trusted either.
        let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
        value.as_object_mut().unwrap().shift_remove("checksum");
        fs::write(store.record_path("a"), value.to_string()).unwrap();
        let why = store.load("a").unwrap_err().to_string();
        assert!(why.contains("no checksum"), "{why}");
        fs::write(store.record_path("a"), &text).unwrap();
        assert!(store.load("a").unwrap().is_some());
        assert!(store.load("b").unwrap().is_none());
    }

    /// One listing names the stored records of the wanted runs, never
    /// temporaries, other files or runs not wanted; a record saved for an id the listing called absent is written
    /// whole, also when a file appeared under its name meanwhile.
    #[test]
    fn the_listing_names_the_records_and_saving_an_absent_one_replaces_a_newcomer() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let wanted = HashSet::from(["a", "b", ".b.json.tmp.1.0", "notes.txt", "notes"]);
        let ids = |store: &Store| store.listing(&wanted).unwrap().singles;
        assert_eq!(ids(&store), HashSet::new());
        store.save(&mut record("a", &[0.5; 15])).unwrap();
        store.save(&mut record("gone", &[0.5; 15])).unwrap();
        let runs = dir.path().join("runs");
        fs::write(runs.join(".b.json.tmp.1.0"), "partial").unwrap();
        fs::write(runs.join("notes.txt"), "x").unwrap();
        // "gone" is a record of a run no longer planned: not listed.
        assert_eq!(ids(&store), HashSet::from(["a".to_string()]));

        let store = store.with_absent(HashSet::from(["b".to_string(), "c".to_string()]));
        store.save(&mut record("b", &[0.25; 15])).unwrap();
        assert_eq!(
            store.load("b").unwrap().unwrap().metrics.rms_position_error,
            Some(0.25)
        );
        // "c" turned up after the listing: the rename still replaces it.
        fs::write(store.record_path("c"), "a stale file").unwrap();
        store.save(&mut record("c", &[0.75; 15])).unwrap();
        assert_eq!(
            store.load("c").unwrap().unwrap().metrics.rms_position_error,
            Some(0.75)
        );
        // An id the listing did not call absent is replaced as before.
        store.save(&mut record("a", &[0.125; 15])).unwrap();
        assert_eq!(
            store.load("a").unwrap().unwrap().metrics.rms_position_error,
            Some(0.125)
        );
        let left: Vec<String> = fs::read_dir(&runs)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp.") && !n.starts_with(".b.json.tmp.1."))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    fn packs_in(store: &Store) -> Vec<PathBuf> {
        let mut packs: Vec<PathBuf> = fs::read_dir(store.dir().join("runs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| is_pack_name(&p.file_name().unwrap().to_string_lossy()))
            .collect();
        packs.sort();
        packs
    }

    fn rms(record: &Result<Option<RunRecord>, RecordError>) -> Option<f64> {
        record
            .as_ref()
            .unwrap()
            .as_ref()
            .unwrap()
            .metrics
            .rms_position_error
    }

    /// The runs of a batch with no record on disk go into one compact
    /// pack (`super::compact`), named by their checksums; the others get
    /// their own files; all come back bit-identical through the listing.
    #[test]
    fn a_batch_of_absent_runs_is_one_compact_pack() {
        let dir = tempfile::tempdir().unwrap();
        let absent = HashSet::from(["a", "b", "c"].map(String::from));
        let store = Store::open(dir.path()).unwrap().with_absent(absent);
        let mut records: Vec<RunRecord> = ["a", "b", "d", "c"]
            .iter()
            .enumerate()
            .map(|(i, id)| record(id, &[0.001 * (i as f64 + 1.0) / 3.0; 15]))
            .collect();
        let outcomes = store.save_batch(&mut records);
        assert!(outcomes.iter().all(Result::is_ok));
        let packs = packs_in(&store);
        assert_eq!(packs.len(), 1);
        assert!(store.record_path("d").is_file());
        for id in ["a", "b", "c"] {
            assert!(!store.record_path(id).exists(), "{id}");
        }
        // A header, then one line per run, in batch order.
        let text = fs::read_to_string(&packs[0]).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].starts_with("{\"pack\":2,"), "{}", lines[0]);
        let ids: Vec<&str> = lines[1..].iter().map(|l| &l[2..3]).collect();
        assert_eq!(ids, ["a", "b", "c"]);
        assert!(text.ends_with('\n'));
        let name = packs[0].file_name().unwrap().to_string_lossy().into_owned();
        let checksums: String = records
            .iter()
            .filter(|r| r.run_id != "d")
            .map(|r| format!("{}\n", r.checksum.as_deref().unwrap()))
            .collect();
        assert_eq!(
            name,
            format!("batch-{}.jsonl", &sha256_hex(checksums.as_bytes())[..16])
        );

        let wanted = HashSet::from(["a", "b", "c", "d", "e"]);
        let listing = store.listing(&wanted).unwrap();
        assert_eq!(listing.singles, HashSet::from(["d".to_string()]));
        assert!(listing.unreadable.is_empty());
        for r in &records {
            assert!(listing.contains(&r.run_id));
            let back = store
                .load_listed(&listing, &r.run_id, &planned())
                .unwrap()
                .unwrap();
            assert_eq!(&back, r, "{}", r.run_id);
        }
        assert!(!listing.contains("e"));
        assert!(
            store
                .load_listed(&listing, "e", &planned())
                .unwrap()
                .is_none()
        );
        // A run not wanted is not kept.
        let listing = store.listing(&HashSet::from(["a"])).unwrap();
        assert_eq!(listing.packed.len(), 1);
    }

    /// A planned run's record holds the plan's configuration (one copy in
    /// memory), not a parsed one; the stored configuration is still covered
    /// by the checksum, in a file and in a pack.
    #[test]
    fn a_planned_record_shares_the_plans_configuration_and_its_stored_one_is_still_checked() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path())
            .unwrap()
            .with_absent(HashSet::from(["a".to_string(), "b".to_string()]));
        let mut records = vec![record("a", &[0.5; 15]), record("b", &[0.25; 15])];
        assert!(store.save_batch(&mut records).iter().all(Result::is_ok));
        let mut single = record("c", &[0.125; 15]);
        store.save(&mut single).unwrap();
        let wanted = HashSet::from(["a", "b", "c"]);
        let plan = planned();
        let listing = store.listing(&wanted).unwrap();
        for id in ["a", "c"] {
            let back = store.load_listed(&listing, id, &plan).unwrap().unwrap();
            assert!(Arc::ptr_eq(&back.config, &plan), "{id}");
        }
        // An edit inside the configuration, which is not parsed, is caught.
        let pack = &packs_in(&store)[0];
        let text = fs::read_to_string(pack).unwrap();
        assert!(text.contains("\"half_tread\":0.5"));
        fs::write(
            pack,
            text.replacen("\"half_tread\":0.5", "\"half_tread\":0.7", 1),
        )
        .unwrap();
        let file = store.record_path("c");
        let text = fs::read_to_string(&file).unwrap();
        fs::write(
            &file,
            text.replacen("\"half_tread\":0.5", "\"half_tread\":0.7", 1),
        )
        .unwrap();
        let listing = store.listing(&wanted).unwrap();
        let why = store
            .load_listed(&listing, "a", &plan)
            .unwrap_err()
            .to_string();
        // The configuration is the pack's header: both of its runs.
        assert!(
            why.contains("line 2") && why.contains("does not match"),
            "{why}"
        );
        assert!(store.load_listed(&listing, "b", &plan).is_err());
        let why = store
            .load_listed(&listing, "c", &plan)
            .unwrap_err()
            .to_string();
        assert!(
            why.contains("c.json") && why.contains("does not match"),
            "{why}"
        );
    }

    /// One absent run alone is stored as its own file, not as a pack.
    #[test]
    fn a_lone_absent_run_gets_its_own_file() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path())
            .unwrap()
            .with_absent(HashSet::from(["a".to_string()]));
        let mut records = vec![record("a", &[0.5; 15]), record("b", &[0.25; 15])];
        assert!(store.save_batch(&mut records).iter().all(Result::is_ok));
        assert!(packs_in(&store).is_empty());
        assert!(store.load("a").unwrap().is_some());
        assert!(store.load("b").unwrap().is_some());
    }

    /// A run stored again gets its own file, which stands for it from then
    /// on, whatever its old pack line says.
    #[test]
    fn a_single_file_shadows_the_pack_line_of_its_run() {
        let dir = tempfile::tempdir().unwrap();
        let absent = HashSet::from(["a", "b"].map(String::from));
        let store = Store::open(dir.path()).unwrap().with_absent(absent);
        let mut records = vec![record("a", &[0.5; 15]), record("b", &[0.25; 15])];
        assert!(store.save_batch(&mut records).iter().all(Result::is_ok));
        let store = Store::at(dir.path());
        store.save(&mut record("a", &[0.125; 15])).unwrap();
        let wanted = HashSet::from(["a", "b"]);
        let listing = store.listing(&wanted).unwrap();
        assert!(!listing.packed.contains_key("a"));
        assert_eq!(
            rms(&store.load_listed(&listing, "a", &planned())),
            Some(0.125)
        );
        assert_eq!(
            rms(&store.load_listed(&listing, "b", &planned())),
            Some(0.25)
        );
    }

    /// A pack as builds before compact packs wrote it (lines of
    /// single-record text), which is still read.
    fn legacy_pack(store: &Store, records: &mut [RunRecord]) -> PathBuf {
        let texts: Vec<Vec<u8>> = records
            .iter_mut()
            .map(|r| store.encode(r).unwrap())
            .collect();
        let (bytes, name) = encode_pack(
            texts
                .iter()
                .zip(records.iter())
                .map(|(t, r)| (t.as_slice(), r.checksum.as_deref().unwrap())),
        );
        let path = store.layout.pack(&name);
        fs::write(&path, bytes).unwrap();
        path
    }

    /// In a compact pack, an edited line is distrusted alone, named by pack
    /// and line; a garbled line names no run and its run is absent; a line
    /// cut short is its run's, distrusted; the other lines stand.
    #[test]
    fn a_damaged_compact_line_makes_only_its_run_absent() {
        let dir = tempfile::tempdir().unwrap();
        let absent = HashSet::from(["a", "b", "c", "d"].map(String::from));
        let store = Store::open(dir.path()).unwrap().with_absent(absent);
        let mut records: Vec<RunRecord> = ["a", "b", "c", "d"]
            .iter()
            .map(|id| record(id, &[0.0018; 15]))
            .collect();
        assert!(store.save_batch(&mut records).iter().all(Result::is_ok));
        let pack = packs_in(&store).remove(0);
        let text = fs::read_to_string(&pack).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        assert_eq!(lines.len(), 5);
        lines[2] = lines[2].replacen("0.0018", "0.0017", 1);
        lines[3] = "[\"c\" garbled".into();
        let cut = lines[4].len() / 2;
        lines[4].truncate(cut);
        fs::write(&pack, lines.join("\n")).unwrap();

        let wanted = HashSet::from(["a", "b", "c", "d"]);
        let listing = store.listing(&wanted).unwrap();
        assert_eq!(
            rms(&store.load_listed(&listing, "a", &planned())),
            Some(0.0018)
        );
        let place = |line: usize| format!("{} line {line}: ", pack.display());
        let why = store
            .load_listed(&listing, "b", &planned())
            .unwrap_err()
            .to_string();
        assert!(
            why.contains(&place(3)) && why.contains("checksum does not match"),
            "{why}"
        );
        assert!(!listing.contains("c"));
        assert_eq!(listing.unreadable.len(), 1, "{:?}", listing.unreadable);
        assert!(
            listing.unreadable[0].to_string().starts_with(&place(4)),
            "{}",
            listing.unreadable[0]
        );
        let why = store
            .load_listed(&listing, "d", &planned())
            .unwrap_err()
            .to_string();
        assert!(
            why.contains(&place(5)) && why.contains("cut short"),
            "{why}"
        );
    }

    /// In a pack of single-record lines (an older build's), an edited line
    /// is distrusted alone, named by pack and line; a cut or garbled line
    /// names no run and its run is absent; the other lines stand.
    #[test]
    fn a_damaged_legacy_pack_line_makes_only_its_run_absent() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let mut records: Vec<RunRecord> = ["a", "b", "c", "d"]
            .iter()
            .map(|id| record(id, &[0.0018; 15]))
            .collect();
        let pack = legacy_pack(&store, &mut records);
        let text = fs::read_to_string(&pack).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[1] = lines[1].replacen(
            "\"rms_position_error\":0.0018",
            "\"rms_position_error\":0.0017",
            1,
        );
        lines[2] = "{\"run_id\": garbled".into();
        // The last line cut short, without its newline.
        let cut = lines[3].len() / 2;
        lines[3].truncate(cut);
        fs::write(&pack, lines.join("\n")).unwrap();

        let wanted = HashSet::from(["a", "b", "c", "d"]);
        let listing = store.listing(&wanted).unwrap();
        assert_eq!(
            rms(&store.load_listed(&listing, "a", &planned())),
            Some(0.0018)
        );
        let why = store
            .load_listed(&listing, "b", &planned())
            .unwrap_err()
            .to_string();
        assert!(
            why.contains(&format!("{} line 2: ", pack.display()))
                && why.contains("checksum does not match"),
            "{why}"
        );
        for id in ["c", "d"] {
            assert!(!listing.contains(id), "{id}");
        }
        assert_eq!(listing.unreadable.len(), 2, "{:?}", listing.unreadable);
        for (why, line) in listing.unreadable.iter().zip([3, 4]) {
            assert!(
                why.to_string()
                    .starts_with(&format!("{} line {line}: not a run record", pack.display())),
                "{why}"
            );
        }
    }

    /// Of several pack lines of one run, a trusted one that did not fail
    /// stands for it, whichever pack comes first.
    #[test]
    fn of_several_pack_lines_of_a_run_a_trusted_one_that_did_not_fail_stands() {
        for failed_first in [true, false] {
            let dir = tempfile::tempdir().unwrap();
            let runs = dir.path().join("runs");
            let store = Store::open(dir.path()).unwrap();
            let mut ok = record("a", &[0.5; 15]);
            let mut failed = record("a", &[0.25; 15]);
            failed.status = RunStatus::Failed;
            let mut other = record("b", &[0.75; 15]);
            let (ok, failed, other) = (
                store.encode(&mut ok).unwrap(),
                store.encode(&mut failed).unwrap(),
                store.encode(&mut other).unwrap(),
            );
            let (first, second) = if failed_first {
                (&failed, &ok)
            } else {
                (&ok, &failed)
            };
            fs::write(runs.join("batch-00.jsonl"), [&first[..], b"\n"].concat()).unwrap();
            let (bytes, _) = encode_pack([(second.as_slice(), "x"), (other.as_slice(), "y")]);
            fs::write(runs.join("batch-ff.jsonl"), bytes).unwrap();
            let listing = store.listing(&HashSet::from(["a", "b"])).unwrap();
            let a = store
                .load_listed(&listing, "a", &planned())
                .unwrap()
                .unwrap();
            assert_eq!(a.status, RunStatus::Ok, "failed first: {failed_first}");
            assert_eq!(
                rms(&store.load_listed(&listing, "b", &planned())),
                Some(0.75)
            );
        }
    }

    /// A pack is removed once every one of its runs has a file of its own;
    /// one with a run still only packed, with a line that names no run, or
    /// with no line of a run at all, stays.
    #[test]
    fn only_packs_whose_every_run_has_its_own_file_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let absent = HashSet::from(["a", "b", "x", "y"].map(String::from));
        let store = Store::open(dir.path()).unwrap().with_absent(absent);
        let mut first = vec![record("a", &[0.5; 15]), record("b", &[0.5; 15])];
        let mut second = vec![record("x", &[0.5; 15]), record("y", &[0.5; 15])];
        assert!(store.save_batch(&mut first).iter().all(Result::is_ok));
        assert!(store.save_batch(&mut second).iter().all(Result::is_ok));
        let runs = dir.path().join("runs");
        // A hand-made pack: the header and line of "a", and a line that
        // names no run.
        let texts: Vec<String> = packs_in(&store)
            .iter()
            .map(|p| fs::read_to_string(p).unwrap())
            .collect();
        let text_a = texts.iter().find(|t| t.contains("\n[\"a\",")).unwrap();
        let header = text_a.lines().next().unwrap();
        let line_a = text_a.lines().find(|l| l.starts_with("[\"a\",")).unwrap();
        fs::write(
            runs.join("batch-ee.jsonl"),
            format!("{header}\n{line_a}\nnot json\n"),
        )
        .unwrap();
        // And one of a header alone, which holds no run.
        fs::write(runs.join("batch-dd.jsonl"), format!("{header}\n")).unwrap();
        let store = Store::at(dir.path());
        for id in ["a", "b", "x"] {
            store.save(&mut record(id, &[0.25; 15])).unwrap();
        }
        let wanted = HashSet::from(["a"]);
        let listing = store.listing(&wanted).unwrap();
        assert_eq!(listing.packs.len(), 4);
        assert_eq!(store.remove_shadowed_packs(&listing.packs), 1);
        let left = packs_in(&store);
        assert_eq!(left.len(), 3);
        assert!(left.contains(&runs.join("batch-ee.jsonl")));
        assert!(left.contains(&runs.join("batch-dd.jsonl")));
        let listing = store.listing(&HashSet::from(["y"])).unwrap();
        assert_eq!(
            rms(&store.load_listed(&listing, "y", &planned())),
            Some(0.5)
        );
    }

    /// A packed record taken out of the listing is moved, not copied (the
    /// listing no longer holds it); a trusted line reads back as the bytes
    /// of its run's own file, with that file's checksum, and nothing else
    /// does: a compact pack's line as its whole record encoded again, a
    /// legacy pack's line as it is.
    #[test]
    fn packed_records_are_taken_once_and_their_lines_read_back_trusted() {
        use crate::results::packs::PackLines;
        let trusted_line =
            |pack: &Path, line, id: &str| PackLines::default().trusted_line(pack, line, id);
        let dir = tempfile::tempdir().unwrap();
        let absent = HashSet::from(["a", "b"].map(String::from));
        let store = Store::open(dir.path()).unwrap().with_absent(absent);
        let mut records = vec![record("a", &[0.5; 15]), record("b", &[0.25; 15])];
        assert!(store.save_batch(&mut records).iter().all(Result::is_ok));
        let mut listing = store.listing(&HashSet::from(["a", "b"])).unwrap();
        assert_eq!(
            rms(&store.take_listed(&mut listing, "b", &planned())),
            Some(0.25)
        );
        assert!(!listing.contains("b"));
        assert!(
            store
                .take_listed(&mut listing, "b", &planned())
                .unwrap()
                .is_none()
        );
        let packed = &listing.packed["a"];
        let (compact, line) = (packed.pack.to_path_buf(), packed.line);
        let (bytes, checksum) = trusted_line(&compact, line, "a").unwrap();
        let other = tempfile::tempdir().unwrap();
        let singles = Store::open(other.path()).unwrap();
        let mut single = records[0].clone();
        singles.save(&mut single).unwrap();
        assert_eq!(bytes, fs::read(singles.record_path("a")).unwrap());
        assert_eq!(Some(checksum), single.checksum);
        for (line, id) in [(line, "b"), (0, "a"), (1, "a"), (9, "a")] {
            assert!(trusted_line(&compact, line, id).is_err(), "{line} {id}");
        }
        // Its header (the shared configuration) edited: no line is trusted.
        let text = fs::read_to_string(&compact).unwrap();
        let edited = text.replacen("\"half_tread\":0.5", "\"half_tread\":0.6", 1);
        assert_ne!(edited, text);
        fs::write(&compact, edited).unwrap();
        let why = trusted_line(&compact, line, "a").unwrap_err().to_string();
        assert!(why.contains("checksum does not match"), "{why}");

        // The same of a legacy pack.
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let pack = legacy_pack(&store, &mut records);
        let line = 1;
        let (read, _) = trusted_line(&pack, line, "a").unwrap();
        assert_eq!(read, bytes);
        for (line, id) in [(line, "b"), (0, "a"), (3, "a"), (9, "a")] {
            assert!(trusted_line(&pack, line, id).is_err(), "{line} {id}");
        }
        // As written, the record passes the check on its bytes alone; an
        // edit, another id or a cut does not.
        use crate::results::checksum::is_sound_as_written;
        assert!(is_sound_as_written(&bytes, "a"));
        let edited = String::from_utf8(bytes.clone())
            .unwrap()
            .replacen("0.5", "0.6", 1);
        assert!(!is_sound_as_written(edited.as_bytes(), "a"));
        assert!(!is_sound_as_written(&bytes, "b"));
        assert!(!is_sound_as_written(&bytes[..bytes.len() - 1], "a"));
        assert!(!is_sound_as_written(b"{\"run_id\":\"a\"}", "a"));
        // Re-read after each change (one reader per read here).
        let mut reader = PackLines::default();
        assert_eq!(reader.trusted_line(&pack, line, "a").unwrap().0, bytes);
        let text = fs::read_to_string(&pack).unwrap();
        fs::write(&pack, text.replacen("0.5", "0.6", 1)).unwrap();
        let why = trusted_line(&pack, line, "a").unwrap_err().to_string();
        assert!(why.contains("checksum does not match"), "{why}");
        // Written otherwise (spaces after the colons) but sound: the full
        // check, on the parsed JSON, trusts it.
        let spaced = text.replace("\":", "\": ");
        fs::write(&pack, &spaced).unwrap();
        let (read, _) = trusted_line(&pack, line, "a").unwrap();
        assert_eq!(read, spaced.lines().nth(line - 1).unwrap().as_bytes());
        // A reader holding the old bytes of a pack keeps them (merge reads
        // each pack while it copies its runs, under its lock).
        assert_eq!(reader.trusted_line(&pack, line, "a").unwrap().0, bytes);
    }
}
