//! The key paths a run configuration accepts, read from the serialized
//! form of a [`RunConfig`] with every optional section switched on, with
//! did-you-mean suggestions for paths that are not among them.
//!
//! A test asks `RunConfig`'s deserializer which keys each section accepts
//! and checks that the schema knows exactly those paths, so a new key or a
//! new optional section cannot be missing here.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use super::hint::closest;
use crate::config::{ControllerConfig, MassChange, ReferenceConfig, RunConfig};

/// One node of the schema tree.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SchemaNode {
    /// A mapping of named keys.
    Section(BTreeMap<String, SchemaNode>),
    /// A value; `list` when the value is a sequence (e.g. `controller.pd.kp`).
    Leaf {
        /// The value is a list (so an axis over it is a list of lists).
        list: bool,
    },
}

/// The key paths of a [`RunConfig`].
#[derive(Debug, Clone)]
pub(crate) struct Schema {
    root: SchemaNode,
}

/// What is wrong with a key path into the run configuration (a grid axis,
/// a `--set` or a variant's key); the message says what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub(crate) enum KeyPathError {
    /// An empty path.
    #[error("an empty key path; write a dotted path such as controller.pd.kp")]
    Empty,
    /// A path with `[` or `]`.
    #[error("`{0}`: indexing into a list is not supported; give the whole list as the value")]
    Indexed(String),
    /// A path that continues past a value.
    #[error("`{value}` is a value, not a section, so `{path}` does not exist")]
    NotASection {
        /// The prefix that is a value.
        value: String,
        /// The whole path.
        path: String,
    },
    /// A segment that its section does not have.
    #[error("{0}")]
    UnknownKey(String),
}

