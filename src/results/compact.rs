//! Compact record packs (issue 24 §3): a lane batch's records in one file,
//! `runs/batch-<hash>.jsonl`, each configuration field stored once for the
//! pack and, per run, only the fields where the runs differ.
//!
//! Line 1 is the header, a JSON object:
//!
//! ```text
//! {"pack":2,"columns":["run_id",…,"tag"],"metrics":["rms_position_error",…],
//!  "config":{"base":{…the first run's configuration…},"paths":[["robot","mass"],…]}}
//! ```
//!
//! Every further line is one run: a JSON array in `columns` order (run id,
//! model version, status, error, divergence time, steps, the metric values
//! in `metrics` order, wall and simulation time, trajectory, trajectory
//! SHA-256, the run's configuration values at `paths`, whose other fields
//! are `base`'s, and its tag). So every record is whole through its pack:
//! [`WholePack::full_record`] rebuilds it, configuration and all.
//!
//! A run's checksum ([`RunRecord::checksum`]) is the SHA-256 of the header
//! line, a newline and the run's line without its tag (the line up to
//! `,"<tag>"]`); its tag is the first 16 hex digits of it. Checking a line
//! is one pass of SHA-256 over its own bytes, from the header's hashed
//! state: the pack is hashed once in all, and an edited, cut or garbled line
//! makes only its own run absent, while an edited header makes every run
//! of the pack absent, each named by its line.
//!
//! A record of ~1.9 KB as its own file (`runs/<id>.json`, mostly the
//! configuration) is 375–425 bytes here, its share of the header included
//! (a lane batch is up to 32 runs).

use std::sync::Arc;

use serde::de::{DeserializeOwned, IgnoredAny};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use super::checksum::hex;
use super::error::Distrust;
use super::record::{RecordWithoutConfig, RunRecord, TrajectoryInfo};
use crate::config::{ControllerConfig, RunConfig};
use crate::metrics::Metrics;
use crate::sim::RunStatus;

/// The `pack` value of a compact pack's header.
const FORMAT: u32 = 2;

/// How a compact pack's first line begins (and a pack of single-record
/// lines never does: each of those begins `{"run_id":`).
pub(super) const HEADER_START: &[u8] = b"{\"pack\":2,";

/// The fields of a line, in order.
const COLUMNS: [&str; 13] = [
    "run_id",
    "model_version",
    "status",
    "error",
    "diverged_at",
    "steps",
    "metrics",
    "wall_ms",
    "sim_ms",
    "trajectory",
    "trajectory_sha256",
    "config",
    "tag",
];

/// Hex digits of a line's tag.
const TAG_DIGITS: usize = 16;

/// `,"` + tag + `"]`: how a line ends.
const TAIL: usize = TAG_DIGITS + 4;

#[derive(Serialize)]
struct Header<'a> {
    pack: u32,
    columns: &'a [&'a str],
    metrics: &'a [&'a str],
    config: ConfigPart<'a>,
}

#[derive(Serialize)]
struct ConfigPart<'a> {
    base: &'a Value,
    paths: &'a [Vec<String>],
}

/// A header as read; `B` is the base configuration (skipped, or a value).
#[derive(Deserialize)]
struct ReadHeader<B> {
    pack: u32,
    columns: Vec<String>,
    metrics: Vec<String>,
    config: ReadConfigPart<B>,
}

#[derive(Deserialize)]
struct ReadConfigPart<B> {
    base: B,
    paths: Vec<Vec<String>>,
}

/// One line as read, in [`COLUMNS`] order; `P` the configuration values.
type Line<P> = (
    String,
    u32,
    RunStatus,
    Option<String>,
    Option<f64>,
    usize,
    Vec<Option<f64>>,
    f64,
    f64,
    Option<TrajectoryInfo>,
    Option<String>,
    P,
    IgnoredAny,
);

/// A compact pack's bytes, and each record's checksum in the order given.
pub(super) struct Encoded {
    pub bytes: Vec<u8>,
    pub checksums: Vec<String>,
}

