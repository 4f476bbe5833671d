//! Replicate draws: the values a replicate sets on the keys an experiment
//! lists (issue 9 §1), reproducible on every machine.
//!
//! Each (experiment seed, key path, replicate) owns one ChaCha20 stream,
//! keyed by SHA-256 of those three (see [`stream`]). A draw therefore
//! depends on nothing else: not on the cell or the variant (so replicate r
//! sees the same values everywhere — common random numbers, which make the
//! comparison of variants paired), not on which other keys are drawn or in
//! which order, not on the number of replicates, threads or the machine
//! (ChaCha20's output is fixed by its specification; the conversions below
//! use only exactly rounded IEEE operations and the portable `ln` of
//! [`super::portable`]).
//!
//! Element i of a list value uses the i-th 64-bit word of the stream, by
//! inversion: uniform lo + (hi − lo) u, normal mean + std Φ⁻¹(u). So a list's
//! first elements do not depend on its length, and cells that draw the same
//! key from different parameters (e.g. a mass spread around each mass
//! factor) get values coupled through the same u.

use std::fmt;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use sha2::{Digest, Sha256};

use super::normal::normal_quantile;

/// Domain separation of the stream key; bump the version if the derivation
/// ever changes (it would change every draw, and so every run id).
const STREAM_DOMAIN: &[u8] = b"neurointerface/replicate-draw/v1\0";

/// Seeds are drawn uniformly from [0, 2⁵³): exact in an f64, a JSON number
/// or a JavaScript number, and with 2⁵³ values a collision between two
/// replicates is negligible (p ≈ n²/2⁵⁴ ≈ 6·10⁻¹¹ for n = 1,000).
pub const SEED_LIMIT: u64 = 1 << 53;

/// 2⁻⁵³.
const UNIT: f64 = 1.0 / 9_007_199_254_740_992.0;

/// A parameter given as one number for every element or one per element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Param {
    /// The same number for every element (or a scalar key).
    Scalar(f64),
    /// One number per element of a list-valued key.
    List(Vec<f64>),
}

impl Param {
    fn len(&self) -> Option<usize> {
        match self {
            Param::Scalar(_) => None,
            Param::List(values) => Some(values.len()),
        }
    }

    /// Element i (a scalar broadcasts).
    fn at(&self, i: usize) -> f64 {
        match self {
            Param::Scalar(value) => *value,
            Param::List(values) => values[i],
        }
    }

    /// (label, value) of every element, labelled `name` or `name[i]`.
    fn labelled(&self, name: &str) -> Vec<(String, f64)> {
        match self {
            Param::Scalar(value) => vec![(name.to_string(), *value)],
            Param::List(values) => values
                .iter()
                .enumerate()
                .map(|(i, &v)| (format!("{name}[{i}]"), v))
                .collect(),
        }
    }
}

/// How a replicate draws one key. Serialised as the word `seed` or a map
/// with one key, `uniform` or `normal` (unknown fields are refused):
///
/// ```yaml
/// controller.nn.seed: seed
/// robot.mass: {normal: {mean: 10.0, std: 0.5}}
/// initial.offset: {uniform: {lo: [-0.1, -0.1, 0.0], hi: [0.1, 0.1, 0.0]}}
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// An integer seed, uniform on [0, [`SEED_LIMIT`]).
    Seed,
    /// Uniform on [lo, hi] per element (lo = hi gives exactly lo). Both
    /// scalars: a number; otherwise a list (a scalar bound broadcasts).
    Uniform {
        /// Lower bound(s), finite, ≤ hi.
        lo: Param,
        /// Upper bound(s), finite; hi − lo must be finite too.
        hi: Param,
    },
    /// Normal with the given mean(s) and standard deviation(s) (std = 0
    /// gives exactly the mean). Both scalars: a number; otherwise a list.
    Normal {
        /// Mean(s), finite.
        mean: Param,
        /// Standard deviation(s), finite and ≥ 0.
        std: Param,
    },
}

