//! The `search:` section of an experiment file (what `tune` searches),
//! checked key by key, and the checks that need the planned runs (which
//! keys apply to which variant, whether the bounds make valid runs).
//!
//! ```yaml
//! search:
//!   objective: rms_position_error_after_change  # a metric; mean over the replicates, its direction the metric's
//!   method: race            # race (default) | cmaes | random
//!   budget: 4000            # runs per variant and grid cell, a hard cap (held-out runs not counted)
//!   seed: 7                 # default 0
//!   block: 2                # race: replicates per block (default 2)
//!   first_test: 5           # race: replicates before the first elimination test (default 5)
//!   population: 16          # cmaes: λ (default max(16, 4 + ⌊3 ln d⌋), at least 16)
//!   space:
//!     controller.fuzzy.eta:   {log_uniform: {lo: 1.0, hi: 3000.0}}
//!     controller.fuzzy.range: {log_uniform: {lo: 0.005, hi: 0.5}, tied: true}
//!     controller.fuzzy.labels: {choice: [2, 3, 5]}
//!     controller.pd.kp:       {uniform: {lo: [0.2, 0.2, 0.2], hi: [5.0, 5.0, 5.0]}}
//!   holdout: {count: 20, seed: 99}   # required: fresh replicates re-testing each winner
//! ```

use serde_yaml_ng::Value;

use super::hint::{did_you_mean, show};
use super::schema::{Schema, SchemaNode};
use crate::config::ConfigIssue;
use crate::search::{Method, Param, ParamKind, Shape, Space};

/// Keys of `search:`.
const KEYS: [&str; 9] = [
    "objective",
    "method",
    "budget",
    "seed",
    "block",
    "first_test",
    "population",
    "space",
    "holdout",
];

/// The most runs a search may spend per variant and cell.
pub const MAX_BUDGET: u64 = 10_000_000;

/// The most values a `choice` key may list.
const MAX_CHOICES: usize = 1_000;

/// What a searched key may take, as written.
#[derive(Debug, Clone, PartialEq)]
pub enum KeyRange {
    /// `uniform` or `log_uniform`, with scalar or list bounds.
    Continuous {
        /// `log_uniform`.
        log: bool,
        /// Lower bounds (one for scalar bounds).
        lo: Vec<f64>,
        /// Upper bounds.
        hi: Vec<f64>,
        /// The bounds were written as lists (each element its own dimension).
        lists: bool,
        /// `tied: true`: one value for every element of a list key.
        tied: bool,
    },
    /// `choice: [values...]`.
    Choice(Vec<serde_json::Value>),
}

/// One key of `search.space`.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchKey {
    /// Dotted key path into the run configuration.
    pub path: String,
    /// Its range.
    pub range: KeyRange,
    /// `search.space.<path>`, for messages.
    pub source: String,
}

/// `search.holdout`: the replicates that re-test each winner, drawn as
/// `replicates:` would draw them with this count and seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Holdout {
    /// Number of held-out replicates (≥ 2).
    pub count: u32,
    /// Their seed (≠ the search replicates' seed).
    pub seed: u64,
}

/// The `search:` section, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpec {
    /// The metric minimised or maximised (its direction from [`crate::metrics::Metrics::TABLE`]).
    pub objective: String,
    /// The method; default race.
    pub method: Method,
    /// Runs per variant and grid cell, a hard cap.
    pub budget: u64,
    /// Seed of the search's own randomness; default 0.
    pub seed: u64,
    /// Race: replicates per block; default 2.
    pub block: u32,
    /// Race: replicates before the first elimination test; default 5.
    pub first_test: u32,
    /// CMA-ES population, when set.
    pub population: Option<u32>,
    /// The searched keys, in written order.
    pub keys: Vec<SearchKey>,
    /// The held-out replicates.
    pub holdout: Holdout,
}