/// The compact pack of `records` (two or more, their checksums unset).
pub(super) fn encode(records: &[&RunRecord]) -> Result<Encoded, serde_json::Error> {
    let base = match records.first() {
        Some(first) => serde_json::to_value(&*first.config)?,
        None => Value::Null,
    };
    // Only the parts where a run differs from the first are turned into
    // JSON values and walked (a grid over a few keys walks two or three
    // parts a run, not the whole configuration): the same paths, in the
    // same order, as a walk of every configuration whole.
    let mut parts: Vec<[Option<Value>; PARTS.len()]> = Vec::with_capacity(records.len());
    for record in records {
        // (`records` is not empty here: it has this one.)
        let differ = differing_parts(&records[0].config, &record.config);
        let mut own: [Option<Value>; PARTS.len()] = Default::default();
        for (p, slot) in own.iter_mut().enumerate() {
            if differ[p] {
                *slot = Some(part_value(&record.config, p)?);
            }
        }
        parts.push(own);
    }
    let paths = differing_part_paths(&base, &parts);
    let header = serde_json::to_vec(&Header {
        pack: FORMAT,
        columns: &COLUMNS,
        metrics: &Metrics::NAMES,
        config: ConfigPart {
            base: &base,
            paths: &paths,
        },
    })?;
    let state = header_state(&header);
    let mut bytes = header;
    bytes.push(b'\n');
    let mut checksums = Vec::with_capacity(records.len());
    let path_parts: Vec<Option<usize>> = paths.iter().map(|p| part_of(p)).collect();
    for (record, own) in records.iter().zip(&parts) {
        let values: Vec<&Value> = paths
            .iter()
            .zip(&path_parts)
            .map(|(p, &part)| at_part_path(&base, own, p, part))
            .collect();
        let mut line = serde_json::to_vec(&(
            &record.run_id,
            record.model_version,
            record.status,
            &record.error,
            record.diverged_at,
            record.steps,
            record.metrics.values(),
            record.wall_ms,
            record.sim_ms,
            record.trajectory,
            &record.trajectory_sha256,
            values,
        ))?;
        line.pop(); // the closing `]`: the tag comes before it
        let mut hash = state.clone();
        hash.update(&line);
        let checksum = hex(&hash.finalize());
        line.extend_from_slice(b",\"");
        line.extend_from_slice(&checksum.as_bytes()[..TAG_DIGITS]);
        line.extend_from_slice(b"\"]\n");
        bytes.extend_from_slice(&line);
        checksums.push(checksum);
    }
    Ok(Encoded { bytes, checksums })
}

/// SHA-256 after the header line and its newline.
fn header_state(header: &[u8]) -> Sha256 {
    let mut hash = Sha256::new();
    hash.update(header);
    hash.update(b"\n");
    hash
}

/// The parts of a [`RunConfig`] compared one by one, in the order serde
/// writes them: its top-level sections, with `controller` as its own
/// fields (a run that differs in `controller.fuzzy` is not made to write
/// out its network section, often shared). Every configuration has each
/// of them (no field is skipped at these levels; checked by a test
/// against its JSON), and they cover it whole.
const PARTS: [&[&str]; 13] = [
    &["robot"],
    &["sim"],
    &["reference"],
    &["initial"],
    &["disturbance"],
    &["controller", "nominal"],
    &["controller", "known_friction"],
    &["controller", "feedforward"],
    &["controller", "feedforward_timing"],
    &["controller", "pd"],
    &["controller", "torque_limit"],
    &["controller", "nn"],
    &["controller", "fuzzy"],
];

/// Which [`PARTS`] of `b` differ from `a`'s. Equal parts have equal JSON
/// values, so nothing in them differs; a part that is unequal is walked,
/// which says where (nowhere, for a NaN that JSON writes as null either
/// way). Destructured whole: a new field does not compile until it is
/// listed.
fn differing_parts(a: &RunConfig, b: &RunConfig) -> [bool; PARTS.len()] {
    let RunConfig {
        robot,
        sim,
        reference,
        initial,
        disturbance,
        controller,
    } = a;
    let ControllerConfig {
        nominal,
        known_friction,
        feedforward,
        feedforward_timing,
        pd,
        torque_limit,
        nn,
        fuzzy,
    } = controller;
    let other = &b.controller;
    [
        *robot != b.robot,
        *sim != b.sim,
        *reference != b.reference,
        *initial != b.initial,
        *disturbance != b.disturbance,
        *nominal != other.nominal,
        *known_friction != other.known_friction,
        *feedforward != other.feedforward,
        *feedforward_timing != other.feedforward_timing,
        *pd != other.pd,
        *torque_limit != other.torque_limit,
        !Arc::ptr_eq(nn, &other.nn) && **nn != *other.nn,
        *fuzzy != other.fuzzy,
    ]
}

