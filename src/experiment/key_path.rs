//! Operations on YAML value trees at dotted key paths (`controller.pd.kp`):
//! get, set (merging mappings), remove (serde paths with indices such as
//! `a.b[2].c`), containment, and equality of values that treats 1 and 1.0
//! as the same number.

use serde_yaml_ng::{Mapping, Value};

/// The value at a dotted path, if present (`""` is the whole tree).
pub(crate) fn get_path<'a>(tree: &'a Value, path: &str) -> Option<&'a Value> {
    if path.is_empty() {
        return Some(tree);
    }
    let mut node = tree;
    for segment in path.split('.') {
        node = node.as_mapping()?.get(segment)?;
    }
    Some(node)
}

/// The value at a dotted path, mutably, if present.
pub(crate) fn get_path_mut<'a>(tree: &'a mut Value, path: &str) -> Option<&'a mut Value> {
    let mut node = tree;
    for segment in path.split('.') {
        node = node.as_mapping_mut()?.get_mut(segment)?;
    }
    Some(node)
}

/// The value at a dotted path of a JSON tree, if present.
#[cfg(test)]
pub(crate) fn json_at(json: &serde_json::Value, path: &str) -> Option<serde_json::Value> {
    let mut node = json;
    for segment in path.split('.') {
        node = node.get(segment)?;
    }
    Some(node.clone())
}

/// [`json_at`] of the tree `text` is the JSON of, for each of `paths`, read
/// off the text in one pass without building the tree (everything off the
/// paths is skipped unparsed): planning serialises each configuration to
/// text once, for its id, and takes its axis values from that text. `None`
/// for a path that is not there; every entry `None` when the text is not
/// JSON.
pub(crate) fn json_text_at(text: &str, paths: &[&str]) -> Vec<Option<serde_json::Value>> {
    use serde::de::DeserializeSeed;
    let split: Vec<Vec<&str>> = paths.iter().map(|p| p.split('.').collect()).collect();
    let mut out = vec![None; paths.len()];
    let wanted: Vec<usize> = (0..paths.len()).collect();
    let mut de = serde_json::Deserializer::from_str(text);
    let seed = Collect {
        paths: &split,
        wanted: &wanted,
        depth: 0,
        out: &mut out,
    };
    if seed.deserialize(&mut de).is_err() || de.end().is_err() {
        return vec![None; paths.len()];
    }
    out
}

/// The values of the `wanted` paths (indices into `paths`), whose first
/// `depth` segments led here, written into `out`.
struct Collect<'a, 'p> {
    paths: &'a [Vec<&'p str>],
    wanted: &'a [usize],
    depth: usize,
    out: &'a mut [Option<serde_json::Value>],
}

impl<'de> serde::de::DeserializeSeed<'de> for Collect<'_, '_> {
    type Value = ();

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        if self
            .wanted
            .iter()
            .any(|&i| self.paths[i].len() == self.depth)
        {
            // A path ends here: the value, and the longer paths inside it.
            let value: serde_json::Value = serde::Deserialize::deserialize(d)?;
            for &i in self.wanted {
                let mut node = Some(&value);
                for segment in &self.paths[i][self.depth..] {
                    node = node.and_then(|n| n.get(segment));
                }
                self.out[i] = node.cloned();
            }
            Ok(())
        } else {
            d.deserialize_any(self)
        }
    }
}

impl<'de> serde::de::Visitor<'de> for Collect<'_, '_> {
    type Value = ();

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let Collect {
            paths,
            wanted,
            depth,
            out,
        } = self;
        while let Some(key) = map.next_key::<Key<'de>>()? {
            let below: Vec<usize> = wanted
                .iter()
                .copied()
                .filter(|&i| paths[i][depth] == key.as_str())
                .collect();
            if below.is_empty() {
                map.next_value::<serde::de::IgnoredAny>()?;
                continue;
            }
            // (A repeated key: the last one counts, as in the tree.)
            map.next_value_seed(Collect {
                paths,
                wanted: &below,
                depth: depth + 1,
                out: &mut *out,
            })?;
        }
        Ok(())
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {}
        Ok(())
    }

    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
}

/// A map key, borrowed from the text unless it has escapes.
enum Key<'de> {
    Borrowed(&'de str),
    Owned(String),
}

impl Key<'_> {
    fn as_str(&self) -> &str {
        match self {
            Key::Borrowed(s) => s,
            Key::Owned(s) => s,
        }
    }
}

