//! Where each key of a YAML document stands, so that errors found after
//! parsing (a value out of range, an unknown key path) can name a line.

use std::collections::HashMap;

use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::Marker;

/// A position in a source file, both 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Line, 1-based.
    pub line: usize,
    /// Column, 1-based.
    pub column: usize,
}

/// Key path → location of the key (for mapping entries) or of the element
/// (for sequence items). Paths use the crate-wide syntax `a.b[2].c`.
#[derive(Debug, Clone, Default)]
pub(crate) struct SourceMap {
    locations: HashMap<String, Location>,
}

impl SourceMap {
    /// Index `text`. A document that does not parse gives an empty map (the
    /// YAML parser's own error carries the location in that case).
    pub(crate) fn from_yaml(text: &str) -> Self {
        let mut builder = Builder::default();
        let mut parser = Parser::new_from_str(text);
        if parser.load(&mut builder, false).is_err() {
            return Self::default();
        }
        Self {
            locations: builder.locations,
        }
    }

    /// The location of `path`, or of its nearest ancestor that is in the file
    /// (a missing key is reported where its parent mapping stands).
    pub(crate) fn locate(&self, path: &str) -> Option<Location> {
        let mut candidate = path;
        loop {
            if let Some(location) = self.locations.get(candidate) {
                return Some(*location);
            }
            candidate = parent_path(candidate)?;
        }
    }

    /// The location of exactly `path`, without falling back to an ancestor.
    #[cfg(test)]
    pub(crate) fn get(&self, path: &str) -> Option<Location> {
        self.locations.get(path).copied()
    }
}

/// `a.b[2]` → `a.b`, `a.b` → `a`, `a` → None.
pub(crate) fn parent_path(path: &str) -> Option<&str> {
    let cut = path.rfind(['.', '['])?;
    Some(&path[..cut])
}

/// Join a key onto a path: `join("a.b", "c")` = `a.b.c`; `join("", "c")` = `c`.
pub(crate) fn join_key(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

enum Frame {
    /// A mapping: `Some(path)` while its value is awaited, `None` while a key is.
    Mapping {
        path: String,
        pending: Option<String>,
    },
    Sequence {
        path: String,
        next_index: usize,
    },
}

/// Follows the events of a document, keeping the path of each open
/// collection (and, for [`SourceMap`], the location of every node).
#[derive(Default)]
pub(super) struct Builder {
    stack: Vec<Frame>,
    locations: HashMap<String, Location>,
}

impl Builder {
    /// Collections open now: the nesting depth of the next node's parent.
    pub(super) fn depth(&self) -> usize {
        self.stack.len()
    }

    /// The path of the node that the next event starts (for a mapping key,
    /// `key` joined to the mapping's path), without advancing anything.
    pub(super) fn next_path(&self, key_text: Option<&str>) -> String {
        match self.stack.last() {
            None => String::new(),
            Some(Frame::Sequence { path, next_index }) => format!("{path}[{next_index}]"),
            Some(Frame::Mapping { path, pending }) => match pending {
                Some(child) => child.clone(),
                None => join_key(path, key_text.unwrap_or("?")),
            },
        }
    }

    /// Whether the next event is a mapping key (not a value or an element).
    pub(super) fn expects_key(&self) -> bool {
        matches!(
            self.stack.last(),
            Some(Frame::Mapping { pending: None, .. })
        )
    }

    /// The path of the node that starts now, registering its location, and
    /// advancing the parent frame past it. None for a mapping key.
    fn begin_node(&mut self, mark: Marker, key_text: Option<&str>) -> Option<String> {
        let location = Location {
            line: mark.line(),
            column: mark.col() + 1,
        };
        match self.stack.last_mut() {
            None => Some(String::new()),
            Some(Frame::Sequence { path, next_index }) => {
                let child = format!("{path}[{next_index}]");
                *next_index += 1;
                self.locations.entry(child.clone()).or_insert(location);
                Some(child)
            }
            Some(Frame::Mapping { path, pending }) => match pending.take() {
                Some(child) => Some(child),
                None => {
                    // A key: remember it; its value comes next.
                    let key = key_text.unwrap_or("?");
                    let child = join_key(path, key);
                    self.locations.entry(child.clone()).or_insert(location);
                    *pending = Some(child);
                    None
                }
            },
        }
    }
}

impl MarkedEventReceiver for Builder {
    fn on_event(&mut self, event: Event, mark: Marker) {
        match event {
            Event::Scalar(text, ..) => {
                self.begin_node(mark, Some(&text));
            }
            Event::Alias(_) => {
                self.begin_node(mark, None);
            }
            Event::MappingStart(..) => {
                if let Some(path) = self.begin_node(mark, None) {
                    self.stack.push(Frame::Mapping {
                        path,
                        pending: None,
                    });
                } else {
                    // A complex (mapping) key: index its insides under "?".
                    self.stack.push(Frame::Mapping {
                        path: "?".into(),
                        pending: None,
                    });
                }
            }
            Event::SequenceStart(..) => {
                let path = self.begin_node(mark, None).unwrap_or_else(|| "?".into());
                self.stack.push(Frame::Sequence {
                    path,
                    next_index: 0,
                });
            }
            Event::MappingEnd | Event::SequenceEnd => {
                self.stack.pop();
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_and_flow_keys_have_their_lines() {
        let text = "robot:\n  mass: 10\n  coulomb_friction: [0.1, 0.2]\nsim: {dt: 0.02,\n  duration: 5}\nlist:\n  - a: 1\n  - b: 2\n";
        let map = SourceMap::from_yaml(text);
        assert_eq!(map.get("robot").unwrap().line, 1);
        assert_eq!(map.get("robot.mass"), Some(Location { line: 2, column: 3 }));
        assert_eq!(map.get("robot.coulomb_friction[1]").unwrap().line, 3);
        assert_eq!(map.get("sim.dt").unwrap().line, 4);
        assert_eq!(map.get("sim.duration").unwrap().line, 5);
        assert_eq!(map.get("list[1].b").unwrap().line, 8);
    }

    #[test]
    fn missing_key_falls_back_to_its_parent() {
        let map = SourceMap::from_yaml("a:\n  b:\n    c: 1\n");
        assert_eq!(map.locate("a.b.zzz").unwrap().line, 2);
        assert_eq!(map.locate("a.b[3]").unwrap().line, 2);
        assert_eq!(map.locate("nothing"), None);
    }

    #[test]
    fn broken_yaml_gives_an_empty_map() {
        let map = SourceMap::from_yaml("a: [1, 2\n");
        assert_eq!(map.locate("a"), None);
    }

    #[test]
    fn parent_paths() {
        assert_eq!(parent_path("a.b[2]"), Some("a.b"));
        assert_eq!(parent_path("a.b"), Some("a"));
        assert_eq!(parent_path("a"), None);
    }
}