impl SearchSpec {
    /// The space of the keys that apply to a run whose resolved
    /// configuration is `config` (a key applies when the section holding it
    /// is on, e.g. `controller.fuzzy` is not null), with each tied list's
    /// length read from the configuration.
    pub fn space_for(&self, config: &serde_json::Value) -> Space {
        let params = self
            .keys
            .iter()
            .filter_map(|key| {
                let current = applies(config, &key.path)?;
                let kind = match &key.range {
                    KeyRange::Choice(options) => ParamKind::Choice(options.clone()),
                    KeyRange::Continuous {
                        log,
                        lo,
                        hi,
                        lists,
                        tied,
                    } => ParamKind::Continuous {
                        log: *log,
                        lo: lo.clone(),
                        hi: hi.clone(),
                        shape: if *tied {
                            Shape::Tied(current.as_array().map_or(1, Vec::len))
                        } else if *lists {
                            Shape::Elements
                        } else {
                            Shape::Scalar
                        },
                    },
                };
                Some(Param {
                    path: key.path.clone(),
                    kind,
                })
            })
            .collect();
        Space { params }
    }
}

/// The value at `path` in `config` when the key applies there (its parent
/// section is present and not null); `Null` for an unset optional key.
fn applies<'a>(config: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    let (parent, leaf) = path.rsplit_once('.').unwrap_or(("", path));
    let mut section = config;
    if !parent.is_empty() {
        for segment in parent.split('.') {
            section = section.get(segment)?;
        }
    }
    let map = section.as_object()?;
    Some(map.get(leaf).unwrap_or(&serde_json::Value::Null))
}

/// Check `search:`; `replicates` is the `replicates:` section's (count,
/// seed) when given. Returns the spec when it could be read (it may still
/// have problems, in `issues`).
pub(crate) fn parse(
    value: Option<&Value>,
    replicates: Option<(u32, u64)>,
    axes: &[String],
    drawn: &[String],
    schema: &Schema,
    issues: &mut Vec<ConfigIssue>,
) -> Option<SearchSpec> {
    let mut fail = |path: &str, message: String| {
        issues.push(ConfigIssue {
            path: path.to_string(),
            message,
        })
    };
    let m = match value {
        None | Some(Value::Null) => return None,
        Some(Value::Mapping(m)) => m,
        Some(_) => {
            fail(
                "search",
                "must be a mapping {objective, method, budget, seed, space, holdout}".into(),
            );
            return None;
        }
    };
    for key in m.keys() {
        let k = key.as_str().unwrap_or("?");
        if !KEYS.contains(&k) {
            fail(
                &format!("search.{k}"),
                format!(
                    "unknown key `{k}`{}; allowed: {}",
                    did_you_mean(k, KEYS),
                    KEYS.join(", ")
                ),
            );
        }
    }
    let Some((replicate_count, replicate_seed)) = replicates else {
        fail(
            "search",
            "a search evaluates every candidate on the replicates of `replicates:`, and this \
             file has none; add e.g. `replicates: {count: 8, seed: 1, draw: {controller.nn.seed: seed}}`"
                .into(),
        );
        return None;
    };
    let objective = match m.get("objective") {
        Some(Value::String(s)) if crate::metrics::Metrics::metric(s).is_some() => s.clone(),
        other => {
            let names = crate::metrics::Metrics::NAMES;
            let got = other.map(show).unwrap_or_else(|| "nothing".into());
            fail(
                "search.objective",
                format!(
                    "must name a metric{}; got {got}; allowed: {}",
                    other
                        .and_then(Value::as_str)
                        .map(|s| did_you_mean(s, names.iter().copied()))
                        .unwrap_or_default(),
                    names.join(", ")
                ),
            );
            String::new()
        }
    };
    let method = match m.get("method") {
        None | Some(Value::Null) => Method::Race,
        Some(Value::String(s)) => match Method::ALL.iter().find(|x| x.name() == s) {
            Some(x) => *x,
            None => {
                fail(
                    "search.method",
                    format!("unknown method `{s}`; allowed: race, cmaes, random"),
                );
                Method::Race
            }
        },
        Some(other) => {
            fail(
                "search.method",
                format!("must be race, cmaes or random (got {})", show(other)),
            );
            Method::Race
        }
    };
    let integer =
        |key: &str, lo: u64, hi: u64, default: Option<u64>, fail: &mut dyn FnMut(&str, String)| {
            match m.get(key) {
                None | Some(Value::Null) if default.is_some() => default,
                Some(v) => match v.as_u64() {
                    Some(n) if (lo..=hi).contains(&n) => Some(n),
                    _ => {
                        fail(
                            &format!("search.{key}"),
                            format!("must be an integer from {lo} to {hi} (got {})", show(v)),
                        );
                        None
                    }
                },
                None => {
                    fail(
                        &format!("search.{key}"),
                        format!("required: an integer from {lo} to {hi}"),
                    );
                    None
                }
            }
        };
    let budget = integer("budget", 1, MAX_BUDGET, None, &mut fail);
    let seed = integer("seed", 0, crate::stats::SEED_LIMIT - 1, Some(0), &mut fail);
    let r = u64::from(replicate_count);
    let block = integer("block", 1, r, Some(2.min(r)), &mut fail);
    let first_test = integer("first_test", 1, r, Some(5.min(r)), &mut fail);
    let population = match m.get("population") {
        None | Some(Value::Null) => None,
        Some(_) => integer("population", 16, 10_000, None, &mut fail),
    };
    let holdout = holdout(m.get("holdout"), replicate_seed, &mut fail);
    let keys = space(m.get("space"), axes, drawn, schema, &mut fail);
    Some(SearchSpec {
        objective,
        method,
        budget: budget?,
        seed: seed?,
        block: block? as u32,
        first_test: first_test? as u32,
        population: population.map(|p| p as u32),
        keys: keys?,
        holdout: holdout?,
    })
}

