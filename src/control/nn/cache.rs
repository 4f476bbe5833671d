//! The network cache (issue 3): a trained network is a pure function of its
//! configuration, the robot's true parameters, Δt and the known friction, so
//! it is stored under a content hash of exactly those and trained once.

use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::network::{FORMAT_VERSION, TrainedNetwork};
use super::{NnError, train};
use crate::atomic::write_bytes_atomically;
use crate::config::{FeedforwardKind, NnConfig, RunConfig, ValidRunConfig};

/// Everything a trained network depends on, and nothing else (not the PD
/// gains, the reference, the duration, the plant model, the friction of the
/// slave, the nominal parameters or a mass change).
#[derive(Serialize)]
struct KeyMaterial<'a> {
    format_version: u32,
    nn: &'a NnConfig,
    mass: f64,
    inertia: f64,
    half_tread: f64,
    wheel_radius: f64,
    offset: f64,
    dt: f64,
    known_friction: [f64; 2],
}

/// Hex SHA-256 of what determines the network `config` asks for: the
/// `controller.nn` section, the robot's true mass, inertia, half tread,
/// wheel radius and offset, `sim.dt`, `controller.known_friction` and
/// [`FORMAT_VERSION`]. `None` unless `controller.feedforward` is `nn`.
/// (Any configuration has a key, valid or not: it only names a file.)
pub(crate) fn cache_key(config: &RunConfig) -> Option<String> {
    if config.controller.feedforward != FeedforwardKind::Nn {
        return None;
    }
    let r = &config.robot;
    let material = KeyMaterial {
        format_version: FORMAT_VERSION,
        nn: &config.controller.nn,
        mass: r.mass,
        inertia: r.inertia,
        half_tread: r.half_tread,
        wheel_radius: r.wheel_radius,
        offset: r.offset,
        dt: config.sim.dt,
        known_friction: config.controller.known_friction,
    };
    // Struct fields serialise in declaration order and floats in their
    // shortest round-trip form, so equal inputs give equal bytes.
    let bytes = serde_json::to_vec(&material).ok()?;
    let digest = Sha256::digest(&bytes);
    Some(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// `<cache_dir>/nn/<key>.json`.
pub(crate) fn cache_path(cache_dir: &Path, key: &str) -> PathBuf {
    cache_dir.join("nn").join(format!("{key}.json"))
}

/// A network ready for runs, and how it was obtained.
#[derive(Debug, Clone)]
pub struct LoadedNetwork {
    /// The network.
    pub network: Arc<TrainedNetwork>,
    /// True when it was trained by this call; false when it was read from the cache.
    pub trained: bool,
    /// Wall time of this call [s] (training, or reading the cache file).
    pub seconds: f64,
    /// The cache file it was read from or written to (`<cache>/nn/<key>.json`).
    pub file: PathBuf,
    /// Why a cache file that was there was not used (it was retrained):
    /// unreadable, another format, another key, or weights that do not
    /// match their checksum. None when there was no file or it was used.
    pub distrusted: Option<String>,
}

/// The cache file: the key it was stored under, the network, and the hex
/// SHA-256 of the network's compact JSON (checked before it is used).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CacheFile<T> {
    key: String,
    network: T,
    sha256: String,
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// One lock per cache key in this process, so that parallel runs needing
/// the same network train it once and the others then read the file.
fn key_lock(key: &str) -> Arc<Mutex<()>> {
    static LOCKS: OnceLock<Mutex<HashMap<String, Arc<Mutex<()>>>>> = OnceLock::new();
    let locks = LOCKS.get_or_init(Default::default);
    let mut map = locks
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    map.entry(key.to_string()).or_default().clone()
}

/// Why a cache file was not used.
enum Miss {
    /// No file: train.
    Absent,
    /// A file that cannot be used (truncated, edited, another format version):
    /// train and overwrite it; why.
    Corrupt(String),
}

fn read_cached(path: &Path, key: &str) -> Result<Result<TrainedNetwork, Miss>, NnError> {
    let bytes = match crate::atomic::read_regular(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Err(Miss::Absent)),
        Err(source) => {
            return Err(NnError::ReadCache {
                path: path.to_path_buf(),
                source,
            });
        }
    };
    // The network is checked as a JSON value first: floats round-trip
    // exactly, so its compact JSON is the bytes its checksum was taken of.
    let file = match serde_json::from_slice::<CacheFile<serde_json::Value>>(&bytes) {
        Ok(file) => file,
        Err(e) => return Ok(Err(Miss::Corrupt(format!("not a cache file ({e})")))),
    };
    if file.key != key {
        return Ok(Err(Miss::Corrupt(format!("holds key {}", file.key))));
    }
    let canonical = serde_json::to_vec(&file.network).unwrap_or_default();
    if sha256_hex(&canonical) != file.sha256 {
        return Ok(Err(Miss::Corrupt(
            "checksum does not match the network (edited or damaged)".into(),
        )));
    }
    match serde_json::from_value::<TrainedNetwork>(file.network) {
        Ok(network) => Ok(Ok(network)),
        Err(e) => Ok(Err(Miss::Corrupt(format!("not a network ({e})")))),
    }
}

/// The network `config` needs: read from `<cache_dir>/nn/<key>.json` when
/// present and sound, else trained (docs/model.md §7) and written there atomically.
/// A corrupt or stale file, or one whose network does not match its
/// checksum, is retrained and overwritten ([`LoadedNetwork::distrusted`] says why). Safe to call from
/// many threads: callers needing the same key wait for one training.
pub fn load_or_train(config: &ValidRunConfig, cache_dir: &Path) -> Result<LoadedNetwork, NnError> {
    let started = Instant::now();
    let key = cache_key(config).ok_or(NnError::NotNn)?;
    let path = cache_path(cache_dir, &key);
    let lock = key_lock(&key);
    let _guard = lock.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let distrusted = match read_cached(&path, &key)? {
        Ok(network) => {
            return Ok(LoadedNetwork {
                network: Arc::new(network),
                trained: false,
                seconds: started.elapsed().as_secs_f64(),
                file: path,
                distrusted: None,
            });
        }
        Err(Miss::Absent) => None,
        Err(Miss::Corrupt(why)) => Some(format!("{}: {why}", path.display())),
    };
    let network = train(config)?;
    let encode = |e: serde_json::Error| NnError::WriteCache {
        path: path.clone(),
        source: io::Error::other(e),
    };
    let sha256 = sha256_hex(
        &serde_json::to_vec(&serde_json::to_value(&network).map_err(encode)?).map_err(encode)?,
    );
    let file = CacheFile {
        key,
        network: &network,
        sha256,
    };
    let bytes = serde_json::to_vec(&file).map_err(|e| NnError::WriteCache {
        path: path.clone(),
        source: io::Error::other(e),
    })?;
    write_bytes_atomically(&path, &bytes).map_err(|source| NnError::WriteCache {
        path: path.clone(),
        source,
    })?;
    Ok(LoadedNetwork {
        network: Arc::new(network),
        trained: true,
        seconds: started.elapsed().as_secs_f64(),
        file: path,
        distrusted,
    })
}
