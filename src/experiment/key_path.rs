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
pub(crate) fn json_at(json: &serde_json::Value, path: &str) -> Option<serde_json::Value> {
    let mut node = json;
    for segment in path.split('.') {
        node = node.get(segment)?;
    }
    Some(node.clone())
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
            let key = Value::String(segment.to_string());
            if !m.contains_key(&key) {
                m.insert(key.clone(), Value::Null);
            }
            let Some(child) = m.get_mut(&key) else { return };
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
}
