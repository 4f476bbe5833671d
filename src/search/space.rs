//! The space a search explores: the keys it sets and their ranges, and
//! the map from a point of the unit cube (plus a choice index per discrete
//! key) to the values written into a run configuration.
//!
//! Every search method works in the unit cube [0, 1]^d of the continuous
//! dimensions, so that one step size means the same for every key: a
//! `uniform` dimension maps u ↦ lo + u·(hi − lo), a `log_uniform` one
//! u ↦ exp(ln lo + u·(ln hi − ln lo)) (the portable `exp` and `ln` of
//! `stats::portable`, so a point gives the same value on every
//! platform). A `choice` key is a discrete dimension of its own.

use serde_json::Value;

use crate::math::exp;
use crate::stats::portable::ln;

/// How a continuous key's values spread over its dimensions.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A number: one dimension.
    Scalar,
    /// A list, each element its own dimension (`lo` and `hi` are lists).
    Elements,
    /// A list of this length, one value for every element (`tied: true`):
    /// one dimension.
    Tied(usize),
}

/// What a key may take.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamKind {
    /// A continuous range per dimension: `lo[i] < hi[i]`, both > 0 when `log`.
    Continuous {
        /// Sampled uniformly in ln x (`log_uniform`) rather than in x (`uniform`).
        log: bool,
        /// Lower bound of each dimension (one for [`Shape::Scalar`] and [`Shape::Tied`]).
        lo: Vec<f64>,
        /// Upper bound of each dimension.
        hi: Vec<f64>,
        /// How the dimensions become the key's value.
        shape: Shape,
    },
    /// One of these values (at least one).
    Choice(Vec<Value>),
}

/// One searched key.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Dotted key path into the run configuration, e.g. `controller.fuzzy.eta`.
    pub path: String,
    /// Its range.
    pub kind: ParamKind,
}

/// A point of a [`Space`]: a coordinate in [0, 1] per continuous dimension
/// and an index per choice key, both in [`Space::params`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// One coordinate in [0, 1] per continuous dimension.
    pub unit: Vec<f64>,
    /// One index per choice key.
    pub choices: Vec<usize>,
}

/// One dimension as a table shows it: its name and kind.
#[derive(Debug, Clone, PartialEq)]
pub struct DimensionInfo {
    /// The key path, with `[i]` for an element of a list key.
    pub name: String,
    /// Continuous on a log scale.
    pub log: bool,
    /// A choice key (its values are the key's values, not numbers in a range).
    pub choice: bool,
}

/// The value of one dimension at a point.
#[derive(Debug, Clone, PartialEq)]
pub enum DimensionValue {
    /// A continuous dimension's value (in the key's unit).
    Number(f64),
    /// A choice key's value.
    Choice(Value),
}

/// The searched keys, in the order written.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// The keys.
    pub params: Vec<Param>,
}

impl Space {
    /// Number of continuous dimensions.
    pub fn continuous_dims(&self) -> usize {
        self.params
            .iter()
            .map(|p| match &p.kind {
                ParamKind::Continuous { lo, .. } => lo.len(),
                ParamKind::Choice(_) => 0,
            })
            .sum()
    }

    /// The number of values of each choice key.
    pub fn choice_sizes(&self) -> Vec<usize> {
        self.params
            .iter()
            .filter_map(|p| match &p.kind {
                ParamKind::Choice(options) => Some(options.len()),
                ParamKind::Continuous { .. } => None,
            })
            .collect()
    }

    /// Every dimension, continuous and choice, in the order [`Space::dimension_values`] gives.
    pub fn dimensions(&self) -> Vec<DimensionInfo> {
        let mut out = Vec::new();
        for p in &self.params {
            match &p.kind {
                ParamKind::Continuous { log, lo, shape, .. } => {
                    for i in 0..lo.len() {
                        let name = match shape {
                            Shape::Elements => format!("{}[{i}]", p.path),
                            Shape::Scalar | Shape::Tied(_) => p.path.clone(),
                        };
                        out.push(DimensionInfo {
                            name,
                            log: *log,
                            choice: false,
                        });
                    }
                }
                ParamKind::Choice(_) => out.push(DimensionInfo {
                    name: p.path.clone(),
                    log: false,
                    choice: true,
                }),
            }
        }
        out
    }

    /// The value of every dimension at `point`, in [`Space::dimensions`] order.
    pub fn dimension_values(&self, point: &Point) -> Vec<DimensionValue> {
        let mut unit = point.unit.iter();
        let mut choices = point.choices.iter();
        let mut out = Vec::new();
        for p in &self.params {
            match &p.kind {
                ParamKind::Continuous { log, lo, hi, .. } => {
                    for (l, h) in lo.iter().zip(hi) {
                        let u = unit.next().copied().unwrap_or(0.5);
                        out.push(DimensionValue::Number(scale(u, *l, *h, *log)));
                    }
                }
                ParamKind::Choice(options) => {
                    let i = choices.next().copied().unwrap_or(0).min(options.len() - 1);
                    out.push(DimensionValue::Choice(options[i].clone()));
                }
            }
        }
        out
    }