/// The names a [`Distribution`] is written with.
const DISTRIBUTION_NAMES: &[&str] = &["seed", "uniform", "normal"];

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct UniformFields<P> {
    lo: P,
    hi: P,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NormalFields<P> {
    mean: P,
    std: P,
}

impl Serialize for Distribution {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Distribution::Seed => serializer.serialize_str("seed"),
            Distribution::Uniform { lo, hi } => {
                let mut map = serializer.serialize_map(Some(1))?;
                map.serialize_entry("uniform", &UniformFields { lo, hi })?;
                map.end()
            }
            Distribution::Normal { mean, std } => {
                let mut map = serializer.serialize_map(Some(1))?;
                map.serialize_entry("normal", &NormalFields { mean, std })?;
                map.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for Distribution {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct DistributionVisitor;

        impl<'de> Visitor<'de> for DistributionVisitor {
            type Value = Distribution;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("`seed`, `{uniform: {lo, hi}}` or `{normal: {mean, std}}`")
            }

            fn visit_str<E: de::Error>(self, name: &str) -> Result<Distribution, E> {
                match name {
                    "seed" => Ok(Distribution::Seed),
                    "uniform" | "normal" => Err(E::custom(format!(
                        "`{name}` needs its parameters: {}",
                        if name == "uniform" {
                            "{uniform: {lo: .., hi: ..}}"
                        } else {
                            "{normal: {mean: .., std: ..}}"
                        }
                    ))),
                    other => Err(E::unknown_variant(other, DISTRIBUTION_NAMES)),
                }
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Distribution, A::Error> {
                let Some(name) = map.next_key::<String>()? else {
                    return Err(de::Error::invalid_length(0, &self));
                };
                let distribution = match name.as_str() {
                    "uniform" => {
                        let UniformFields { lo, hi } = map.next_value()?;
                        Distribution::Uniform { lo, hi }
                    }
                    "normal" => {
                        let NormalFields { mean, std } = map.next_value()?;
                        Distribution::Normal { mean, std }
                    }
                    other => return Err(de::Error::unknown_variant(other, &["uniform", "normal"])),
                };
                if let Some(extra) = map.next_key::<String>()? {
                    return Err(de::Error::custom(format!(
                        "one distribution per key, found `{name}` and `{extra}`"
                    )));
                }
                Ok(distribution)
            }
        }

        deserializer.deserialize_any(DistributionVisitor)
    }
}

/// A drawn value, to be written into a run's resolved configuration.
#[derive(Debug, Clone, PartialEq)]
pub enum Drawn {
    /// From [`Distribution::Seed`].
    Seed(u64),
    /// A scalar draw.
    Number(f64),
    /// A list draw.
    List(Vec<f64>),
}

impl Drawn {
    /// As a JSON value (an integer, a number or an array of numbers). Drawn
    /// numbers are always finite, so this never gives null.
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Drawn::Seed(seed) => serde_json::Value::from(*seed),
            Drawn::Number(x) => serde_json::Value::from(*x),
            Drawn::List(xs) => serde_json::Value::from(xs.clone()),
        }
    }
}

/// What is wrong with a [`Distribution`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DrawProblem {
    /// NaN or ±∞ where a finite number is needed.
    #[error("{what} = {value:?} is not a finite number")]
    NonFinite {
        /// Which parameter, e.g. `normal.std[2]`.
        what: String,
        /// The value given.
        value: f64,
    },
    /// A negative standard deviation.
    #[error("{what} = {value:?} is negative; a standard deviation must be >= 0")]
    NegativeStd {
        /// Which parameter, e.g. `normal.std[1]`.
        what: String,
        /// The value given.
        value: f64,
    },
    /// lo > hi.
    #[error("{lo_what} = {lo:?} is above {hi_what} = {hi:?}; uniform bounds need lo <= hi")]
    LoAboveHi {
        /// e.g. `uniform.lo[0]`.
        lo_what: String,
        /// The lower bound given.
        lo: f64,
        /// e.g. `uniform.hi[0]`.
        hi_what: String,
        /// The upper bound given.
        hi: f64,
    },
    /// hi − lo overflows.
    #[error("{what}: the interval [{lo:?}, {hi:?}] is wider than the largest f64")]
    TooWide {
        /// e.g. `uniform[1]`.
        what: String,
        /// The lower bound given.
        lo: f64,
        /// The upper bound given.
        hi: f64,
    },
    /// |mean| + 9 std overflows, so a draw could be infinite.
    #[error("{what}: mean {mean:?} and std {std:?} can draw values beyond the f64 range")]
    TooLarge {
        /// e.g. `normal[0]`.
        what: String,
        /// The mean given.
        mean: f64,
        /// The standard deviation given.
        std: f64,
    },
    /// Two lists of different lengths.
    #[error(
        "{first} has {first_len} elements but {second} has {second_len}; give lists of one length, or one number for every element"
    )]
    LengthMismatch {
        /// e.g. `uniform.lo`.
        first: &'static str,
        /// Its length.
        first_len: usize,
        /// e.g. `uniform.hi`.
        second: &'static str,
        /// Its length.
        second_len: usize,
    },
    /// A list with no elements.
    #[error("{what} is an empty list; give at least one number")]
    EmptyList {
        /// e.g. `normal.mean`.
        what: &'static str,
    },
}