fn holdout(
    value: Option<&Value>,
    replicate_seed: u64,
    fail: &mut dyn FnMut(&str, String),
) -> Option<Holdout> {
    const SHAPE: &str = "{count: N, seed: S}: N ≥ 2 fresh replicates, drawn as `replicates:` \
                         draws them with seed S (not the search replicates' seed)";
    let Some(Value::Mapping(h)) = value else {
        fail(
            "search.holdout",
            format!(
                "{}; write {SHAPE}",
                if value.is_none() {
                    "required"
                } else {
                    "must be a mapping"
                }
            ),
        );
        return None;
    };
    for key in h.keys() {
        let k = key.as_str().unwrap_or("?");
        if k != "count" && k != "seed" {
            fail(
                &format!("search.holdout.{k}"),
                format!("unknown key `{k}`; allowed: count, seed"),
            );
        }
    }
    let count = match h.get("count").and_then(Value::as_u64) {
        Some(n) if (2..=10_000).contains(&n) => Some(n as u32),
        _ => {
            fail(
                "search.holdout.count",
                "must be an integer from 2 to 10000".into(),
            );
            None
        }
    };
    let seed = match h.get("seed").and_then(Value::as_u64) {
        Some(s) if s == replicate_seed => {
            fail(
                "search.holdout.seed",
                format!(
                    "is the seed of `replicates:` ({s}), so the held-out replicates would be \
                     the search's own; choose another seed"
                ),
            );
            None
        }
        Some(s) if s < crate::stats::SEED_LIMIT => Some(s),
        _ => {
            fail(
                "search.holdout.seed",
                format!(
                    "must be an integer from 0 to 2^53 − 1, other than the replicates' seed {replicate_seed}"
                ),
            );
            None
        }
    };
    Some(Holdout {
        count: count?,
        seed: seed?,
    })
}