impl Schema {
    /// The schema of [`RunConfig`], built once: every optional section is
    /// switched on so that its keys appear, and the keys of every
    /// `reference.kind` are merged.
    pub(crate) fn run_config() -> &'static Schema {
        static SCHEMA: OnceLock<Schema> = OnceLock::new();
        SCHEMA.get_or_init(|| {
            let mut full = RunConfig {
                controller: ControllerConfig::with_every_section(),
                ..RunConfig::default()
            };
            full.disturbance.mass_change = Some(MassChange {
                at: 0.0,
                factor: 1.0,
                inertia_factor: Some(1.0),
            });
            let mut root = node_of(&serde_json::to_value(&full).unwrap_or_default());
            let kinds = reference_kinds();
            if let SchemaNode::Section(top) = &mut root {
                let mut reference = BTreeMap::new();
                for kind in kinds {
                    if let SchemaNode::Section(keys) =
                        node_of(&serde_json::to_value(&kind).unwrap_or_default())
                    {
                        reference.extend(keys);
                    }
                }
                top.insert("reference".into(), SchemaNode::Section(reference));
            }
            Schema { root }
        })
    }

    /// The node at a dotted path, or what is wrong with the path (with a
    /// did-you-mean when a known path is close).
    pub(crate) fn lookup(&self, path: &str) -> Result<&SchemaNode, KeyPathError> {
        if path.is_empty() {
            return Err(KeyPathError::Empty);
        }
        if path.contains('[') || path.contains(']') {
            return Err(KeyPathError::Indexed(path.into()));
        }
        let mut node = &self.root;
        let mut walked = String::new();
        for segment in path.split('.') {
            let SchemaNode::Section(keys) = node else {
                return Err(KeyPathError::NotASection {
                    value: walked,
                    path: path.into(),
                });
            };
            match keys.get(segment) {
                Some(child) => node = child,
                None => {
                    return Err(KeyPathError::UnknownKey(
                        self.unknown_key(&walked, segment, keys),
                    ));
                }
            }
            walked = if walked.is_empty() {
                segment.to_string()
            } else {
                format!("{walked}.{segment}")
            };
        }
        Ok(node)
    }

    /// Every unknown key inside `value`, a value to be written at `path`
    /// (which is known): (path relative to `path`, message).
    pub(crate) fn unknown_keys(
        &self,
        path: &str,
        value: &serde_yaml_ng::Value,
    ) -> Vec<(String, String)> {
        let mut found = Vec::new();
        let node = if path.is_empty() {
            Ok(&self.root)
        } else {
            self.lookup(path)
        };
        if let Ok(node) = node {
            self.walk(path, node, value, "", &mut found);
        }
        found
    }

    fn walk(
        &self,
        at: &str,
        node: &SchemaNode,
        value: &serde_yaml_ng::Value,
        relative: &str,
        found: &mut Vec<(String, String)>,
    ) {
        let (SchemaNode::Section(keys), serde_yaml_ng::Value::Mapping(mapping)) = (node, value)
        else {
            return;
        };
        for (key, child) in mapping {
            let Some(name) = key.as_str() else {
                continue; // a non-string key is a type error serde reports
            };
            let child_relative = join(relative, name);
            match keys.get(name) {
                Some(child_node) => {
                    self.walk(&join(at, name), child_node, child, &child_relative, found)
                }
                None => found.push((child_relative, self.unknown_key(at, name, keys))),
            }
        }
    }

    /// "unknown key `segment` in `parent`", with a did-you-mean or, when
    /// nothing is close, the keys `parent` allows.
    fn unknown_key(
        &self,
        parent: &str,
        segment: &str,
        siblings: &BTreeMap<String, SchemaNode>,
    ) -> String {
        let at = if parent.is_empty() {
            "the run configuration".to_string()
        } else {
            format!("`{parent}`")
        };
        let help = match self.suggest(parent, segment, siblings) {
            Some(hint) => format!("did you mean `{hint}`?"),
            None => {
                let names: Vec<&str> = siblings.keys().map(String::as_str).collect();
                format!("allowed: {}", names.join(", "))
            }
        };
        format!("unknown key `{segment}` in {at}; {help}")
    }

    /// A close sibling of `segment` under `parent`, or a path elsewhere in
    /// the schema that ends with the same key (`controller.eta` →
    /// `controller.fuzzy.eta`).
    fn suggest(
        &self,
        parent: &str,
        segment: &str,
        siblings: &BTreeMap<String, SchemaNode>,
    ) -> Option<String> {
        if let Some(key) = closest(segment, siblings.keys().map(String::as_str)) {
            return Some(join(parent, key));
        }
        let mut paths = Vec::new();
        collect_paths(&self.root, "", &mut paths);
        paths
            .into_iter()
            .filter(|p| p.rsplit('.').next() == Some(segment))
            .min_by_key(|p| p.len())
    }

    /// The keys `reference` accepts with the given `kind` (None for an unknown kind).
    pub(crate) fn reference_keys(kind: &str) -> Option<&'static [String]> {
        static KEYS: OnceLock<Vec<(String, Vec<String>)>> = OnceLock::new();
        let keys = KEYS.get_or_init(|| {
            reference_kinds()
                .into_iter()
                .filter_map(|r| match serde_json::to_value(&r) {
                    Ok(serde_json::Value::Object(m)) => {
                        Some((r.kind().to_string(), m.keys().cloned().collect()))
                    }
                    _ => None,
                })
                .collect()
        });
        keys.iter()
            .find(|(k, _)| k == kind)
            .map(|(_, keys)| keys.as_slice())
    }

    /// Is the value at `path` a list (so an axis over it needs a list of lists)?
    pub(crate) fn is_list(&self, path: &str) -> bool {
        matches!(self.lookup(path), Ok(SchemaNode::Leaf { list: true }))
    }
}

/// One reference of each kind.
fn reference_kinds() -> [ReferenceConfig; 4] {
    [
        ReferenceConfig::Line { speed: 1.0 },
        ReferenceConfig::Circle {
            speed: 1.0,
            radius: 1.0,
        },
        ReferenceConfig::default(),
        ReferenceConfig::Sine {
            speed: 1.0,
            amplitude: 1.0,
            wavelength: 1.0,
        },
    ]
}

fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_string()
    } else {
        format!("{parent}.{key}")
    }
}

fn collect_paths(node: &SchemaNode, at: &str, out: &mut Vec<String>) {
    if let SchemaNode::Section(keys) = node {
        for (key, child) in keys {
            let path = join(at, key);
            out.push(path.clone());
            collect_paths(child, &path, out);
        }
    }
}