/// Part `p` ([`PARTS`] order) of `config` as a JSON value.
fn part_value(config: &RunConfig, p: usize) -> Result<Value, serde_json::Error> {
    let c = &config.controller;
    match p {
        0 => serde_json::to_value(&config.robot),
        1 => serde_json::to_value(&config.sim),
        2 => serde_json::to_value(&config.reference),
        3 => serde_json::to_value(&config.initial),
        4 => serde_json::to_value(&config.disturbance),
        5 => serde_json::to_value(&c.nominal),
        6 => serde_json::to_value(c.known_friction),
        7 => serde_json::to_value(c.feedforward),
        8 => serde_json::to_value(c.feedforward_timing),
        9 => serde_json::to_value(&c.pd),
        10 => serde_json::to_value(c.torque_limit),
        11 => serde_json::to_value(&*c.nn),
        _ => serde_json::to_value(&c.fuzzy),
    }
}

/// Record where `b` differs from `a` (under `path`) into `out`, each path
/// once: where two objects have other keys, or a value of another kind,
/// the path is the object's (its whole value is stored).
fn walk<'a>(a: &'a Value, b: &'a Value, path: &mut Vec<&'a str>, out: &mut Vec<Vec<String>>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) if x.keys().eq(y.keys()) => {
            // The same keys in the same order: values pair up by position.
            for ((key, value), other) in x.iter().zip(y.values()) {
                path.push(key);
                walk(value, other, path, out);
                path.pop();
            }
        }
        _ if a == b => {}
        _ => {
            if !out
                .iter()
                .any(|p| p.iter().map(String::as_str).eq(path.iter().copied()))
            {
                out.push(path.iter().map(|k| k.to_string()).collect());
            }
        }
    }
}

/// `out` without the paths inside another of its paths (stored by that one).
fn outermost(mut out: Vec<Vec<String>>) -> Vec<Vec<String>> {
    let all = out.clone();
    out.retain(|p| !all.iter().any(|q| q.len() < p.len() && p.starts_with(q)));
    out
}

/// The paths (lists of keys) where some configuration differs from
/// `base`, in the order first found, none inside another: where two
/// objects have other keys, or a value of another kind, the path is the
/// object's (its whole value is stored).
#[cfg(test)]
fn differing_paths(base: &Value, configs: &[Value]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for config in configs {
        walk(base, config, &mut Vec::new(), &mut out);
    }
    outermost(out)
}

/// [`differing_paths`] of configurations given by the parts where they
/// differ from `base` (None: the same as `base`'s).
fn differing_part_paths(base: &Value, parts: &[[Option<Value>; PARTS.len()]]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for own in parts {
        for (path, value) in PARTS.iter().zip(own) {
            if let Some(value) = value {
                let mut at = path.to_vec();
                walk(at_path(base, path), value, &mut at, &mut out);
            }
        }
    }
    outermost(out)
}

/// The part ([`PARTS`] position) that `path` lies in, if any.
fn part_of(path: &[String]) -> Option<usize> {
    PARTS
        .iter()
        .position(|p| p.len() <= path.len() && p.iter().zip(path).all(|(a, b)| *a == b))
}

/// The value at `path`, which lies in part `part` ([`part_of`]), of a
/// configuration given by its parts that differ from `base` ([`at_path`]
/// of the whole configuration).
fn at_part_path<'a>(
    base: &'a Value,
    own: &'a [Option<Value>; PARTS.len()],
    path: &[String],
    part: Option<usize>,
) -> &'a Value {
    match part.and_then(|p| own[p].as_ref().map(|v| (p, v))) {
        Some((p, value)) => at_path(value, &path[PARTS[p].len()..]),
        None => at_path(base, path),
    }
}

/// The value at `path` (null where there is none: a path is only ever
/// one that exists in every configuration of the pack, or inside an
/// object stored whole).
fn at_path<'a, K: AsRef<str>>(value: &'a Value, path: &[K]) -> &'a Value {
    static NULL: Value = Value::Null;
    path.iter()
        .try_fold(value, |v, key| v.get(key.as_ref()))
        .unwrap_or(&NULL)
}