impl<'de> serde::Deserialize<'de> for Key<'de> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct KeyVisitor;
        impl<'de> serde::de::Visitor<'de> for KeyVisitor {
            type Value = Key<'de>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a key")
            }
            fn visit_borrowed_str<E>(self, s: &'de str) -> Result<Key<'de>, E> {
                Ok(Key::Borrowed(s))
            }
            fn visit_str<E>(self, s: &str) -> Result<Key<'de>, E> {
                Ok(Key::Owned(s.to_string()))
            }
        }
        d.deserialize_str(KeyVisitor)
    }
}

/// Write `value` at the dotted `path`: intermediate sections are created
/// (replacing a null), a mapping is merged into a mapping already there,
/// anything else replaces what is there.
pub(crate) fn set_path(tree: &mut Value, path: &str, value: &Value) {
    let mut node = tree;
    if !path.is_empty() {
        for segment in path.split('.') {
            if !matches!(node, Value::Mapping(_)) {
                *node = Value::Mapping(Mapping::new());
            }
            let Value::Mapping(m) = node else { return };
            // Looked up by the text (hashed as the string key it is): the
            // key is allocated only when it is new.
            if !m.contains_key(segment) {
                m.insert(Value::String(segment.to_string()), Value::Null);
            }
            let Some(child) = m.get_mut(segment) else {
                return;
            };
            node = child;
        }
    }
    merge(node, value);
}

/// Merge `value` into `target`: mappings key by key, recursively; anything
/// else replaces what is there.
fn merge(target: &mut Value, value: &Value) {
    match (target, value) {
        (Value::Mapping(t), Value::Mapping(v)) => {
            for (k, child) in v {
                match t.get_mut(k) {
                    Some(existing) => merge(existing, child),
                    None => {
                        t.insert(k.clone(), child.clone());
                    }
                }
            }
        }
        (target, value) => *target = value.clone(),
    }
}

/// One step of a serde path: a mapping key or a sequence index.
enum Segment {
    Key(String),
    Index(usize),
}

/// `a.b[2].c` as its steps; None when an index is not a number.
fn segments(path: &str) -> Option<Vec<Segment>> {
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            segments.push(Segment::Key(key.to_string()));
        }
        while let Some(end) = rest.find(']') {
            segments.push(Segment::Index(rest[1..end].parse().ok()?));
            rest = &rest[end + 1..];
        }
    }
    Some(segments)
}

/// Remove the node at a serde path such as `a.b[2].c`; false when absent.
pub(crate) fn remove_path(tree: &mut Value, path: &str) -> bool {
    let Some(segments) = segments(path) else {
        return false;
    };
    let Some((last, parents)) = segments.split_last() else {
        return false;
    };
    let mut node = tree;
    for s in parents {
        let next = match (s, node) {
            (Segment::Key(k), Value::Mapping(m)) => m.get_mut(k.as_str()),
            (Segment::Index(i), Value::Sequence(v)) => v.get_mut(*i),
            _ => None,
        };
        match next {
            Some(n) => node = n,
            None => return false,
        }
    }
    match (last, node) {
        (Segment::Key(k), Value::Mapping(m)) => m.remove(k.as_str()).is_some(),
        (Segment::Index(i), Value::Sequence(v)) if *i < v.len() => {
            v.remove(*i);
            true
        }
        _ => false,
    }
}

/// Is `inner` a key path below `outer` (`a.b.c` inside `a.b`)?
pub(crate) fn is_inside(inner: &str, outer: &str) -> bool {
    inner.len() > outer.len() && inner.starts_with(outer) && inner.as_bytes()[outer.len()] == b'.'
}

/// Does `tree` hold everything `value` says (a mapping: each of its keys,
/// recursively; anything else: an equal value)?
pub(crate) fn contains(tree: Option<&Value>, value: &Value) -> bool {
    match (tree, value) {
        (Some(Value::Mapping(t)), Value::Mapping(v)) => {
            v.iter().all(|(k, child)| contains(t.get(k), child))
        }
        (Some(t), v) => same_value(t, v),
        (None, _) => false,
    }
}