fn node_of(value: &serde_json::Value) -> SchemaNode {
    match value {
        serde_json::Value::Object(map) => {
            SchemaNode::Section(map.iter().map(|(k, v)| (k.clone(), node_of(v))).collect())
        }
        serde_json::Value::Array(_) => SchemaNode::Leaf { list: true },
        _ => SchemaNode::Leaf { list: false },
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;

    #[test]
    fn known_paths_are_found_including_optional_sections_and_every_reference_kind() {
        let s = Schema::run_config();
        for path in [
            "controller.pd.kp",
            "controller.fuzzy.eta",
            "controller.fuzzy",
            "controller.nn.training.right.amplitude",
            "disturbance.mass_change.inertia_factor",
            "reference.kind",
            "reference.radius",
            "reference.wavelength",
            "controller.nominal.mass",
        ] {
            assert!(s.lookup(path).is_ok(), "{path}");
        }
        assert!(s.is_list("controller.pd.kp"));
        assert!(!s.is_list("controller.fuzzy.eta"));
    }

    #[test]
    fn unknown_paths_get_a_did_you_mean() {
        let s = Schema::run_config();
        let e = s.lookup("controler.pd").unwrap_err().to_string();
        assert!(e.contains("did you mean `controller`"), "{e}");
        let e = s.lookup("controller.fuzzy.etta").unwrap_err().to_string();
        assert!(e.contains("did you mean `controller.fuzzy.eta`"), "{e}");
        let e = s.lookup("controller.eta").unwrap_err().to_string();
        assert!(e.contains("did you mean `controller.fuzzy.eta`"), "{e}");
        let e = s.lookup("robot.mass.value").unwrap_err().to_string();
        assert!(e.contains("`robot.mass` is a value"), "{e}");
        assert_eq!(s.lookup(""), Err(KeyPathError::Empty));
        assert_eq!(
            s.lookup("controller.pd.kp[0]").unwrap_err().to_string(),
            "`controller.pd.kp[0]`: indexing into a list is not supported; \
             give the whole list as the value"
        );
    }

    #[test]
    fn unknown_keys_inside_values_are_all_found() {
        let s = Schema::run_config();
        let value: serde_yaml_ng::Value =
            serde_yaml_ng::from_str("{pd: {kpp: 1}, fuzy: {}, feedforward: model}").unwrap();
        let found = s.unknown_keys("controller", &value);
        let paths: Vec<_> = found.iter().map(|f| f.0.as_str()).collect();
        assert_eq!(paths, ["pd.kpp", "fuzy"]);
        assert!(found[0].1.contains("did you mean `controller.pd.kp`"));
        assert!(found[1].1.contains("did you mean `controller.fuzzy`"));
    }

    /// What the deserializer of [`RunConfig`] accepts, found without the
    /// schema: a probe key written into a section makes serde's
    /// `deny_unknown_fields` list the keys the section takes ("unknown
    /// field `__probe__`, expected one of …"), so every key path, optional
    /// sections included, is discovered from the types themselves.
    mod accepted {
        use std::collections::BTreeMap;

        use serde_yaml_ng::{Mapping, Value};

        use crate::config::RunConfig;
        use crate::experiment::key_path::set_path;

        const PROBE: &str = "__probe__";

        /// serde's message for `tree` with `value` written at `path`.
        fn refusal(tree: &Value, path: &str, value: Value) -> Option<String> {
            let mut tree = tree.clone();
            set_path(&mut tree, path, &value);
            serde_yaml_ng::from_value::<RunConfig>(tree)
                .err()
                .map(|e| e.to_string())
        }

        /// The names in backticks after `marker` in `message`.
        fn listed_after(message: &str, marker: &str) -> Option<Vec<String>> {
            let rest = &message[message.find(marker)? + marker.len()..];
            Some(
                rest.split('`')
                    .skip(1)
                    .step_by(2)
                    .map(String::from)
                    .collect(),
            )
        }

        /// The keys the section at `path` takes, or None when `path` holds a value.
        fn section_keys(tree: &Value, path: &str) -> Option<Vec<String>> {
            let mut probe = Mapping::new();
            probe.insert(PROBE.into(), 0.into());
            let message = refusal(tree, path, Value::Mapping(probe))?;
            listed_after(&message, &format!("unknown field `{PROBE}`, "))
        }

        /// Is the value at `path` a list? (A number there is refused as
        /// "expected a sequence" or "expected an array of length n".)
        fn is_list(tree: &Value, path: &str) -> bool {
            refusal(tree, path, 0.into()).is_some_and(|m| {
                m.contains("expected a sequence") || m.contains("expected an array")
            })
        }

        fn walk(tree: &Value, path: &str, out: &mut BTreeMap<String, &'static str>) {
            let Some(keys) = section_keys(tree, path) else {
                let kind = if is_list(tree, path) { "list" } else { "value" };
                out.insert(path.to_string(), kind);
                return;
            };
            if !path.is_empty() {
                out.insert(path.to_string(), "section");
            }
            for key in keys {
                let child = if path.is_empty() {
                    key
                } else {
                    format!("{path}.{key}")
                };
                walk(tree, &child, out);
            }
        }

        /// The kinds `reference` takes (its tag), from serde's "unknown variant" message.
        pub(super) fn reference_kinds() -> Vec<String> {
            let message = refusal(&Value::Null, "reference.kind", PROBE.into())
                .expect("an unknown reference kind is refused");
            listed_after(&message, &format!("unknown variant `{PROBE}`, "))
                .expect("serde lists the reference kinds")
        }

        /// The keys `reference` takes with `kind` (the tag included).
        pub(super) fn reference_keys(kind: &str) -> Vec<String> {
            let mut tree = Value::Null;
            set_path(&mut tree, "reference.kind", &kind.into());
            let mut keys = section_keys(&tree, "reference").expect("reference is a section");
            keys.push("kind".into());
            keys.sort();
            keys
        }

        /// Every key path the deserializer accepts: "section", "value" or "list".
        pub(super) fn paths() -> BTreeMap<String, &'static str> {
            let mut out = BTreeMap::new();
            walk(&Value::Null, "", &mut out);
            // `reference` is tagged: its keys are those of every kind.
            out.retain(|p, _| p != "reference" && !p.starts_with("reference."));
            out.insert("reference".into(), "section");
            for kind in reference_kinds() {
                let mut tree = Value::Null;
                set_path(&mut tree, "reference.kind", &kind.clone().into());
                for key in reference_keys(&kind) {
                    let path = format!("reference.{key}");
                    let shape = if is_list(&tree, &path) {
                        "list"
                    } else {
                        "value"
                    };
                    out.insert(path, shape);
                }
            }
            out
        }
    }

    /// The paths the schema knows, in the same terms.
    fn schema_paths(node: &SchemaNode, at: &str, out: &mut BTreeMap<String, &'static str>) {
        let SchemaNode::Section(keys) = node else {
            return;
        };
        for (key, child) in keys {
            let path = join(at, key);
            let shape = match child {
                SchemaNode::Section(_) => "section",
                SchemaNode::Leaf { list: true } => "list",
                SchemaNode::Leaf { list: false } => "value",
            };
            out.insert(path.clone(), shape);
            schema_paths(child, &path, out);
        }
    }

    /// Regression: the schema is read from a `RunConfig` whose optional
    /// sections `Schema::run_config` switches on by hand, so a new optional
    /// section left off there would be unknown to experiment files (and a
    /// list left as None would not be known as a list).
    #[test]
    fn the_schema_knows_exactly_the_key_paths_a_run_configuration_accepts() {
        let accepted = accepted::paths();
        assert!(
            accepted.len() > 40 && accepted.get("controller.fuzzy.eta") == Some(&"value"),
            "the probe must discover the configuration (serde's wording changed?): {accepted:?}"
        );
        let mut known = BTreeMap::new();
        schema_paths(&Schema::run_config().root, "", &mut known);
        let differences: Vec<String> = accepted
            .iter()
            .filter(|(path, shape)| known.get(*path) != Some(*shape))
            .map(|(path, shape)| match known.get(path) {
                Some(has) => {
                    format!("RunConfig takes `{path}` as a {shape}, the schema as a {has}")
                }
                None => format!("RunConfig takes `{path}` ({shape}), the schema does not know it"),
            })
            .chain(
                known
                    .keys()
                    .filter(|path| !accepted.contains_key(*path))
                    .map(|path| format!("the schema has `{path}`, RunConfig does not take it")),
            )
            .collect();
        assert!(
            differences.is_empty(),
            "switch every optional section on in Schema::run_config:\n{}",
            differences.join("\n")
        );
    }

    #[test]
    fn reference_keys_are_those_of_each_kind() {
        let kinds = accepted::reference_kinds();
        assert_eq!(kinds.len(), reference_kinds().len(), "{kinds:?}");
        for kind in kinds {
            let mut known: Vec<String> = Schema::reference_keys(&kind)
                .unwrap_or_else(|| panic!("no keys for `{kind}`"))
                .to_vec();
            known.sort();
            assert_eq!(known, accepted::reference_keys(&kind), "{kind}");
        }
        assert_eq!(Schema::reference_keys("spiral"), None);
    }
}