/// A compact pack's header, read: what its lines need to be checked and read.
#[derive(Debug)]
pub(super) struct CompactPack {
    state: Sha256,
    /// Where each metric of the line goes, by [`Metrics::TABLE`] position
    /// (`None`: a metric this build does not have).
    metrics: Vec<Option<usize>>,
    paths: usize,
}

impl CompactPack {
    /// Read the header line (`Err`: why no line of the pack can be trusted).
    pub(super) fn open(header: &[u8]) -> Result<Self, Distrust> {
        Self::open_as::<IgnoredAny>(header).map(|(pack, _)| pack)
    }

    /// [`CompactPack::open`], with the header as read, its base as `B`.
    fn open_as<B: DeserializeOwned>(header: &[u8]) -> Result<(Self, ReadHeader<B>), Distrust> {
        let read: ReadHeader<B> = serde_json::from_slice(header)
            .map_err(|e| Distrust::NotARecord(format!("its pack's header: {e}")))?;
        if read.pack != FORMAT || read.columns != COLUMNS {
            return Err(Distrust::NotARecord(format!(
                "its pack's header is of another layout (pack {}, {} columns)",
                read.pack,
                read.columns.len()
            )));
        }
        let metrics = read
            .metrics
            .iter()
            .map(|name| Metrics::NAMES.iter().position(|n| n == name))
            .collect();
        let pack = Self {
            state: header_state(header),
            metrics,
            paths: read.config.paths.len(),
        };
        Ok((pack, read))
    }

    /// The run id a line is of, read off its start (`["<id>",`).
    pub(super) fn run_id_of(line: &[u8]) -> Option<String> {
        let rest = line.strip_prefix(b"[\"")?;
        let end = rest.iter().position(|&b| b == b'"')?;
        let id = &rest[..end];
        (rest.get(end + 1) == Some(&b',') && id.iter().all(u8::is_ascii_alphanumeric))
            .then(|| String::from_utf8_lossy(id).into_owned())
    }

    /// The record of a line, checked against its tag, and its checksum;
    /// without its configuration (the planned run's).
    pub(super) fn record(&self, line: &[u8], id: &str) -> Result<RecordWithoutConfig, Distrust> {
        let (parsed, checksum) = self.parse::<IgnoredAny>(line)?;
        self.assemble(parsed, checksum, IgnoredAny, id)
    }

    /// A line checked against its tag and parsed, its configuration values
    /// as `T` (one for each path), and its checksum.
    fn parse<T: DeserializeOwned>(&self, line: &[u8]) -> Result<(Line<Vec<T>>, String), Distrust> {
        let checksum = self.check(line)?;
        let parsed: Line<Vec<T>> =
            serde_json::from_slice(line).map_err(|e| Distrust::NotARecord(e.to_string()))?;
        if parsed.11.len() != self.paths {
            return Err(Distrust::NotARecord(format!(
                "{} configuration values for {} paths",
                parsed.11.len(),
                self.paths
            )));
        }
        Ok((parsed, checksum))
    }

    /// The SHA-256 of a line's content (see the module docs), when its tag
    /// agrees with it.
    fn check(&self, line: &[u8]) -> Result<String, Distrust> {
        let tail_ok = line.len() > TAIL
            && line.ends_with(b"\"]")
            && &line[line.len() - TAIL..line.len() - TAIL + 2] == b",\"";
        if !tail_ok {
            return Err(Distrust::NotARecord(
                "cut short: the line ends without its tag".into(),
            ));
        }
        let (content, tail) = line.split_at(line.len() - TAIL);
        let mut hash = self.state.clone();
        hash.update(content);
        let checksum = hex(&hash.finalize());
        if checksum.as_bytes()[..TAG_DIGITS] != tail[2..2 + TAG_DIGITS] {
            return Err(Distrust::Mismatch);
        }
        Ok(checksum)
    }