/// Equality of YAML values that treats 1 and 1.0 as the same number.
pub(crate) fn same_value(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Sequence(x), Value::Sequence(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same_value(a, b))
        }
        (Value::Mapping(x), Value::Mapping(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_value(v, w)))
        }
        (Value::Tagged(x), Value::Tagged(y)) => x.tag == y.tag && same_value(&x.value, &y.value),
        _ => a == b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaml(s: &str) -> Value {
        serde_yaml_ng::from_str(s).unwrap()
    }

    #[test]
    fn set_path_creates_merges_and_replaces() {
        let mut tree = yaml("{controller: {fuzzy: null, pd: {kp: [1, 1, 1]}}}");
        set_path(&mut tree, "controller.fuzzy.eta", &yaml("5"));
        set_path(&mut tree, "controller.pd", &yaml("{kd: [0, 0, 0]}"));
        assert_eq!(
            tree,
            yaml("{controller: {fuzzy: {eta: 5}, pd: {kp: [1, 1, 1], kd: [0, 0, 0]}}}")
        );
        set_path(&mut tree, "controller.fuzzy", &yaml("null"));
        assert_eq!(get_path(&tree, "controller.fuzzy"), Some(&Value::Null));
        assert!(!contains(
            get_path(&tree, "controller.fuzzy.eta"),
            &yaml("5")
        ));
    }

    #[test]
    fn remove_path_handles_keys_and_indices() {
        let mut tree = yaml("{a: {b: [1, {c: 2}]}}");
        assert!(remove_path(&mut tree, "a.b[1].c"));
        assert_eq!(tree, yaml("{a: {b: [1, {}]}}"));
        assert!(remove_path(&mut tree, "a.b[0]"));
        assert!(!remove_path(&mut tree, "a.x"));
        assert!(
            !remove_path(&mut tree, "a.b[x]"),
            "an index must be a number"
        );
    }

    #[test]
    fn numbers_compare_by_value() {
        assert!(same_value(&yaml("1"), &yaml("1.0")));
        assert!(same_value(&yaml("[1, 2]"), &yaml("[1.0, 2]")));
        assert!(!same_value(&yaml("1"), &yaml("\"1\"")));
    }

    #[test]
    fn inside_means_below_a_whole_segment() {
        assert!(is_inside("a.b.c", "a.b"));
        assert!(!is_inside("a.bc", "a.b"));
        assert!(!is_inside("a.b", "a.b"));
    }

    /// Every dotted path of a JSON tree (objects only, as `json_at` walks).
    fn paths(value: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
        if let Some(map) = value.as_object() {
            for (key, child) in map {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                out.push(path.clone());
                paths(child, &path, out);
            }
        }
    }

    /// Read off the text, every path of the resolved default configuration
    /// (with the fuzzy term and the NN on) gives what the tree gives, to
    /// the bit for floats; paths that are not there give None.
    #[test]
    fn values_read_off_the_text_are_the_tree_values() {
        let mut config = crate::config::RunConfig::default();
        config.controller.fuzzy = Some(crate::config::FuzzyConfig::default());
        let config = config.resolved();
        let tree = serde_json::to_value(&config).unwrap();
        let text = serde_json::to_string(&config).unwrap();
        let mut all = Vec::new();
        paths(&tree, "", &mut all);
        assert!(all.len() > 40, "{}", all.len());
        // One path at a time, and all of them in one pass (prefixes of
        // each other among them), with paths that are not there mixed in.
        let missing = [
            "robot.nope",
            "nope",
            "robot.mass.x",
            "controller.pd.kp.0",
            "",
        ];
        for path in &all {
            let read = json_text_at(&text, &[path.as_str()]).remove(0);
            assert_eq!(read, json_at(&tree, path), "{path}");
            assert!(read.is_some(), "{path}");
        }
        let mut every: Vec<&str> = all.iter().map(String::as_str).collect();
        every.extend(missing);
        every.reverse();
        let read = json_text_at(&text, &every);
        for (path, value) in every.iter().zip(&read) {
            assert_eq!(value, &json_at(&tree, path), "{path}");
        }
        let mass = json_text_at(&text, &["robot.mass"]).remove(0).unwrap();
        assert_eq!(mass.as_f64().map(f64::to_bits), Some(10.0f64.to_bits()));
        for path in missing {
            assert_eq!(json_text_at(&text, &[path]), [None], "{path}");
        }
    }

    /// Escaped keys, nested arrays and values after the one found are read
    /// and skipped as JSON; text that is not JSON gives None.
    #[test]
    fn text_reading_handles_escapes_arrays_and_bad_text() {
        let text = r#"{"a\"b":{"c":[1,[2,{"d":3}]],"e":0.1},"f":{"g":true},"h":null}"#;
        let read = json_text_at(
            text,
            &["a\"b.e", "a\"b.c", "f.g", "h", "h.x", "a\"b.c.d", "f"],
        );
        assert_eq!(
            read,
            [
                Some(serde_json::json!(0.1)),
                Some(serde_json::json!([1, [2, {"d": 3}]])),
                Some(serde_json::json!(true)),
                Some(serde_json::Value::Null),
                None,
                None,
                Some(serde_json::json!({"g": true})),
            ]
        );
        assert_eq!(json_text_at(r#"{"a":1"#, &["a"]), [None]);
        assert_eq!(json_text_at(r#"{"a":1} x"#, &["a"]), [None]);
        assert_eq!(json_text_at(r#"{"a":1}"#, &[]), []);
    }
}
