//! Checksums of stored artefacts (issue 10 §2): the runner, which writes
//! them, and the report, which reads what the runner stored, verify the
//! same way through this module.
//!
//! - A run record `runs/<run_id>.json` (or a line of a pack
//!   `runs/batch-<hash>.jsonl`) carries `checksum`: the SHA-256 of
//!   its compact JSON without the `checksum` key, keys in the order written.
//! - A trajectory part file's SHA-256 is in its record (`trajectory_sha256`).

use std::path::Path;

use super::error::{Distrust, FileDistrust};

/// Hex SHA-256 of `bytes` (64 lower-case hex digits).
pub(crate) fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    hex(&Sha256::digest(bytes))
}

/// Lower-case hex of a digest, two digits a byte (the per-record check
/// runs this for every stored run, so without a `format!` per byte).
pub(crate) fn hex(digest: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut text = String::with_capacity(2 * digest.len());
    for &b in digest {
        text.push(char::from(DIGITS[usize::from(b >> 4)]));
        text.push(char::from(DIGITS[usize::from(b & 0x0f)]));
    }
    text
}

/// The digest of the records a table is built from, in table order: the
/// SHA-256 of one line per record, `<run_id> <checksum>` (a record without
/// a checksum, one not stored yet, as `-`). Any record added, removed,
/// reordered or changed (its checksum covers every field) changes it.
pub fn records_digest<'a, C: 'a>(
    records: impl IntoIterator<Item = &'a super::RunRecord<C>>,
) -> String {
    let mut digest = RecordsDigest::default();
    for record in records {
        digest.add(record);
    }
    digest.finish()
}

/// [`records_digest`] taken a record at a time, so that records can be
/// digested as they are read and not kept.
#[derive(Default)]
pub struct RecordsDigest {
    hash: sha2::Sha256,
    count: usize,
}

impl RecordsDigest {
    /// Add the next record, in table order.
    pub fn add<C>(&mut self, record: &super::RunRecord<C>) {
        use sha2::Digest;
        self.hash.update(record.run_id.as_bytes());
        self.hash.update(b" ");
        self.hash
            .update(record.checksum.as_deref().unwrap_or("-").as_bytes());
        self.hash.update(b"\n");
        self.count += 1;
    }

    /// Records added so far.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The digest of the records added.
    pub fn finish(self) -> String {
        use sha2::Digest;
        hex(&self.hash.finalize())
    }
}

/// The checksum of a record's JSON value without its `checksum` key: the
/// SHA-256 of its compact JSON, keys in the order written.
pub(crate) fn record_checksum(mut value: serde_json::Value) -> Result<String, serde_json::Error> {
    if let Some(map) = value.as_object_mut() {
        map.shift_remove("checksum");
    }
    Ok(sha256_hex(&serde_json::to_vec(&value)?))
}

/// Parse the bytes of a record and check its `checksum`: the JSON value,
/// or why it cannot be trusted.
pub(crate) fn verified_record_json(bytes: &[u8]) -> Result<serde_json::Value, Distrust> {
    let value: serde_json::Value =
        serde_json::from_slice(bytes).map_err(|e| Distrust::NotARecord(e.to_string()))?;
    let Some(stored) = value.get("checksum").and_then(serde_json::Value::as_str) else {
        return Err(Distrust::NoChecksum);
    };
    let stored = stored.to_string();
    // A parsed JSON value always serialises again.
    let actual = record_checksum(value.clone()).map_err(|e| Distrust::NotARecord(e.to_string()))?;
    if actual != stored {
        return Err(Distrust::Mismatch);
    }
    Ok(value)
}

/// Whether `text` is a record of run `id` exactly as the store writes one:
/// `{"run_id":"<id>",…,"checksum":"<hex>"}` where `<hex>` is the SHA-256 of
/// the text without its checksum (its canonical form: see
/// `RunRecord::encode`), checked on the bytes without parsing them.
pub(crate) fn is_sound_as_written(text: &[u8], id: &str) -> bool {
    sound_checksum(text, id).is_some()
}

/// The checksum `text` carries, when it is sound as written (see
/// [`is_sound_as_written`]).
pub(crate) fn sound_checksum<'t>(text: &'t [u8], id: &str) -> Option<&'t str> {
    const KEY: &[u8] = b",\"checksum\":\"";
    let prefix = format!("{{\"run_id\":\"{id}\"");
    let hex_len = 64;
    let head = text.strip_suffix(b"\"}")?;
    if !text.starts_with(prefix.as_bytes()) || head.len() < KEY.len() + hex_len {
        return None;
    }
    let (body, written) = head.split_at(head.len() - hex_len);
    let body = body.strip_suffix(KEY)?;
    // The canonical text is `body` closed by `}`: hashed in two parts, not copied.
    use sha2::{Digest, Sha256};
    let mut hash = Sha256::new();
    hash.update(body);
    hash.update(b"}");
    (hex(&hash.finalize()).as_bytes() == written)
        .then(|| std::str::from_utf8(written).ok())
        .flatten()
}

/// Whether the file at `path` has the SHA-256 `expected` (`Err`: why not).
pub(crate) fn verify_file(path: &Path, expected: Option<&str>) -> Result<(), FileDistrust> {
    let Some(expected) = expected else {
        return Err(FileDistrust::NoChecksum);
    };
    let bytes = crate::atomic::read_regular(path).map_err(FileDistrust::Unreadable)?;
    if sha256_hex(&bytes) != expected {
        return Err(FileDistrust::Mismatch);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_abc_is_the_fips_value() {
        // FIPS 180-2, appendix B.1.
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn a_record_checksum_leaves_out_its_own_key_and_catches_an_edit() {
        let body = serde_json::json!({"run_id": "a", "x": 1.5});
        let sum = record_checksum(body.clone()).unwrap();
        assert_eq!(sum, sha256_hex(br#"{"run_id":"a","x":1.5}"#));
        let mut stored = body;
        stored["checksum"] = sum.into();
        let bytes = serde_json::to_vec(&stored).unwrap();
        assert_eq!(verified_record_json(&bytes).unwrap()["x"], 1.5);
        let edited = String::from_utf8(bytes).unwrap().replace("1.5", "2.5");
        assert_eq!(
            verified_record_json(edited.as_bytes()),
            Err(Distrust::Mismatch)
        );
        assert_eq!(
            verified_record_json(br#"{"run_id":"a"}"#),
            Err(Distrust::NoChecksum)
        );
        let why = verified_record_json(b"{").unwrap_err();
        assert!(matches!(why, Distrust::NotARecord(_)), "{why:?}");
        assert!(why.to_string().starts_with("not a run record ("), "{why}");
    }

    #[test]
    fn a_file_is_checked_against_its_recorded_hash() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("part.parquet");
        std::fs::write(&path, b"abc").unwrap();
        let good = sha256_hex(b"abc");
        assert!(verify_file(&path, Some(&good)).is_ok());
        std::fs::write(&path, b"abd").unwrap();
        let why = verify_file(&path, Some(&good)).unwrap_err();
        assert!(why.to_string().contains("does not match"), "{why}");
        let why = verify_file(&path, None).unwrap_err();
        assert!(why.to_string().contains("no checksum"), "{why}");
        let why = verify_file(&dir.path().join("gone"), Some(&good)).unwrap_err();
        assert!(why.to_string().starts_with("cannot read it ("), "{why}");
    }
}
