//! Shard manifests, `shards/shard-K-of-N.json`: what each shard of a
//! sharded run ran, and whether it finished (read by `merge`).

use std::fs;

use super::layout::{Layout, is_manifest_name};

/// A shard's manifest, `shards/shard-K-of-N.json`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) struct ShardManifest {
    /// `K/N`.
    pub shard: String,
    /// Runs in the shard.
    pub runs: usize,
    /// Whether the shard ran to its end.
    pub finished: bool,
    /// Runs ok, when finished.
    pub ok: Option<usize>,
    /// Runs diverged, when finished.
    pub diverged: Option<usize>,
    /// Runs failed, when finished.
    pub failed: Option<usize>,
}

impl ShardManifest {
    /// The readable manifests in `layout`'s `shards/`, by shard name; none
    /// when there is no such folder. A file that is not a manifest is
    /// passed over (its shard then counts as unknown).
    pub(crate) fn read_all(layout: &Layout) -> Vec<Self> {
        let Ok(entries) = fs::read_dir(layout.shards_dir()) else {
            return Vec::new();
        };
        let mut found: Vec<Self> = entries
            .flatten()
            .filter(|e| is_manifest_name(&e.file_name().to_string_lossy()))
            .filter_map(|e| {
                serde_json::from_slice(&crate::atomic::read_regular(&e.path()).ok()?).ok()
            })
            .collect();
        found.sort_by(|a, b| a.shard.cmp(&b.shard));
        found
    }
}
