//! The key paths a run configuration accepts, discovered from the
//! [`RunConfig`] schema itself (so they cannot drift from it), with
//! did-you-mean suggestions for paths that are not among them.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use crate::config::{FuzzyConfig, MassChange, NominalConfig, PdConfig, ReferenceConfig, RunConfig};

/// One node of the schema tree.
#[derive(Debug, Clone, PartialEq)]
pub enum SchemaNode {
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
pub struct Schema {
    root: SchemaNode,
}

impl Schema {
    /// The schema of [`RunConfig`], built once: every optional section is
    /// switched on so that its keys appear, and the keys of every
    /// `reference.kind` are merged.
    pub fn run_config() -> &'static Schema {
        static SCHEMA: OnceLock<Schema> = OnceLock::new();
        SCHEMA.get_or_init(|| {
            let mut full = RunConfig::default();
            full.controller.pd = Some(PdConfig::default());
            full.controller.torque_limit = Some(1.0);
            full.controller.nominal = NominalConfig {
                mass: Some(1.0),
                inertia: Some(1.0),
                half_tread: Some(1.0),
                wheel_radius: Some(1.0),
            };
            full.controller.fuzzy = Some(FuzzyConfig {
                range: Some(vec![0.5; 3]),
                ..FuzzyConfig::default()
            });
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

    /// The node at a dotted path, or a message saying what is wrong with
    /// the path (with a did-you-mean when a known path is close).
    pub fn lookup(&self, path: &str) -> Result<&SchemaNode, String> {
        if path.is_empty() {
            return Err("an empty key path; write a dotted path such as controller.pd.kp".into());
        }
        if path.contains('[') || path.contains(']') {
            return Err(format!(
                "`{path}`: indexing into a list is not supported; give the whole list as the value"
            ));
        }
        let mut node = &self.root;
        let mut walked = String::new();
        for segment in path.split('.') {
            let SchemaNode::Section(keys) = node else {
                return Err(format!(
                    "`{walked}` is a value, not a section, so `{path}` does not exist"
                ));
            };
            match keys.get(segment) {
                Some(child) => node = child,
                None => {
                    let at = if walked.is_empty() {
                        "the run configuration".to_string()
                    } else {
                        format!("`{walked}`")
                    };
                    let mut message = format!("unknown key `{segment}` in {at}");
                    if let Some(hint) = self.suggest(&walked, segment, keys) {
                        message.push_str(&format!("; did you mean `{hint}`?"));
                    } else {
                        let names: Vec<&str> = keys.keys().map(String::as_str).collect();
                        message.push_str(&format!("; allowed: {}", names.join(", ")));
                    }
                    return Err(message);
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
    pub fn unknown_keys(&self, path: &str, value: &serde_yaml_ng::Value) -> Vec<(String, String)> {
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
                None => {
                    let mut message = format!(
                        "unknown key `{name}` in `{}`",
                        if at.is_empty() {
                            "the run configuration"
                        } else {
                            at
                        }
                    );
                    match self.suggest(at, name, keys) {
                        Some(hint) => message.push_str(&format!("; did you mean `{hint}`?")),
                        None => {
                            let names: Vec<&str> = keys.keys().map(String::as_str).collect();
                            message.push_str(&format!("; allowed: {}", names.join(", ")));
                        }
                    }
                    found.push((child_relative, message));
                }
            }
        }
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
        let best = siblings
            .keys()
            .map(|k| (strsim::jaro_winkler(segment, k), k))
            .filter(|(score, _)| *score >= 0.8)
            .max_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, key)) = best {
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
    pub fn reference_keys(kind: &str) -> Option<&'static [String]> {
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
    pub fn is_list(&self, path: &str) -> bool {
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
        let e = s.lookup("controler.pd").unwrap_err();
        assert!(e.contains("did you mean `controller`"), "{e}");
        let e = s.lookup("controller.fuzzy.etta").unwrap_err();
        assert!(e.contains("did you mean `controller.fuzzy.eta`"), "{e}");
        let e = s.lookup("controller.eta").unwrap_err();
        assert!(e.contains("did you mean `controller.fuzzy.eta`"), "{e}");
        let e = s.lookup("robot.mass.value").unwrap_err();
        assert!(e.contains("`robot.mass` is a value"), "{e}");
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
}