    fn assemble<P, C>(
        &self,
        line: Line<P>,
        checksum: String,
        config: C,
        id: &str,
    ) -> Result<RunRecord<C>, Distrust> {
        let (
            run_id,
            model_version,
            status,
            error,
            diverged_at,
            steps,
            values,
            wall,
            sim,
            traj,
            traj_sha,
            _,
            _,
        ) = line;
        if run_id != id {
            return Err(Distrust::OtherRun {
                found: run_id,
                wanted: id.to_string(),
            });
        }
        if values.len() != self.metrics.len() {
            return Err(Distrust::NotARecord(format!(
                "{} metric values for {} names",
                values.len(),
                self.metrics.len()
            )));
        }
        let mut table = [None; Metrics::NAMES.len()];
        for (slot, value) in self.metrics.iter().zip(values) {
            if let Some(i) = slot {
                table[*i] = value;
            }
        }
        Ok(RunRecord {
            run_id,
            model_version,
            status,
            error,
            diverged_at,
            steps,
            metrics: Metrics::from_values(table),
            wall_ms: wall,
            sim_ms: sim,
            trajectory: traj,
            config,
            trajectory_sha256: traj_sha,
            checksum: Some(checksum),
        })
    }

    /// The whole record of a line, its configuration rebuilt from the
    /// header's base and the line's values (for `merge`, which copies it
    /// in as a file of its own); see [`WholePack`] to read several lines
    /// of one pack.
    #[cfg(test)]
    pub(super) fn full_record(header: &[u8], line: &[u8], id: &str) -> Result<RunRecord, Distrust> {
        WholePack::open(header)?.full_record(line, id)
    }
}

/// A compact pack's header read whole, base configuration included, to
/// rebuild its lines' whole records.
#[derive(Debug)]
pub(super) struct WholePack {
    pack: CompactPack,
    base: Value,
    paths: Vec<Vec<String>>,
}

impl WholePack {
    /// Read the header line (`Err`: why no line of the pack can be trusted).
    pub(super) fn open(header: &[u8]) -> Result<Self, Distrust> {
        let (pack, read) = CompactPack::open_as::<Value>(header)?;
        Ok(Self {
            pack,
            base: read.config.base,
            paths: read.config.paths,
        })
    }

    /// The whole record of a line, checked against its tag, its
    /// configuration the base with the line's values at the paths.
    pub(super) fn full_record(&self, line: &[u8], id: &str) -> Result<RunRecord, Distrust> {
        let (parsed, checksum) = self.pack.parse::<Value>(line)?;
        let mut config = self.base.clone();
        for (path, value) in self.paths.iter().zip(&parsed.11) {
            set_path(&mut config, path, value.clone())?;
        }
        let config: RunConfig =
            serde_json::from_value(config).map_err(|e| Distrust::NotARecord(e.to_string()))?;
        self.pack.assemble(parsed, checksum, Arc::new(config), id)
    }
}