/// A problem of the distribution given for one key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key_path}: replicate draw: {problem}")]
pub struct DrawError {
    /// The key the distribution is for, e.g. `robot.mass`.
    pub key_path: String,
    /// What is wrong.
    pub problem: DrawProblem,
}

impl Distribution {
    /// Every problem of this distribution (empty when it can be drawn), each
    /// naming `key_path`; check before anything runs.
    pub fn problems(&self, key_path: &str) -> Vec<DrawError> {
        let mut problems = Vec::new();
        match self {
            Distribution::Seed => {}
            Distribution::Uniform { lo, hi } => {
                check_lengths(&mut problems, ("uniform.lo", lo), ("uniform.hi", hi));
                let lo_values = lo.labelled("uniform.lo");
                let hi_values = hi.labelled("uniform.hi");
                check_finite(&mut problems, lo_values.iter().chain(&hi_values));
                if problems.is_empty() {
                    for i in 0..element_count(lo, hi) {
                        let (l, h) = (lo.at(i), hi.at(i));
                        let pick = |labelled: &[(String, f64)]| {
                            labelled[i.min(labelled.len() - 1)].0.clone()
                        };
                        if l > h {
                            problems.push(DrawProblem::LoAboveHi {
                                lo_what: pick(&lo_values),
                                lo: l,
                                hi_what: pick(&hi_values),
                                hi: h,
                            });
                        } else if !(h - l).is_finite() {
                            problems.push(DrawProblem::TooWide {
                                what: element_label("uniform", lo, hi, i),
                                lo: l,
                                hi: h,
                            });
                        }
                    }
                }
            }
            Distribution::Normal { mean, std } => {
                check_lengths(&mut problems, ("normal.mean", mean), ("normal.std", std));
                let std_values = std.labelled("normal.std");
                check_finite(
                    &mut problems,
                    mean.labelled("normal.mean").iter().chain(&std_values),
                );
                for (what, value) in &std_values {
                    if *value < 0.0 {
                        problems.push(DrawProblem::NegativeStd {
                            what: what.clone(),
                            value: *value,
                        });
                    }
                }
                if problems.is_empty() {
                    for i in 0..element_count(mean, std) {
                        let (m, s) = (mean.at(i), std.at(i));
                        // |Φ⁻¹(u)| < 8.3 for the u drawn, so 9 std is a safe bound.
                        if !(m.abs() + 9.0 * s).is_finite() {
                            problems.push(DrawProblem::TooLarge {
                                what: element_label("normal", mean, std, i),
                                mean: m,
                                std: s,
                            });
                        }
                    }
                }
            }
        }
        problems
            .into_iter()
            .map(|problem| DrawError {
                key_path: key_path.to_string(),
                problem,
            })
            .collect()
    }
}