    /// The key path and value each key is written with at `point`.
    pub fn values(&self, point: &Point) -> Vec<(String, Value)> {
        let values = self.dimension_values(point);
        let mut at = values.into_iter();
        self.params
            .iter()
            .map(|p| {
                let value = match &p.kind {
                    ParamKind::Continuous { lo, shape, .. } => {
                        let numbers: Vec<f64> = (&mut at)
                            .take(lo.len())
                            .map(|v| match v {
                                DimensionValue::Number(x) => x,
                                DimensionValue::Choice(_) => f64::NAN,
                            })
                            .collect();
                        match shape {
                            Shape::Scalar => number(numbers[0]),
                            Shape::Elements => {
                                Value::Array(numbers.into_iter().map(number).collect())
                            }
                            Shape::Tied(n) => Value::Array(vec![number(numbers[0]); *n]),
                        }
                    }
                    ParamKind::Choice(_) => match at.next() {
                        Some(DimensionValue::Choice(v)) => v,
                        _ => Value::Null,
                    },
                };
                (p.path.clone(), value)
            })
            .collect()
    }
}

/// A JSON number (NaN, which no search produces, becomes null).
fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// The value at `u` ∈ [0, 1] of the range [lo, hi], linear or in ln x;
/// exactly `lo` at 0 and `hi` at 1.
pub fn scale(u: f64, lo: f64, hi: f64, log: bool) -> f64 {
    let u = u.clamp(0.0, 1.0);
    if u == 0.0 {
        return lo;
    }
    if u == 1.0 {
        return hi;
    }
    if log {
        let (a, b) = (ln(lo), ln(hi));
        exp(a + u * (b - a)).clamp(lo, hi)
    } else {
        (lo + u * (hi - lo)).clamp(lo, hi)
    }
}

/// The coordinate in [0, 1] of `x` in the range [lo, hi] (the inverse of [`scale`]).
#[cfg(test)]
pub fn unscale(x: f64, lo: f64, hi: f64, log: bool) -> f64 {
    let u = if log {
        (ln(x) - ln(lo)) / (ln(hi) - ln(lo))
    } else {
        (x - lo) / (hi - lo)
    };
    u.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn space() -> Space {
        Space {
            params: vec![
                Param {
                    path: "controller.fuzzy.eta".into(),
                    kind: ParamKind::Continuous {
                        log: true,
                        lo: vec![1.0],
                        hi: vec![1000.0],
                        shape: Shape::Scalar,
                    },
                },
                Param {
                    path: "controller.fuzzy.labels".into(),
                    kind: ParamKind::Choice(vec![json!(2), json!(3), json!(5)]),
                },
                Param {
                    path: "controller.pd.kp".into(),
                    kind: ParamKind::Continuous {
                        log: false,
                        lo: vec![0.0, 1.0, 2.0],
                        hi: vec![1.0, 3.0, 6.0],
                        shape: Shape::Elements,
                    },
                },
                Param {
                    path: "controller.fuzzy.range".into(),
                    kind: ParamKind::Continuous {
                        log: true,
                        lo: vec![0.01],
                        hi: vec![1.0],
                        shape: Shape::Tied(3),
                    },
                },
            ],
        }
    }

    #[test]
    fn a_point_maps_to_the_values_written() {
        let s = space();
        assert_eq!(s.continuous_dims(), 5);
        assert_eq!(s.choice_sizes(), vec![3]);
        let point = Point {
            unit: vec![0.5, 0.25, 0.5, 1.0, 0.5],
            choices: vec![2],
        };
        let values = s.values(&point);
        // Hand values: 10^(3·0.5) = 31.62…; 0.25; 1 + 0.5·2 = 2; 6; 10^(−2 + 0.5·2) = 0.1.
        let eta = values[0].1.as_f64().unwrap();
        assert!((eta - 1000f64.sqrt()).abs() < 1e-12, "{eta}");
        assert_eq!(values[1], ("controller.fuzzy.labels".into(), json!(5)));
        assert_eq!(values[2].1, json!([0.25, 2.0, 6.0]));
        let range = values[3].1.as_array().unwrap();
        assert_eq!(range.len(), 3);
        assert!(
            range
                .iter()
                .all(|v| (v.as_f64().unwrap() - 0.1).abs() < 1e-15)
        );
        let names: Vec<String> = s.dimensions().into_iter().map(|d| d.name).collect();
        assert_eq!(
            names,
            [
                "controller.fuzzy.eta",
                "controller.fuzzy.labels",
                "controller.pd.kp[0]",
                "controller.pd.kp[1]",
                "controller.pd.kp[2]",
                "controller.fuzzy.range",
            ]
        );
    }

    #[test]
    fn the_ends_of_the_cube_are_the_bounds_exactly_and_unscale_inverts() {
        assert_eq!(scale(0.0, 0.005, 0.5, true), 0.005);
        assert_eq!(scale(1.0, 0.005, 0.5, true), 0.5);
        for &u in &[0.1, 0.37, 0.9] {
            let x = scale(u, 0.005, 0.5, true);
            assert!((unscale(x, 0.005, 0.5, true) - u).abs() < 1e-12);
            let y = scale(u, -2.0, 3.0, false);
            assert!((unscale(y, -2.0, 3.0, false) - u).abs() < 1e-12);
        }
    }
}
