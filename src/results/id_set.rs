//! A set of run ids held compactly: an id of 16 hex digits (every run id,
//! [`crate::experiment::PlannedRun::id`]) as the `u64` it spells, 8 bytes
//! in the set's table instead of a `String` of its own (at a million runs,
//! about 16 MB instead of 80); any other text (a hand-named test record) as
//! itself.

use std::collections::HashSet;

/// Run ids, for membership tests (see the module docs).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct IdSet {
    hex: HashSet<u64>,
    other: HashSet<String>,
}

/// The `u64` that `id` spells when it is exactly 16 lower-case hex digits
/// (as run ids are written); None for anything else, so that two texts
/// that differ are never one key.
fn hex_key(id: &str) -> Option<u64> {
    let canonical = id.len() == 16
        && id
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
    canonical
        .then(|| u64::from_str_radix(id, 16).ok())
        .flatten()
}

impl IdSet {
    /// Add `id`.
    pub(crate) fn insert(&mut self, id: &str) {
        match hex_key(id) {
            Some(key) => {
                self.hex.insert(key);
            }
            None => {
                self.other.insert(id.to_string());
            }
        }
    }

    /// Whether `id` was added.
    pub(crate) fn contains(&self, id: &str) -> bool {
        match hex_key(id) {
            Some(key) => self.hex.contains(&key),
            None => self.other.contains(id),
        }
    }
}

impl<S: AsRef<str>> FromIterator<S> for IdSet {
    fn from_iter<I: IntoIterator<Item = S>>(ids: I) -> Self {
        let mut set = Self::default();
        for id in ids {
            set.insert(id.as_ref());
        }
        set
    }
}

impl From<HashSet<String>> for IdSet {
    fn from(ids: HashSet<String>) -> Self {
        ids.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ids_and_other_names_are_members_exactly() {
        let set: IdSet = ["00ff00ff00ff00ff", "a", "0123456789abcdef"]
            .into_iter()
            .collect();
        assert_eq!(
            (set.hex.len(), set.other.len()),
            (2, 1),
            "the run ids are held as numbers"
        );
        for id in ["00ff00ff00ff00ff", "a", "0123456789abcdef"] {
            assert!(set.contains(id), "{id}");
        }
        // Texts that spell the same number another way are other texts.
        for id in [
            "00FF00FF00FF00FF",
            "ff00ff00ff00ff",
            "b",
            "",
            "+0ff00ff00ff00ff",
        ] {
            assert!(!set.contains(id), "{id}");
        }
    }
}