fn check_lengths(
    problems: &mut Vec<DrawProblem>,
    a: (&'static str, &Param),
    b: (&'static str, &Param),
) {
    for (name, param) in [a, b] {
        if param.len() == Some(0) {
            problems.push(DrawProblem::EmptyList { what: name });
        }
    }
    if let (Some(first_len), Some(second_len)) = (a.1.len(), b.1.len())
        && first_len != second_len
    {
        problems.push(DrawProblem::LengthMismatch {
            first: a.0,
            first_len,
            second: b.0,
            second_len,
        });
    }
}

fn check_finite<'a>(
    problems: &mut Vec<DrawProblem>,
    values: impl Iterator<Item = &'a (String, f64)>,
) {
    for (what, value) in values {
        if !value.is_finite() {
            problems.push(DrawProblem::NonFinite {
                what: what.clone(),
                value: *value,
            });
        }
    }
}

/// Number of elements drawn: 1 for two scalars, else the list length.
fn element_count(a: &Param, b: &Param) -> usize {
    a.len().or(b.len()).unwrap_or(1)
}

fn element_label(name: &str, a: &Param, b: &Param, i: usize) -> String {
    if a.len().is_none() && b.len().is_none() {
        name.to_string()
    } else {
        format!("{name}[{i}]")
    }
}

/// The random stream of one (experiment seed, key path, replicate):
/// ChaCha20 keyed by SHA-256(domain ‖ seed as 8 bytes LE ‖ key length as
/// 8 bytes LE ‖ key path in UTF-8 ‖ replicate as 4 bytes LE), with the
/// domain `"neurointerface/replicate-draw/v1\0"`. The length prefix keeps
/// the encoding unambiguous. Not std's `Hasher`, which is randomised per
/// process.
pub fn stream(experiment_seed: u64, key_path: &str, replicate: u32) -> ChaCha20Rng {
    let mut hasher = Sha256::new();
    hasher.update(STREAM_DOMAIN);
    hasher.update(experiment_seed.to_le_bytes());
    hasher.update((key_path.len() as u64).to_le_bytes());
    hasher.update(key_path.as_bytes());
    hasher.update(replicate.to_le_bytes());
    let key: [u8; 32] = hasher.finalize().into();
    ChaCha20Rng::from_seed(key)
}

/// Draws the value that `replicate` of the experiment with `experiment_seed`
/// sets on `key_path`. Validates `spec` first ([`Distribution::problems`]);
/// the error is its first problem.
///
/// - `seed`: the top 53 bits of the first 64-bit word: uniform on [0, 2⁵³).
/// - `uniform`: u = (w >> 11) 2⁻⁵³ ∈ [0, 1) from word w, value
///   lo + (hi − lo) u, kept in [lo, hi].
/// - `normal`: u = ((w >> 11) + ½) 2⁻⁵³ ∈ (0, 1), value mean + std Φ⁻¹(u)
///   (Φ⁻¹ by AS 241, within 3 ulp; |Φ⁻¹(u)| < 8.3).
///
/// ```
/// use neurointerface::stats::{draw, Distribution, Drawn, Param};
/// let mass = Distribution::Normal { mean: Param::Scalar(10.0), std: Param::Scalar(0.5) };
/// let a = draw(1, "robot.mass", 3, &mass).unwrap();
/// assert_eq!(a, draw(1, "robot.mass", 3, &mass).unwrap()); // reproducible
/// assert_ne!(a, draw(1, "robot.mass", 4, &mass).unwrap()); // replicates differ
/// assert!(matches!(a, Drawn::Number(x) if (7.0..13.0).contains(&x)));
/// ```
pub fn draw(
    experiment_seed: u64,
    key_path: &str,
    replicate: u32,
    spec: &Distribution,
) -> Result<Drawn, DrawError> {
    if let Some(first) = spec.problems(key_path).into_iter().next() {
        return Err(first);
    }
    let mut rng = stream(experiment_seed, key_path, replicate);
    let (a, b, element): (&Param, &Param, ElementFn) = match spec {
        Distribution::Seed => return Ok(Drawn::Seed(rng.next_u64() >> 11)),
        Distribution::Uniform { lo, hi } => (lo, hi, uniform_element),
        Distribution::Normal { mean, std } => (mean, std, normal_element),
    };
    let values: Vec<f64> = (0..element_count(a, b))
        .map(|i| element(a.at(i), b.at(i), rng.next_u64()))
        .collect();
    Ok(if a.len().is_none() && b.len().is_none() {
        Drawn::Number(values[0])
    } else {
        Drawn::List(values)
    })
}

/// One element from its two parameters and one 64-bit word of the stream.
type ElementFn = fn(f64, f64, u64) -> f64;

/// lo + (hi − lo) u with u = (w >> 11) 2⁻⁵³ ∈ [0, 1), clamped to [lo, hi]
/// against rounding.
fn uniform_element(lo: f64, hi: f64, word: u64) -> f64 {
    let u = (word >> 11) as f64 * UNIT;
    (lo + (hi - lo) * u).clamp(lo, hi)
}

/// mean + std Φ⁻¹(u) with u = ((w >> 11) + ½) 2⁻⁵³ ∈ (0, 1).
fn normal_element(mean: f64, std: f64, word: u64) -> f64 {
    let u = ((word >> 11) as f64 + 0.5) * UNIT;
    mean + std * normal_quantile(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scalar(x: f64) -> Param {
        Param::Scalar(x)
    }

    fn list(xs: &[f64]) -> Param {
        Param::List(xs.to_vec())
    }

    fn number(drawn: Drawn) -> f64 {
        match drawn {
            Drawn::Number(x) => x,
            other => panic!("expected a number, got {other:?}"),
        }
    }

    /// The first three words of stream(7, "controller.nn.seed", 3).
    const STREAM_7_NN_SEED_3: [u64; 3] = [
        0x4b25_916e_66a4_27a6,
        0x37c5_bd8d_74bf_a352,
        0x301a_af5a_21d7_3aae,
    ];

    // The reference values in these tests come from an independent Python
    // implementation: hashlib's SHA-256 for the key, a ChaCha20 block
    // function written from RFC 8439 (20 rounds, djb's 64-bit block counter
    // in words 12–13 and a zero nonce, as rand_chacha lays it out; checked on
    // the RFC's all-zero-key vector 0xade0b876, 0x903df1a0), the same integer
    // → u conversions, and mpmath at 50 digits for Φ⁻¹(u) = √2 erfinv(2u − 1).

    #[test]
    fn stream_is_chacha20_keyed_by_sha256() {
        let mut rng = stream(7, "controller.nn.seed", 3);
        let words = [rng.next_u64(), rng.next_u64(), rng.next_u64()];
        assert_eq!(words, STREAM_7_NN_SEED_3);
    }

    #[test]
    fn draws_match_an_independent_implementation() {
        let seeds: Vec<Drawn> = (0..3)
            .map(|r| draw(2024, "controller.nn.seed", r, &Distribution::Seed).unwrap())
            .collect();
        assert_eq!(
            seeds,
            [
                Drawn::Seed(2_773_899_741_586_243),
                Drawn::Seed(4_794_251_969_855_750),
                Drawn::Seed(3_816_004_982_654_280)
            ]
        );
        let offset = Distribution::Uniform {
            lo: list(&[-0.1, -0.1, 0.0]),
            hi: list(&[0.1, 0.2, 0.0]),
        };
        assert_eq!(
            draw(2024, "initial.offset", 1, &offset).unwrap(),
            Drawn::List(vec![
                0.027_240_210_109_556_184,
                0.156_851_525_083_612_41,
                0.0
            ])
        );
        // Normal: mpmath's correctly rounded z versus AS 241, within 1 ulp of
        // the drawn value.
        let mass = Distribution::Normal {
            mean: scalar(10.0),
            std: scalar(0.5),
        };
        for (replicate, want) in [(0, 10.080_828_152_153_469), (5, 10.725_096_557_899_459)] {
            let got = number(draw(2024, "robot.mass", replicate, &mass).unwrap());
            assert!(
                (got - want).abs() <= 2e-15,
                "replicate {replicate}: {got} vs {want}"
            );
        }
        let spread = Distribution::Normal {
            mean: list(&[0.0, 1.0]),
            std: list(&[0.05, 0.0]),
        };
        let Drawn::List(xs) = draw(2024, "initial.offset", 2, &spread).unwrap() else {
            panic!("expected a list")
        };
        // Φ⁻¹ by AS 241 is within 3 ulp: 0.05 z within about 4 ulp (6e-17) here.
        assert!(
            (xs[0] - 0.094_988_617_018_874_75).abs() <= 7e-17,
            "{}",
            xs[0]
        );
        assert_eq!(xs[1], 1.0);
    }

    #[test]
    fn normal_draws_are_pinned_bit_for_bit() {
        // Regression pins of this implementation's exact bits (checked to
        // within 1 ulp by the independent values above). A change here
        // changes every drawn configuration, and so every run id.
        let mass = Distribution::Normal {
            mean: scalar(10.0),
            std: scalar(0.5),
        };
        let bits: Vec<u64> = [0, 5]
            .iter()
            .map(|&r| number(draw(2024, "robot.mass", r, &mass).unwrap()).to_bits())
            .collect();
        assert_eq!(bits, NORMAL_PINS);
    }

    /// f64 bits of draw(2024, "robot.mass", r, normal(10, 0.5)) for r = 0, 5.
    const NORMAL_PINS: [u64; 2] = [4_621_864_619_793_461_446, 4_622_227_310_662_466_974];

    #[test]
    fn a_draw_depends_only_on_seed_key_and_replicate() {
        let spec = Distribution::Uniform {
            lo: scalar(0.0),
            hi: scalar(1.0),
        };
        let first = draw(9, "robot.mass", 4, &spec).unwrap();
        // Drawing other keys in between (or before) changes nothing.
        for key in ["robot.inertia", "controller.nn.seed", "robot.mass2"] {
            draw(9, key, 4, &spec).unwrap();
        }
        assert_eq!(draw(9, "robot.mass", 4, &spec).unwrap(), first);
        // Each of the three inputs matters.
        assert_ne!(draw(10, "robot.mass", 4, &spec).unwrap(), first);
        assert_ne!(draw(9, "robot.masS", 4, &spec).unwrap(), first);
        assert_ne!(draw(9, "robot.mass", 5, &spec).unwrap(), first);
        // The length prefix keeps (key, replicate) encodings apart.
        assert_ne!(
            stream(0, "a", 0x0000_0062).next_u64(),
            stream(0, "ab", 0).next_u64()
        );
    }

    #[test]
    fn list_prefixes_and_parameters_share_the_same_uniforms() {
        // Element i uses word i: a longer list starts like a shorter one.
        let short = Distribution::Normal {
            mean: list(&[0.0, 0.0]),
            std: scalar(1.0),
        };
        let long = Distribution::Normal {
            mean: list(&[0.0, 0.0, 5.0]),
            std: scalar(1.0),
        };
        let (Drawn::List(a), Drawn::List(b)) = (
            draw(1, "k", 0, &short).unwrap(),
            draw(1, "k", 0, &long).unwrap(),
        ) else {
            panic!("expected lists")
        };
        assert_eq!(a[..], b[..2]);
        // Other parameters transform the same standard draw (coupled cells).
        let z = number(
            draw(
                1,
                "k",
                3,
                &Distribution::Normal {
                    mean: scalar(0.0),
                    std: scalar(1.0),
                },
            )
            .unwrap(),
        );
        let shifted = number(
            draw(
                1,
                "k",
                3,
                &Distribution::Normal {
                    mean: scalar(20.0),
                    std: scalar(2.0),
                },
            )
            .unwrap(),
        );
        assert_eq!(shifted, 20.0 + 2.0 * z);
    }

    #[test]
    fn degenerate_distributions_give_exact_values() {
        let point = Distribution::Uniform {
            lo: scalar(0.3),
            hi: scalar(0.3),
        };
        let mean_only = Distribution::Normal {
            mean: list(&[1.5, -2.0]),
            std: scalar(0.0),
        };
        for r in 0..50 {
            assert_eq!(draw(3, "x", r, &point).unwrap(), Drawn::Number(0.3));
            assert_eq!(
                draw(3, "x", r, &mean_only).unwrap(),
                Drawn::List(vec![1.5, -2.0])
            );
        }
    }

    #[test]
    fn normal_draws_have_the_right_mean_variance_and_tails() {
        // 100,000 draws of normal(10, 0.5): 20,000 replicates × 5 elements
        // (the streams of many replicates, and many words of each). Sd of the
        // mean 0.5/√n = 0.0016, of the variance 0.25 √(2/n) = 0.0011, of the
        // fraction beyond ±1.96 sd √(0.05 · 0.95/n) = 0.0007: bounds at ~5 sd.
        let n = 100_000;
        let spec = Distribution::Normal {
            mean: list(&[10.0; 5]),
            std: scalar(0.5),
        };
        let xs: Vec<f64> = (0..20_000)
            .flat_map(|r| match draw(77, "robot.mass", r, &spec).unwrap() {
                Drawn::List(xs) => xs,
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(xs.len(), n);
        // Element 0 alone (one word per stream): its mean within 5 sd.
        let first = xs.iter().step_by(5).sum::<f64>() / 20_000.0;
        assert!(
            (first - 10.0).abs() < 5.0 * 0.5 / 20_000f64.sqrt(),
            "first elements {first}"
        );
        let mean = xs.iter().sum::<f64>() / n as f64;
        let variance = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let tails = xs
            .iter()
            .filter(|x| ((*x - 10.0) / 0.5).abs() > 1.959_963_985)
            .count() as f64
            / n as f64;
        let above = xs.iter().filter(|&&x| x > 10.0).count() as f64 / n as f64;
        assert!((mean - 10.0).abs() < 0.008, "mean {mean}");
        assert!((variance - 0.25).abs() < 0.0055, "variance {variance}");
        assert!((tails - 0.05).abs() < 0.0035, "tails {tails}");
        assert!((above - 0.5).abs() < 0.008, "above the mean {above}");
    }

    #[test]
    fn uniform_and_seed_draws_have_the_right_distribution() {
        // 100,000 draws of uniform(−1, 3) (20,000 replicates × 5 elements):
        // mean 1 with sd (4/√12)/√n = 0.0037, variance 16/12 with sd
        // √(µ₄ − σ⁴)/√n = √(256/80 − 16/9)/√n = 0.0038, P(x < 0) = ¼ with sd
        // 0.0014: bounds at 5 sd.
        let n = 100_000;
        let spec = Distribution::Uniform {
            lo: scalar(-1.0),
            hi: list(&[3.0; 5]),
        };
        let xs: Vec<f64> = (0..20_000)
            .flat_map(|r| match draw(5, "u", r, &spec).unwrap() {
                Drawn::List(xs) => xs,
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(xs.len(), n);
        let mean = xs.iter().sum::<f64>() / n as f64;
        let variance = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!((mean - 1.0).abs() < 0.019, "mean {mean}");
        assert!(
            (variance - 16.0 / 12.0).abs() < 0.019,
            "variance {variance}"
        );
        assert!(xs.iter().all(|x| (-1.0..=3.0).contains(x)));
        let below_zero = xs.iter().filter(|&&x| x < 0.0).count() as f64 / n as f64;
        assert!((below_zero - 0.25).abs() < 0.007, "P(x < 0) {below_zero}");
        // 20,000 seeds: below 2⁵³, all distinct, top bit set in about half
        // (sd 0.0035).
        let seeds: Vec<u64> = (0..20_000)
            .map(
                |r| match draw(5, "controller.nn.seed", r, &Distribution::Seed).unwrap() {
                    Drawn::Seed(s) => s,
                    other => panic!("{other:?}"),
                },
            )
            .collect();
        assert!(seeds.iter().all(|&s| s < SEED_LIMIT));
        let distinct: std::collections::BTreeSet<u64> = seeds.iter().copied().collect();
        assert_eq!(distinct.len(), seeds.len());
        let high = seeds.iter().filter(|&&s| s >= SEED_LIMIT / 2).count() as f64 / 20_000.0;
        assert!((high - 0.5).abs() < 0.018, "top bit {high}");
    }

    #[test]
    fn bad_distributions_are_refused_with_clear_messages() {
        let messages = |spec: &Distribution| -> Vec<String> {
            spec.problems("robot.mass")
                .iter()
                .map(|e| e.to_string())
                .collect()
        };
        assert_eq!(
            messages(&Distribution::Normal {
                mean: scalar(10.0),
                std: scalar(-0.5)
            }),
            [
                "robot.mass: replicate draw: normal.std = -0.5 is negative; a standard deviation must be >= 0"
            ]
        );
        assert_eq!(
            messages(&Distribution::Uniform {
                lo: list(&[0.0, 2.0]),
                hi: list(&[1.0, 1.0])
            }),
            [
                "robot.mass: replicate draw: uniform.lo[1] = 2.0 is above uniform.hi[1] = 1.0; uniform bounds need lo <= hi"
            ]
        );
        assert_eq!(
            messages(&Distribution::Uniform {
                lo: scalar(2.0),
                hi: list(&[3.0, 1.0])
            }),
            [
                "robot.mass: replicate draw: uniform.lo = 2.0 is above uniform.hi[1] = 1.0; uniform bounds need lo <= hi"
            ]
        );
        assert_eq!(
            messages(&Distribution::Normal {
                mean: list(&[1.0, 2.0, 3.0]),
                std: list(&[0.1, 0.1])
            }),
            [
                "robot.mass: replicate draw: normal.mean has 3 elements but normal.std has 2; give lists of one length, or one number for every element"
            ]
        );
        assert_eq!(
            messages(&Distribution::Normal {
                mean: list(&[]),
                std: scalar(1.0)
            }),
            ["robot.mass: replicate draw: normal.mean is an empty list; give at least one number"]
        );
        assert_eq!(
            messages(&Distribution::Uniform {
                lo: scalar(-1e308),
                hi: scalar(1e308)
            }),
            [
                "robot.mass: replicate draw: uniform: the interval [-1e308, 1e308] is wider than the largest f64"
            ]
        );
        assert_eq!(
            messages(&Distribution::Normal {
                mean: scalar(1e308),
                std: list(&[1.0, 1e307])
            }),
            [
                "robot.mass: replicate draw: normal[1]: mean 1e308 and std 1e307 can draw values beyond the f64 range"
            ]
        );
        // Every problem at once, non-finite values by element.
        let all = messages(&Distribution::Normal {
            mean: list(&[f64::NAN, 1.0]),
            std: list(&[-1.0, f64::INFINITY]),
        });
        assert_eq!(
            all,
            [
                "robot.mass: replicate draw: normal.mean[0] = NaN is not a finite number",
                "robot.mass: replicate draw: normal.std[1] = inf is not a finite number",
                "robot.mass: replicate draw: normal.std[0] = -1.0 is negative; a standard deviation must be >= 0",
            ]
        );
        // draw refuses with the first problem, and never panics.
        let err = draw(
            1,
            "robot.mass",
            0,
            &Distribution::Normal {
                mean: scalar(1.0),
                std: scalar(-1.0),
            },
        );
        assert!(
            matches!(err, Err(DrawError { ref key_path, problem: DrawProblem::NegativeStd { .. } }) if key_path == "robot.mass")
        );
        assert!(Distribution::Seed.problems("x").is_empty());
    }

    #[test]
    fn distributions_read_from_yaml_and_drawn_values_write_json() {
        let text = "
controller.nn.seed: seed
robot.mass: {normal: {mean: 10, std: 0.5}}
initial.offset:
  uniform: {lo: [-0.1, -0.1, 0.0], hi: [0.1, 0.1, 0.0]}
";
        let specs: std::collections::BTreeMap<String, Distribution> =
            serde_yaml_ng::from_str(text).unwrap();
        assert_eq!(specs["controller.nn.seed"], Distribution::Seed);
        assert_eq!(
            specs["robot.mass"],
            Distribution::Normal {
                mean: scalar(10.0),
                std: scalar(0.5)
            }
        );
        assert_eq!(
            specs["initial.offset"],
            Distribution::Uniform {
                lo: list(&[-0.1, -0.1, 0.0]),
                hi: list(&[0.1, 0.1, 0.0])
            }
        );
        let refused = |text: &str| {
            serde_yaml_ng::from_str::<Distribution>(text)
                .unwrap_err()
                .to_string()
        };
        assert!(
            refused("{normal: {mean: 1, sd: 2}}").contains("unknown field `sd`"),
            "{}",
            refused("{normal: {mean: 1, sd: 2}}")
        );
        assert!(refused("gauss").contains("unknown variant `gauss`"));
        assert!(refused("normal").contains("needs its parameters"));
        assert!(
            refused("{normal: {mean: 1, std: 2}, uniform: {lo: 0, hi: 1}}")
                .contains("one distribution per key")
        );
        assert!(refused("{normal: {mean: 1}}").contains("missing field `std`"));
        // Round trip through JSON (map form there too).
        for spec in specs.values() {
            let json = serde_json::to_string(spec).unwrap();
            assert_eq!(
                &serde_json::from_str::<Distribution>(&json).unwrap(),
                spec,
                "{json}"
            );
        }
        assert_eq!(
            serde_json::to_string(&specs["robot.mass"]).unwrap(),
            r#"{"normal":{"mean":10.0,"std":0.5}}"#
        );
        assert_eq!(Drawn::Seed(42).to_json(), serde_json::json!(42));
        assert_eq!(Drawn::Number(0.25).to_json(), serde_json::json!(0.25));
        assert_eq!(
            Drawn::List(vec![1.5, -2.0]).to_json(),
            serde_json::json!([1.5, -2.0])
        );
    }
}