fn space(
    value: Option<&Value>,
    axes: &[String],
    drawn: &[String],
    schema: &Schema,
    fail: &mut dyn FnMut(&str, String),
) -> Option<Vec<SearchKey>> {
    let m = match value {
        Some(Value::Mapping(m)) if !m.is_empty() => m,
        _ => {
            fail(
                "search.space",
                "required: a mapping of key paths to ranges, e.g. \
                 {controller.fuzzy.eta: {log_uniform: {lo: 1.0, hi: 3000.0}}}"
                    .into(),
            );
            return None;
        }
    };
    let mut keys = Vec::new();
    let mut ok = true;
    for (k, v) in m {
        let path = k.as_str().unwrap_or("?").to_string();
        let source = format!("search.space.{path}");
        match schema.lookup(&path) {
            Ok(SchemaNode::Leaf { list }) => {
                let list = *list;
                if axes.contains(&path) {
                    fail(
                        &source,
                        format!(
                            "`{path}` is an axis of the experiment; each cell fixes it, so it \
                             cannot be searched too: drop it from the axes or from the space"
                        ),
                    );
                    ok = false;
                } else if drawn.contains(&path) {
                    fail(
                        &source,
                        format!(
                            "`{path}` is drawn by `replicates:`; a searched key cannot also be \
                             a replicate's draw"
                        ),
                    );
                    ok = false;
                } else {
                    match range(v, list, &source, fail) {
                        Some(range) => keys.push(SearchKey {
                            path,
                            range,
                            source,
                        }),
                        None => ok = false,
                    }
                }
            }
            Ok(SchemaNode::Section(_)) => {
                fail(
                    &source,
                    format!("`{path}` is a section, not a value; search the keys inside it"),
                );
                ok = false;
            }
            Err(e) => {
                fail(&source, e.to_string());
                ok = false;
            }
        }
    }
    ok.then_some(keys)
}

