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
}

/// The cache file: the key it was stored under, then the network.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CacheFile<T> {
    key: String,
    network: T,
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
    /// train and overwrite it.
    Corrupt,
}

fn read_cached(path: &Path, key: &str) -> Result<Result<TrainedNetwork, Miss>, NnError> {
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Err(Miss::Absent)),
        Err(source) => {
            return Err(NnError::ReadCache {
                path: path.to_path_buf(),
                source,
            });
        }
    };
    match serde_json::from_slice::<CacheFile<TrainedNetwork>>(&bytes) {
        Ok(file) if file.key == key => Ok(Ok(file.network)),
        _ => Ok(Err(Miss::Corrupt)),
    }
}

/// The network `config` needs: read from `<cache_dir>/nn/<key>.json` when
/// present and sound, else trained (SPEC §7) and written there atomically.
/// A corrupt or stale file is retrained and overwritten. Safe to call from
/// many threads: callers needing the same key wait for one training.
pub fn load_or_train(config: &ValidRunConfig, cache_dir: &Path) -> Result<LoadedNetwork, NnError> {
    let started = Instant::now();
    let key = cache_key(config).ok_or(NnError::NotNn)?;
    let path = cache_path(cache_dir, &key);
    let lock = key_lock(&key);
    let _guard = lock.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    match read_cached(&path, &key)? {
        Ok(network) => {
            return Ok(LoadedNetwork {
                network: Arc::new(network),
                trained: false,
                seconds: started.elapsed().as_secs_f64(),
                file: path,
            });
        }
        Err(Miss::Absent | Miss::Corrupt) => {}
    }
    let network = train(config)?;
    let file = CacheFile {
        key,
        network: &network,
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
    })
}