/// Set the value at `path` (every key but the last must exist).
fn set_path(value: &mut Value, path: &[String], new: Value) -> Result<(), Distrust> {
    let Some((last, parents)) = path.split_last() else {
        *value = new;
        return Ok(());
    };
    let mut at = value;
    for key in parents {
        at = at
            .get_mut(key)
            .ok_or_else(|| Distrust::NotARecord(format!("no `{key}` in its pack's base")))?;
    }
    match at.as_object_mut() {
        Some(map) if map.contains_key(last) => {
            map[last] = new;
            Ok(())
        }
        _ => Err(Distrust::NotARecord(format!(
            "no `{last}` in its pack's base"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::checksum::sha256_hex;

    /// Records of runs that differ in the robot's mass and in whether the
    /// fuzzy term is there (an object against null: stored whole).
    fn records() -> Vec<RunRecord> {
        let configs = [
            "robot: {mass: 8.0}\ncontroller: {fuzzy: {}}",
            "robot: {mass: 9.5}\ncontroller: {fuzzy: {}}",
            "robot: {mass: 9.5}",
        ];
        configs
            .iter()
            .enumerate()
            .map(|(i, yaml)| {
                let config = RunConfig::from_yaml_str(yaml, "test").unwrap();
                let x = i as f64;
                RunRecord {
                    run_id: format!("r{i}"),
                    model_version: crate::MODEL_VERSION,
                    status: if i == 2 {
                        RunStatus::Failed
                    } else {
                        RunStatus::Ok
                    },
                    error: (i == 2).then(|| "a \"quoted\" failure\non two lines".into()),
                    diverged_at: (i == 1).then_some(0.1 + 0.2),
                    steps: 500 + i,
                    metrics: Metrics {
                        rms_position_error: Some(1.0 / (3.0 + x)),
                        max_abs_torque: Some(f64::MIN_POSITIVE),
                        nn_train_rmse: None,
                        ..Metrics::default()
                    },
                    wall_ms: 0.125 + x,
                    sim_ms: 0.0625,
                    trajectory: (i == 0).then_some(TrajectoryInfo {
                        every: 5,
                        rows: 100,
                    }),
                    config: config.shared().clone(),
                    trajectory_sha256: (i == 0).then(|| "ab".repeat(32)),
                    checksum: None,
                }
            })
            .collect()
    }

    fn pack(records: &[RunRecord]) -> Encoded {
        encode(&records.iter().collect::<Vec<_>>()).unwrap()
    }

    fn lines(bytes: &[u8]) -> Vec<&[u8]> {
        bytes
            .strip_suffix(b"\n")
            .unwrap()
            .split(|&b| b == b'\n')
            .collect()
    }

    #[test]
    fn each_line_reads_back_as_its_record_with_the_documented_checksum() {
        let records = records();
        let encoded = pack(&records);
        let lines = lines(&encoded.bytes);
        assert_eq!(lines.len(), 1 + records.len());
        assert!(lines[0].starts_with(HEADER_START));
        let header = CompactPack::open(lines[0]).unwrap();
        for (i, record) in records.iter().enumerate() {
            let line = lines[1 + i];
            assert_eq!(
                CompactPack::run_id_of(line).as_deref(),
                Some(record.run_id.as_str())
            );
            // The checksum: SHA-256 of the header, a newline and the line
            // without `,"<tag>"]`; the tag its first 16 digits.
            let mut hashed = lines[0].to_vec();
            hashed.push(b'\n');
            hashed.extend_from_slice(&line[..line.len() - TAIL]);
            let checksum = sha256_hex(&hashed);
            assert_eq!(encoded.checksums[i], checksum);
            let tag = format!(",\"{}\"]", &checksum[..16]);
            assert!(line.ends_with(tag.as_bytes()));
            let back = header.record(line, &record.run_id).unwrap();
            let mut expected = record.clone();
            expected.checksum = Some(checksum);
            assert_eq!(back.with_config(record.config.clone()), expected);
        }
    }

    #[test]
    fn a_configuration_is_stored_once_and_only_where_runs_differ() {
        let records = records();
        let encoded = pack(&records);
        let header: Value = serde_json::from_slice(lines(&encoded.bytes)[0]).unwrap();
        assert_eq!(
            header["config"]["base"],
            serde_json::to_value(&*records[0].config).unwrap()
        );
        // The mass (and the nominal mass that follows it), and the fuzzy
        // section as a whole (null in the third run).
        assert_eq!(
            header["config"]["paths"],
            serde_json::json!([
                ["robot", "mass"],
                ["controller", "nominal", "mass"],
                ["controller", "fuzzy"]
            ])
        );
        // Each run's whole record comes back, configuration and all, as the
        // bytes of its own file would be.
        for (i, record) in records.iter().enumerate() {
            let line = lines(&encoded.bytes)[1 + i];
            let mut full =
                CompactPack::full_record(lines(&encoded.bytes)[0], line, &record.run_id).unwrap();
            assert_eq!(*full.config, *record.config);
            assert_eq!(
                full.checksum.as_deref(),
                Some(encoded.checksums[i].as_str())
            );
            let mut single = record.clone();
            assert_eq!(full.encode().unwrap(), single.encode().unwrap());
        }
    }

    #[test]
    fn the_parts_cover_the_configuration_in_its_json_order() {
        let json = serde_json::to_value(RunConfig::default()).unwrap();
        let mut keys: Vec<Vec<String>> = Vec::new();
        for (top, value) in json.as_object().unwrap() {
            if top == "controller" {
                for inner in value.as_object().unwrap().keys() {
                    keys.push(vec![top.clone(), inner.clone()]);
                }
            } else {
                keys.push(vec![top.clone()]);
            }
        }
        let parts: Vec<Vec<String>> = PARTS
            .iter()
            .map(|p| p.iter().map(|k| k.to_string()).collect())
            .collect();
        assert_eq!(keys, parts);
    }

    #[test]
    fn paths_found_part_by_part_are_those_of_whole_configurations() {
        let base = RunConfig::default();
        let mut heavier = base.clone();
        heavier.robot.mass *= 1.5;
        let mut longer = base.clone();
        longer.sim.duration = 3.0;
        let mut both = heavier.clone();
        both.sim.duration = 4.0;
        let mut fuzzy = base.clone();
        fuzzy.controller.fuzzy = Some(crate::config::FuzzyConfig::default());
        let mut faster = fuzzy.clone();
        if let Some(f) = &mut faster.controller.fuzzy {
            f.eta *= 2.0;
        }
        let mut trained = base.clone();
        Arc::make_mut(&mut trained.controller.nn).hidden = vec![7];
        let configs = [
            base.clone(),
            heavier,
            longer,
            both,
            fuzzy,
            faster,
            trained,
            base.clone(),
        ];
        let whole: Vec<Value> = configs
            .iter()
            .map(|c| serde_json::to_value(c).unwrap())
            .collect();
        let parts: Vec<[Option<Value>; PARTS.len()]> = configs
            .iter()
            .map(|c| {
                let differ = differing_parts(&base, c);
                std::array::from_fn(|p| differ[p].then(|| part_value(c, p).unwrap()))
            })
            .collect();
        let paths = differing_part_paths(&whole[0], &parts);
        assert_eq!(paths, differing_paths(&whole[0], &whole));
        // `controller.fuzzy` whole: null in the base, a mapping in two runs.
        assert_eq!(paths.len(), 4, "{paths:?}");
        for (config, own) in whole.iter().zip(&parts) {
            for p in &paths {
                assert_eq!(
                    at_part_path(&whole[0], own, p, part_of(p)),
                    at_path(config, p),
                    "{p:?}"
                );
            }
        }
    }

    #[test]
    fn paths_are_where_values_differ_none_inside_another() {
        let base =
            serde_json::json!({"a": {"x": 1, "y": 2}, "b": null, "c": {"k": 1, "m": [1, 2]}});
        let configs = [
            base.clone(),
            serde_json::json!({"a": {"x": 1, "y": 3}, "b": {"k": 1}, "c": {"k": 1, "m": [1, 3]}}),
            // `c` with other keys: stored whole, and `c.m` with it.
            serde_json::json!({"a": {"x": 1, "y": 2}, "b": null, "c": {"k": 1}}),
        ];
        let strings = |p: &[&[&str]]| -> Vec<Vec<String>> {
            p.iter()
                .map(|p| p.iter().map(|k| k.to_string()).collect())
                .collect()
        };
        assert_eq!(
            differing_paths(&base, &configs),
            strings(&[&["a", "y"], &["b"], &["c"]])
        );
        assert_eq!(differing_paths(&base, &configs[..1]), strings(&[]));
    }

    #[test]
    fn an_edited_line_makes_only_its_run_absent_and_an_edited_header_every_run() {
        let records = records();
        let encoded = pack(&records);
        let text = String::from_utf8(encoded.bytes.clone()).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[2] = lines[2].replacen("0.2", "0.3", 1);
        let header = CompactPack::open(lines[0].as_bytes()).unwrap();
        assert!(header.record(lines[1].as_bytes(), "r0").is_ok());
        assert_eq!(
            header.record(lines[2].as_bytes(), "r1"),
            Err(Distrust::Mismatch)
        );
        assert!(header.record(lines[3].as_bytes(), "r2").is_ok());
        // Cut short, or another run's line.
        let cut = &lines[3].as_bytes()[..lines[3].len() - 5];
        let why = header.record(cut, "r2").unwrap_err().to_string();
        assert!(why.contains("cut short"), "{why}");
        assert!(matches!(
            header.record(lines[1].as_bytes(), "r9"),
            Err(Distrust::OtherRun { .. })
        ));
        // The base edited: every line fails its tag.
        let edited = lines[0].replacen("\"half_tread\":0.5", "\"half_tread\":0.6", 1);
        assert_ne!(edited, lines[0]);
        let header = CompactPack::open(edited.as_bytes()).unwrap();
        for (i, line) in lines[1..].iter().enumerate() {
            let id = format!("r{i}");
            assert!(header.record(line.as_bytes(), &id).is_err(), "{id}");
        }
        // Not a header.
        let why = CompactPack::open(b"{\"pack\":2,").err().unwrap();
        assert!(why.to_string().contains("its pack's header"), "{why}");
    }
}