/// One key's range; `list`: the key holds a list.
fn range(
    value: &Value,
    list: bool,
    source: &str,
    fail: &mut dyn FnMut(&str, String),
) -> Option<KeyRange> {
    const SHAPE: &str = "{uniform: {lo, hi}}, {log_uniform: {lo, hi}} (either with `tied: true` \
                         for one value for every element of a list) or {choice: [values...]}";
    let Value::Mapping(m) = value else {
        fail(source, format!("must be one of {SHAPE}"));
        return None;
    };
    let kinds: Vec<&str> = m
        .keys()
        .filter_map(Value::as_str)
        .filter(|k| *k != "tied")
        .collect();
    for key in m.keys() {
        let k = key.as_str().unwrap_or("?");
        if !["uniform", "log_uniform", "choice", "tied"].contains(&k) {
            fail(
                &format!("{source}.{k}"),
                format!(
                    "unknown key `{k}`{}; allowed: uniform, log_uniform, choice, tied",
                    did_you_mean(k, ["uniform", "log_uniform", "choice", "tied"])
                ),
            );
            return None;
        }
    }
    let tied = match m.get("tied") {
        None | Some(Value::Null) => false,
        Some(Value::Bool(b)) => *b,
        Some(other) => {
            fail(
                &format!("{source}.tied"),
                format!("must be true or false (got {})", show(other)),
            );
            return None;
        }
    };
    let [kind] = kinds[..] else {
        fail(source, format!("must be exactly one of {SHAPE}"));
        return None;
    };
    if kind == "choice" {
        if tied {
            fail(
                &format!("{source}.tied"),
                "`tied` applies to uniform and log_uniform ranges, not to a choice".into(),
            );
            return None;
        }
        return match m.get("choice") {
            Some(Value::Sequence(options))
                if !options.is_empty() && options.len() <= MAX_CHOICES =>
            {
                let values: Result<Vec<serde_json::Value>, _> =
                    options.iter().map(serde_json::to_value).collect();
                match values {
                    Ok(v) => Some(KeyRange::Choice(v)),
                    Err(e) => {
                        fail(&format!("{source}.choice"), e.to_string());
                        None
                    }
                }
            }
            _ => {
                fail(
                    &format!("{source}.choice"),
                    format!("must be a list of 1 to {MAX_CHOICES} values, e.g. [2, 3, 5]"),
                );
                None
            }
        };
    }
    let log = kind == "log_uniform";
    let at = format!("{source}.{kind}");
    let Some(Value::Mapping(bounds)) = m.get(kind) else {
        fail(&at, "must be a mapping {lo, hi}".into());
        return None;
    };
    for key in bounds.keys() {
        let k = key.as_str().unwrap_or("?");
        if k != "lo" && k != "hi" {
            fail(
                &format!("{at}.{k}"),
                format!("unknown key `{k}`; allowed: lo, hi"),
            );
            return None;
        }
    }
    let numbers = |name: &str, fail: &mut dyn FnMut(&str, String)| -> Option<(Vec<f64>, bool)> {
        match bounds.get(name) {
            Some(Value::Sequence(items)) if !items.is_empty() => {
                let xs: Option<Vec<f64>> = items.iter().map(Value::as_f64).collect();
                match xs {
                    Some(xs) if xs.iter().all(|x| x.is_finite()) => Some((xs, true)),
                    _ => {
                        fail(
                            &format!("{at}.{name}"),
                            "must be a finite number or a list of finite numbers".into(),
                        );
                        None
                    }
                }
            }
            Some(v) => match v.as_f64() {
                Some(x) if x.is_finite() => Some((vec![x], false)),
                _ => {
                    fail(
                        &format!("{at}.{name}"),
                        format!(
                            "must be a finite number or a list of them (got {})",
                            show(v)
                        ),
                    );
                    None
                }
            },
            None => {
                fail(
                    &format!("{at}.{name}"),
                    "required: a number or a list".into(),
                );
                None
            }
        }
    };
    let lo = numbers("lo", fail);
    let hi = numbers("hi", fail);
    let ((lo, lo_list), (hi, hi_list)) = (lo?, hi?);
    if lo_list != hi_list || lo.len() != hi.len() {
        fail(
            &at,
            format!(
                "`lo` and `hi` must both be numbers or lists of the same length (got {} and {})",
                lo.len(),
                hi.len()
            ),
        );
        return None;
    }
    if tied && !list {
        fail(
            &format!("{source}.tied"),
            "the key holds a number, not a list: `tied` (one value for every element of a \
             list) does not apply; leave it out"
                .into(),
        );
        return None;
    }
    if tied && lo_list {
        fail(
            &at,
            "with `tied: true` the key takes one value for every element: give `lo` and `hi` \
             as numbers"
                .into(),
        );
        return None;
    }
    if list && !tied && !lo_list {
        fail(
            &at,
            "the key holds a list: give `lo` and `hi` as lists (each element its own \
             dimension), or write `tied: true` for one value for every element"
                .into(),
        );
        return None;
    }
    if !list && lo_list {
        fail(
            &at,
            "the key holds a number: give `lo` and `hi` as numbers".into(),
        );
        return None;
    }
    for (i, (l, h)) in lo.iter().zip(&hi).enumerate() {
        let element = if lo_list {
            format!(" (element {i})")
        } else {
            String::new()
        };
        if l >= h {
            fail(
                &at,
                format!(
                    "{} bounds{element}: lo = {l} is not below hi = {h}; a range needs lo < hi",
                    if l == h { "empty" } else { "inverted" }
                ),
            );
            return None;
        }
        if log && *l <= 0.0 {
            fail(
                &format!("{at}.lo"),
                format!(
                    "log_uniform needs lo > 0 (got {l}{element}); use uniform for a range \
                     that reaches 0 or below"
                ),
            );
            return None;
        }
    }
    Some(KeyRange::Continuous {
        log,
        lo,
        hi,
        lists: lo_list,
        tied,
    })
}
