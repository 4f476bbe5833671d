//! Shards: the K-th of N disjoint parts of an experiment's distinct runs,
//! balanced by expected cost and computed the same way on every machine.
//!
//! **The rule.** Each run gets an expected cost ([`RunCost::picoseconds`]).
//! The runs are sorted by cost, largest first, ties broken by run id
//! (byte order), then by position in the plan. Each run in that order goes
//! to the shard with the smallest load so far, ties to the lowest shard
//! index (longest-processing-time-first, LPT). Everything is integer
//! arithmetic on the experiment file's contents, so the split is the same on
//! every machine, for any thread count, and needs no coordination.
//!
//! LPT's makespan is within 4/3 of the optimum in the worst case, and when
//! runs are many against shards it is within one small run of the mean: the
//! last run placed on the busiest shard went there because that shard was the
//! least loaded, so max − mean ≤ that run's cost.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::fmt;
use std::num::NonZeroU32;
use std::str::FromStr;

/// The K-th of N shards, K from 1 to N (as in cargo-nextest's `--partition`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ShardSpec {
    index: u32,
    count: NonZeroU32,
}

/// Why a shard spec `K/N` was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardSpecError {
    /// Not of the form `K/N`.
    #[error("shard `{0}`: expected K/N with 1 <= K <= N, e.g. 2/7 (the 2nd of 7 shards)")]
    Form(String),
    /// K or N is not a whole number.
    #[error("shard `{text}`: {what} `{value}` is not a whole number; expected K/N, e.g. 2/7")]
    Number {
        /// The whole spec as given.
        text: String,
        /// `K` or `N`.
        what: &'static str,
        /// The offending part.
        value: String,
    },
    /// N = 0.
    #[error("shard `{0}`: N must be at least 1")]
    NoShards(String),
    /// K outside 1..=N.
    #[error("shard `{text}`: K must be from 1 to N = {count} (shards are numbered from 1)")]
    OutOfRange {
        /// The whole spec as given.
        text: String,
        /// N.
        count: u32,
    },
}

impl ShardSpec {
    /// Shard `index` of `count`, both counted from 1.
    pub fn new(index: u32, count: u32) -> Result<Self, ShardSpecError> {
        let text = format!("{index}/{count}");
        let count = NonZeroU32::new(count).ok_or_else(|| ShardSpecError::NoShards(text.clone()))?;
        if index == 0 || index > count.get() {
            return Err(ShardSpecError::OutOfRange {
                text,
                count: count.get(),
            });
        }
        Ok(Self { index, count })
    }

    /// The whole experiment as one shard (`1/1`).
    pub fn whole() -> Self {
        Self {
            index: 1,
            count: NonZeroU32::MIN,
        }
    }

    /// K, from 1.
    pub fn index(&self) -> u32 {
        self.index
    }

    /// N, at least 1.
    pub fn count(&self) -> u32 {
        self.count.get()
    }

    /// `shard-K-of-N`: a file-name fragment (lock files, logs).
    pub fn file_tag(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }
}

impl fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for ShardSpec {
    type Err = ShardSpecError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| ShardSpecError::Form(text.to_owned()))?;
        let number = |what: &'static str, value: &str| {
            // Digits only: `+3`, ` 3` and `3.0` are refused rather than guessed at.
            if value.is_empty() || !value.bytes().all(|b| b.is_ascii_digit()) {
                return Err(ShardSpecError::Number {
                    text: text.to_owned(),
                    what,
                    value: value.to_owned(),
                });
            }
            value.parse::<u32>().map_err(|_| ShardSpecError::Number {
                text: text.to_owned(),
                what,
                value: value.to_owned(),
            })
        };
        let (k, n) = (number("K", k)?, number("N", n)?);
        Self::new(k, n).map_err(|e| match e {
            ShardSpecError::OutOfRange { count, .. } => ShardSpecError::OutOfRange {
                text: text.to_owned(),
                count,
            },
            ShardSpecError::NoShards(_) => ShardSpecError::NoShards(text.to_owned()),
            other => other,
        })
    }
}

/// Per-step and per-run costs of the expected-cost model, in picoseconds on
/// one core of the reference machine (release build). Where each comes from:
///
/// - `cargo bench --bench fuzzy_step` (README, "Speed"): the loop with model
///   feedforward + PD runs at 7.96 M steps/s, i.e. 125.6 ns per step; with the
///   fuzzy term and 27 / 125 / 343 rules (3 inputs) at 3.85 / 2.65 /
///   1.89 M steps/s, i.e. 259.7 / 377.4 / 529.1 ns. The fuzzy term therefore
///   costs 134.1 / 251.8 / 403.5 ns. That is not a straight line in the rule
///   count (1.20 ns per rule from 27 to 125, 0.70 ns from 125 to 343), so the
///   model interpolates linearly between the measured points, extends the
///   first segment down to r = 0 (101.7 ns: the fixed part) and the last one
///   beyond 343. With centres and widths learning (27 rules) the loop runs at
///   2.20 M steps/s, 454.5 ns: the term costs 328.9 ns.
/// - `scripts/shard_costs.sh` for what the benches do not give: the runner's
///   own per-run timings (`sim_ms`), scaled so that model feedforward + PD is
///   the 125.6 ns above; medians of three runs on a loaded machine, good to
///   about ±20 %. The bare loop with PD and no feedforward is 119 ns, without
///   PD but with the model feedforward 121.7 ns: bare loop 115 ns, model
///   feedforward 6.6 ns, PD 4 ns. NN feedforward (4 → hidden → 2) over the
///   bare loop: 313 ns for [20], 646 ns for [40], 817 ns for [20, 20]; a
///   least-squares fit is 0.61 ns per multiply–add and 12.9 ns per hidden unit
///   (tanh), with no fixed part (within 6 % at each point). With centres and
///   widths learning, 125 rules cost 3.9 times what 27 rules cost (over the
///   loop), i.e. 1,291 ns at the bench's scale: 9.8 ns per added rule.
/// - `scripts/bench_runner.sh` (README, "Performance"): 998–1,181 runs/s at
///   `--jobs 1` with 8.8–9.6 % of the wall time outside the simulation, i.e.
///   about 80 µs per run of overhead (planning share, record, rename); 6 M
///   recorded rows in 5.8 s at `--jobs 2`, i.e. about 1.8 µs per recorded row
///   beyond the simulation.
pub mod per_step {
    /// Fixed cost of one run outside its steps (record, rename, bookkeeping).
    pub const RUN_PS: u64 = 80_000_000;
    /// The bare loop: plant, reference, errors, metrics, divergence check.
    pub const BASE_PS: u64 = 115_000;
    /// The exact model feedforward (Eq. 49 inverse dynamics).
    pub const MODEL_FEEDFORWARD_PS: u64 = 6_600;
    /// The PD compensator.
    pub const PD_PS: u64 = 4_000;
    /// NN feedforward: per multiply–add of a layer's weights.
    pub const NN_MAC_PS: u64 = 610;
    /// NN feedforward: per hidden unit (one tanh and its bias).
    pub const NN_UNIT_PS: u64 = 12_900;
    /// NN feedforward: fixed part (feature vector, standardisation); the fit
    /// leaves none.
    pub const NN_FIXED_PS: u64 = 0;
    /// Fuzzy term with fixed antecedents at 3 inputs: (rules, cost per
    /// step) at the measured points, with the fixed part at 0 rules.
    pub const FUZZY_POINTS: [(u64, u64); 4] =
        [(0, 101_670), (27, 134_100), (125, 251_800), (343, 403_500)];
    /// Fuzzy term with fixed antecedents: per rule beyond the last point.
    pub const FUZZY_RULE_PS: u64 = 696;
    /// Fuzzy term with learning centres and widths at 3 inputs: (rules,
    /// cost per step), the same fixed part at 0 rules.
    pub const FUZZY_LEARNING_POINTS: [(u64, u64); 3] =
        [(0, 101_670), (27, 328_900), (125, 1_291_000)];
    /// Fuzzy term with learning centres and widths: per rule beyond the last point.
    pub const FUZZY_LEARNING_RULE_PS: u64 = 9_800;
    /// One recorded trajectory row (conversion, Parquet encoding, write).
    pub const RECORDED_ROW_PS: u64 = 1_800_000;
}

/// The feedforward term of a run, as far as its cost goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FeedforwardCost {
    /// `controller.feedforward: none`.
    None,
    /// `controller.feedforward: model`.
    Model,
    /// `controller.feedforward: nn` with these hidden layer widths
    /// (`controller.nn.hidden`); the network maps 4 features to 2 torques.
    /// Training is not counted: networks are trained once, before the
    /// shards (`run --networks-only`), and loaded from the cache.
    Nn {
        /// Units per hidden layer.
        hidden: Vec<usize>,
    },
}

/// The fuzzy term of a run, as far as its cost goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FuzzyCost {
    /// Number of rules r = ℓⁿ.
    pub rules: u64,
    /// Number of inputs n.
    pub inputs: u32,
    /// Whether centres or widths learn (η_c > 0 or η_wd > 0).
    pub learns_antecedents: bool,
}

/// What the expected cost of one run depends on: plain numbers, so that the
/// model does not depend on how configurations are represented.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunCost {
    /// Simulation steps N = round(duration/Δt). A run that diverges stops
    /// early; that cannot be known before it runs, so the model takes N.
    pub steps: u64,
    /// The feedforward term.
    pub feedforward: FeedforwardCost,
    /// Whether the PD compensator is on.
    pub pd: bool,
    /// The fuzzy compensator, when on.
    pub fuzzy: Option<FuzzyCost>,
    /// Trajectory rows stored (⌈N / every⌉ with `record.trajectories`, else 0).
    pub recorded_rows: u64,
}

/// Input and output widths of the feedforward network (docs/model.md §7: two
/// velocity taps of two components in, two wheel torques out).
const NN_INPUTS: usize = 4;
const NN_OUTPUTS: usize = 2;

/// Cost of the fuzzy term per step: measured at 3 inputs (see [`per_step`]);
/// every rule's work is a product (or a sum of squares) over the n inputs, so
/// the part above the fixed one scales with n/3.
fn fuzzy_step_picoseconds(fuzzy: FuzzyCost) -> u128 {
    use per_step::*;
    let r = u128::from(fuzzy.rules);
    let fixed = u128::from(FUZZY_POINTS[0].1);
    let at_three_inputs = if fuzzy.learns_antecedents {
        piecewise_linear(&FUZZY_LEARNING_POINTS, FUZZY_LEARNING_RULE_PS, r)
    } else {
        piecewise_linear(&FUZZY_POINTS, FUZZY_RULE_PS, r)
    };
    let inputs = u128::from(fuzzy.inputs.max(1));
    fixed + (at_three_inputs - fixed) * inputs / 3
}

/// Linear between rising measured points (x, y), with `slope` per unit
/// beyond the last one; integer arithmetic, so the same on every machine.
fn piecewise_linear(points: &[(u64, u64)], slope: u64, x: u128) -> u128 {
    let points: Vec<(u128, u128)> = points
        .iter()
        .map(|&(x, y)| (u128::from(x), u128::from(y)))
        .collect();
    let last = points[points.len() - 1];
    match points.windows(2).find(|w| x <= w[1].0) {
        Some(w) => w[0].1 + (x - w[0].0) * (w[1].1 - w[0].1) / (w[1].0 - w[0].0),
        None => last.1 + (x - last.0) * u128::from(slope),
    }
}

impl RunCost {
    /// Expected cost of one simulation step, in picoseconds.
    pub fn step_picoseconds(&self) -> u128 {
        use per_step::*;
        let mut ps = u128::from(BASE_PS);
        ps += match &self.feedforward {
            FeedforwardCost::None => 0,
            FeedforwardCost::Model => u128::from(MODEL_FEEDFORWARD_PS),
            FeedforwardCost::Nn { hidden } => {
                let mut widths = Vec::with_capacity(hidden.len() + 2);
                widths.push(NN_INPUTS);
                widths.extend_from_slice(hidden);
                widths.push(NN_OUTPUTS);
                let macs: u128 = widths.windows(2).map(|w| (w[0] * w[1]) as u128).sum();
                let units: u128 = hidden.iter().map(|&h| h as u128).sum();
                u128::from(NN_FIXED_PS)
                    + macs * u128::from(NN_MAC_PS)
                    + units * u128::from(NN_UNIT_PS)
            }
        };
        if self.pd {
            ps += u128::from(PD_PS);
        }
        if let Some(fuzzy) = self.fuzzy {
            ps += fuzzy_step_picoseconds(fuzzy);
        }
        ps
    }

    /// Expected cost of the whole run, in picoseconds: a fixed part, the
    /// steps, and the recorded rows.
    pub fn picoseconds(&self) -> u128 {
        u128::from(per_step::RUN_PS)
            + u128::from(self.steps) * self.step_picoseconds()
            + u128::from(self.recorded_rows) * u128::from(per_step::RECORDED_ROW_PS)
    }
}

/// The split of a list of runs into N shards.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShardAssignment {
    count: NonZeroU32,
    /// For each input item, its shard counted from 0.
    shard_of: Vec<u32>,
    /// Total expected cost of each shard.
    loads: Vec<u128>,
}

impl ShardAssignment {
    /// Splits runs, given in plan order as (run id, expected cost), into
    /// `count` shards by the rule of the module docs.
    pub fn new<'a, I>(runs: I, count: NonZeroU32) -> Self
    where
        I: IntoIterator<Item = (&'a str, u128)>,
    {
        let runs: Vec<(&str, u128)> = runs.into_iter().collect();
        let mut order: Vec<usize> = (0..runs.len()).collect();
        order.sort_by(|&a, &b| {
            let (id_a, cost_a) = runs[a];
            let (id_b, cost_b) = runs[b];
            cost_b
                .cmp(&cost_a)
                .then_with(|| id_a.as_bytes().cmp(id_b.as_bytes()))
                .then(a.cmp(&b))
        });
        let shards = count.get() as usize;
        let mut loads = vec![0u128; shards];
        let mut shard_of = vec![0u32; runs.len()];
        // Min-heap on (load, shard index): the least-loaded shard, ties to
        // the lowest index.
        let mut heap: BinaryHeap<Reverse<(u128, u32)>> =
            (0..count.get()).map(|s| Reverse((0, s))).collect();
        for i in order {
            let Reverse((load, shard)) = heap.pop().expect("count >= 1 shards in the heap");
            let load = load.saturating_add(runs[i].1);
            loads[shard as usize] = load;
            shard_of[i] = shard;
            heap.push(Reverse((load, shard)));
        }
        Self {
            count,
            shard_of,
            loads,
        }
    }

    /// Number of shards N.
    pub fn count(&self) -> u32 {
        self.count.get()
    }

    /// Number of runs split.
    pub fn len(&self) -> usize {
        self.shard_of.len()
    }

    /// Whether there were no runs.
    pub fn is_empty(&self) -> bool {
        self.shard_of.is_empty()
    }

    /// The shard of the run at this position of the input.
    pub fn shard_of(&self, position: usize) -> ShardSpec {
        ShardSpec {
            index: self.shard_of[position] + 1,
            count: self.count,
        }
    }

    /// Whether the run at this position belongs to `shard`.
    pub fn belongs_to(&self, position: usize, shard: ShardSpec) -> bool {
        shard.count == self.count && self.shard_of[position] + 1 == shard.index
    }

    /// Input positions of the runs of `shard`, ascending; empty for a shard
    /// of another N.
    pub fn members(&self, shard: ShardSpec) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.belongs_to(i, shard))
            .collect()
    }

    /// Expected cost of each shard, in picoseconds, shard 1 first.
    pub fn loads(&self) -> &[u128] {
        &self.loads
    }

    /// Slowest shard's expected cost over the mean (1 = perfect balance);
    /// 1 when there is nothing to split.
    pub fn imbalance(&self) -> f64 {
        let total: u128 = self.loads.iter().sum();
        let max = self.loads.iter().copied().max().unwrap_or(0);
        if total == 0 {
            return 1.0;
        }
        max as f64 * self.loads.len() as f64 / total as f64
    }
}

/// Orders shard specs by (N, K); used to list shards in a stable order.
impl PartialOrd for ShardSpec {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for ShardSpec {
    fn cmp(&self, other: &Self) -> Ordering {
        (self.count, self.index).cmp(&(other.count, other.index))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(count: u32) -> NonZeroU32 {
        NonZeroU32::new(count).unwrap()
    }

    #[test]
    fn spec_parses_k_of_n_and_prints_it_back() {
        let s: ShardSpec = "3/7".parse().unwrap();
        assert_eq!((s.index(), s.count()), (3, 7));
        assert_eq!(s.to_string(), "3/7");
        assert_eq!(s.file_tag(), "shard-3-of-7");
        assert_eq!("1/1".parse::<ShardSpec>().unwrap(), ShardSpec::whole());
        assert_eq!("7/7".parse::<ShardSpec>().unwrap().index(), 7);
    }

    #[test]
    fn spec_refuses_what_is_not_k_of_n_with_a_message_saying_what_is_allowed() {
        let message = |t: &str| t.parse::<ShardSpec>().unwrap_err().to_string();
        assert_eq!(
            message("3"),
            "shard `3`: expected K/N with 1 <= K <= N, e.g. 2/7 (the 2nd of 7 shards)"
        );
        assert_eq!(
            message("0/3"),
            "shard `0/3`: K must be from 1 to N = 3 (shards are numbered from 1)"
        );
        assert_eq!(
            message("4/3"),
            "shard `4/3`: K must be from 1 to N = 3 (shards are numbered from 1)"
        );
        assert_eq!(message("1/0"), "shard `1/0`: N must be at least 1");
        assert_eq!(
            message("a/3"),
            "shard `a/3`: K `a` is not a whole number; expected K/N, e.g. 2/7"
        );
        assert_eq!(
            message("1/3.0"),
            "shard `1/3.0`: N `3.0` is not a whole number; expected K/N, e.g. 2/7"
        );
        for bad in [
            "",
            "/",
            "1/",
            "/3",
            " 1/3",
            "1/3 ",
            "+1/3",
            "-1/3",
            "1/2/3",
            "99999999999/3",
        ] {
            assert!(bad.parse::<ShardSpec>().is_err(), "{bad:?} accepted");
        }
    }

    /// Model feedforward + PD, 60 s at Δt = 0.02 (3,000 steps), no fuzzy.
    fn pd_run(steps: u64) -> RunCost {
        RunCost {
            steps,
            feedforward: FeedforwardCost::Model,
            pd: true,
            fuzzy: None,
            recorded_rows: 0,
        }
    }

    #[test]
    fn step_costs_reproduce_the_measured_loop_rates_they_are_taken_from() {
        // fuzzy_step bench: PD-only loop 7.96 M steps/s = 125.6 ns.
        let pd = pd_run(1).step_picoseconds() as f64 / 1e3;
        assert!((pd - 125.6).abs() < 0.5, "{pd}");
        // With 27 / 125 / 343 rules: 259.7 / 377.4 / 529.1 ns, within 0.5 %.
        for (labels, ns) in [(3u64, 259.7), (5, 377.4), (7, 529.1)] {
            let mut run = pd_run(1);
            run.fuzzy = Some(FuzzyCost {
                rules: labels.pow(3),
                inputs: 3,
                learns_antecedents: false,
            });
            let model = run.step_picoseconds() as f64 / 1e3;
            assert!(
                (model / ns - 1.0).abs() < 0.005,
                "{labels} labels: {model} vs {ns}"
            );
        }
        // Learning centres and widths, 27 rules: 2.20 M steps/s = 454.5 ns.
        let mut run = pd_run(1);
        run.fuzzy = Some(FuzzyCost {
            rules: 27,
            inputs: 3,
            learns_antecedents: true,
        });
        let model = run.step_picoseconds() as f64 / 1e3;
        assert!((model / 454.5 - 1.0).abs() < 0.005, "{model}");
        // scripts/shard_costs.sh: bare loop + PD 119 ns, model feedforward
        // without PD 121.7 ns; NN over the bare loop 313 / 646 / 817 ns for
        // [20] / [40] / [20, 20], within 6 %.
        let mut bare = pd_run(1);
        bare.feedforward = FeedforwardCost::None;
        let bare_pd = bare.step_picoseconds() as f64 / 1e3;
        assert!((bare_pd - 119.0).abs() < 0.5, "{bare_pd}");
        let mut model_only = pd_run(1);
        model_only.pd = false;
        let model_only = model_only.step_picoseconds() as f64 / 1e3;
        assert!((model_only - 121.7).abs() < 0.5, "{model_only}");
        for (hidden, ns) in [(vec![20], 313.0), (vec![40], 646.0), (vec![20, 20], 817.0)] {
            let mut nn = bare.clone();
            nn.feedforward = FeedforwardCost::Nn { hidden };
            let over_bare = nn.step_picoseconds() as f64 / 1e3 - bare_pd;
            assert!((over_bare / ns - 1.0).abs() < 0.06, "{over_bare} vs {ns}");
        }
    }

    #[test]
    fn fuzzy_cost_interpolates_between_measured_points_and_scales_with_inputs() {
        let fuzzy = |rules, inputs, learns_antecedents| {
            fuzzy_step_picoseconds(FuzzyCost {
                rules,
                inputs,
                learns_antecedents,
            })
        };
        // Halfway between 27 and 125 rules: (134.1 + 251.8) / 2 = 192.95 ns.
        assert_eq!(fuzzy(76, 3, false), 192_950);
        // Beyond 343: 403.5 + (1000 − 343) · 0.696 = 860.772 ns.
        assert_eq!(fuzzy(1000, 3, false), 860_772);
        // Below 27 on the first segment: 101.67 + 1 · (134.1 − 101.67) / 27.
        assert_eq!(fuzzy(1, 3, false), 101_670 + 32_430 / 27);
        // Six inputs, 27 rules: the part above the fixed 101.67 ns doubles.
        assert_eq!(fuzzy(27, 6, false), 101_670 + 2 * 32_430);
        // Learning: 328.9 ns at 27 rules; at one input a third of the part
        // above the fixed one; halfway to 125 rules (1,291 ns): 809.95 ns;
        // beyond: 9.8 ns per rule.
        assert_eq!(fuzzy(27, 3, true), 328_900);
        assert_eq!(fuzzy(27, 1, true), 101_670 + (328_900 - 101_670) / 3);
        assert_eq!(fuzzy(76, 3, true), 809_950);
        assert_eq!(fuzzy(225, 3, true), 1_291_000 + 100 * 9_800);
    }

    #[test]
    fn run_cost_is_fixed_part_plus_steps_times_step_cost_plus_rows() {
        let mut run = pd_run(3000);
        let step = run.step_picoseconds();
        assert_eq!(
            run.picoseconds(),
            u128::from(per_step::RUN_PS) + 3000 * step
        );
        run.recorded_rows = 600;
        assert_eq!(
            run.picoseconds(),
            u128::from(per_step::RUN_PS)
                + 3000 * step
                + 600 * u128::from(per_step::RECORDED_ROW_PS)
        );
    }

    #[test]
    fn nn_cost_counts_multiply_adds_and_hidden_units() {
        // 4 → 20 → 2: 4·20 + 20·2 = 120 multiply–adds, 20 hidden units.
        let cost = |hidden: Vec<usize>| {
            RunCost {
                steps: 1,
                feedforward: FeedforwardCost::Nn { hidden },
                pd: false,
                fuzzy: None,
                recorded_rows: 0,
            }
            .step_picoseconds()
        };
        use per_step::*;
        let base = u128::from(BASE_PS + NN_FIXED_PS);
        assert_eq!(
            cost(vec![20]),
            base + 120 * u128::from(NN_MAC_PS) + 20 * u128::from(NN_UNIT_PS)
        );
        // 4 → 20 → 20 → 2: 80 + 400 + 40 = 520, 40 units.
        assert_eq!(
            cost(vec![20, 20]),
            base + 520 * u128::from(NN_MAC_PS) + 40 * u128::from(NN_UNIT_PS)
        );
    }

    #[test]
    fn rules_and_learning_antecedents_make_a_run_dearer_in_that_order() {
        let with = |rules, learns| {
            let mut run = pd_run(3000);
            run.fuzzy = Some(FuzzyCost {
                rules,
                inputs: 3,
                learns_antecedents: learns,
            });
            run.picoseconds()
        };
        let plain = pd_run(3000).picoseconds();
        assert!(plain < with(27, false));
        assert!(with(27, false) < with(125, false));
        assert!(with(27, false) < with(27, true));
        assert!(with(125, false) < with(125, true));
    }

    /// A grid of runs of mixed durations, rule counts, learning and
    /// feedforwards, with many equal costs, in plan order.
    fn mixed_grid() -> Vec<(String, u128)> {
        let mut runs = Vec::new();
        for (d, &seconds) in [10u64, 60, 120, 600].iter().enumerate() {
            for (l, &labels) in [0u64, 3, 5, 7].iter().enumerate() {
                for learns in [false, true] {
                    for (f, feedforward) in [
                        FeedforwardCost::Model,
                        FeedforwardCost::Nn { hidden: vec![20] },
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        for seed in 0..2 {
                            let run = RunCost {
                                steps: seconds * 50,
                                feedforward: feedforward.clone(),
                                pd: true,
                                fuzzy: (labels > 0).then_some(FuzzyCost {
                                    rules: labels.pow(3),
                                    inputs: 3,
                                    learns_antecedents: learns,
                                }),
                                recorded_rows: 0,
                            };
                            // Ids in a scrambled order relative to the plan.
                            let key = (d * 1000 + l * 100 + f * 10 + seed) as u64;
                            let id = format!("{:016x}", key.wrapping_mul(0x9e37_79b9_7f4a_7c15));
                            runs.push((format!("{id}{}", u8::from(learns)), run.picoseconds()));
                        }
                    }
                }
            }
        }
        runs
    }

    fn split(runs: &[(String, u128)], count: u32) -> ShardAssignment {
        ShardAssignment::new(runs.iter().map(|(id, c)| (id.as_str(), *c)), n(count))
    }

    #[test]
    fn shards_are_disjoint_and_cover_every_run() {
        let runs = mixed_grid();
        assert!(runs.len() >= 100, "{}", runs.len());
        for count in [1, 2, 3, 7, 50, 200, 300] {
            let a = split(&runs, count);
            let mut seen = vec![0u32; runs.len()];
            for k in 1..=count {
                let shard = ShardSpec::new(k, count).unwrap();
                for i in a.members(shard) {
                    seen[i] += 1;
                    assert_eq!(a.shard_of(i), shard);
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "N = {count}: {seen:?}");
            // Loads are the sums of the members' costs.
            for k in 1..=count {
                let shard = ShardSpec::new(k, count).unwrap();
                let sum: u128 = a.members(shard).iter().map(|&i| runs[i].1).sum();
                assert_eq!(a.loads()[k as usize - 1], sum);
            }
            // A shard of another N has no members.
            assert!(a.members(ShardSpec::new(1, count + 1).unwrap()).is_empty());
        }
    }

    #[test]
    fn split_is_deterministic_and_does_not_depend_on_input_order() {
        let runs = mixed_grid();
        let a = split(&runs, 7);
        assert_eq!(a, split(&runs, 7));
        // Reversing the plan order moves no run to another shard: the order
        // is fixed by (cost, id) alone, and ids are distinct.
        let reversed: Vec<_> = runs.iter().rev().cloned().collect();
        let b = split(&reversed, 7);
        for i in 0..runs.len() {
            assert_eq!(a.shard_of(i), b.shard_of(runs.len() - 1 - i));
        }
    }

    #[test]
    fn slowest_shard_is_within_ten_percent_of_the_mean_on_a_mixed_grid() {
        let runs = mixed_grid();
        let costs: Vec<u128> = runs.iter().map(|r| r.1).collect();
        let (min, max) = (costs.iter().min().unwrap(), costs.iter().max().unwrap());
        assert!(
            max / min > 100,
            "the grid should mix costs over two orders of magnitude"
        );
        for count in [3, 7] {
            let a = split(&runs, count);
            println!(
                "mixed grid, {} runs, N = {count}: slowest / mean = {:.5}",
                runs.len(),
                a.imbalance()
            );
            assert!(a.imbalance() <= 1.10, "N = {count}: {:.4}", a.imbalance());
            // Against a count-only split (round robin in plan order), which
            // the cost model is there to beat.
            let mut naive = vec![0u128; count as usize];
            for (i, c) in costs.iter().enumerate() {
                naive[i % count as usize] += c;
            }
            let naive_ratio = *naive.iter().max().unwrap() as f64 * f64::from(count)
                / naive.iter().sum::<u128>() as f64;
            assert!(
                a.imbalance() < naive_ratio,
                "N = {count}: {} vs {naive_ratio}",
                a.imbalance()
            );
        }
    }

    /// 120 runs drawn from a seeded generator: durations 5–600 s, the fuzzy
    /// term off or with 2–8 labels on 1 to `max_inputs` inputs, antecedents
    /// learning in a quarter of them when `learning`.
    fn random_grid(seed: u64, max_inputs: u32, learning: bool) -> Vec<(String, u128)> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..120)
            .map(|i| {
                let labels = match rng.next_u32() % 8 {
                    0 => 0,
                    l => u64::from(l) + 1,
                };
                let inputs = rng.next_u32() % max_inputs + 1;
                let run = RunCost {
                    steps: (5 + u64::from(rng.next_u32() % 596)) * 50,
                    feedforward: FeedforwardCost::Model,
                    pd: true,
                    fuzzy: (labels > 0).then_some(FuzzyCost {
                        rules: labels.pow(inputs),
                        inputs,
                        learns_antecedents: learning && rng.next_u32() % 4 == 0,
                    }),
                    recorded_rows: 0,
                };
                (format!("{:016x}", rng.next_u64() ^ i), run.picoseconds())
            })
            .collect()
    }

    #[test]
    fn slowest_shard_is_within_ten_percent_of_the_mean_on_random_grids() {
        // 3 inputs, up to 512 fixed-antecedent rules: costs spread over a
        // factor ~600, about 17 runs per shard at N = 7.
        for count in [3, 7] {
            let mut worst = 0f64;
            for seed in 1..=50 {
                let runs = random_grid(seed, 3, false);
                let a = split(&runs, count);
                assert!(
                    a.imbalance() <= 1.10,
                    "seed {seed}, N = {count}: {:.4}",
                    a.imbalance()
                );
                worst = worst.max(a.imbalance());
            }
            println!("50 random grids of 120 runs, N = {count}: worst slowest / mean = {worst:.5}");
        }
    }

    #[test]
    fn slowest_shard_exceeds_the_mean_by_at_most_one_run_whatever_the_costs() {
        // Up to 4 inputs: 8⁴ = 4096 rules, so one run may outweigh a whole
        // shard and no split can be within 10 %; LPT's bound still holds:
        // max − mean ≤ the cost of the last run placed on the busiest shard,
        // itself ≤ the largest cost.
        for seed in 1..=20 {
            let runs = random_grid(seed, 4, true);
            let largest = runs.iter().map(|r| r.1).max().unwrap();
            for count in [2, 3, 7, 16] {
                let a = split(&runs, count);
                let total: u128 = a.loads().iter().sum();
                let max = *a.loads().iter().max().unwrap();
                assert!(
                    max * u128::from(count) <= total + u128::from(count) * largest,
                    "seed {seed}, N = {count}"
                );
                // And the busiest shard is never worse than the largest run or the mean, whichever is larger, plus one run.
                assert!(max <= (total / u128::from(count)).max(largest) + largest);
            }
        }
    }

    #[test]
    fn lpt_on_a_hand_worked_example() {
        // Costs 7, 5, 4, 3, 3, 2 on 2 shards. Sorted: 7(a) 5(b) 4(c) 3(d) 3(e) 2(f).
        // Loads (shard 1, shard 2): a 7 → 1 (tie at 0: lowest) (7, 0); b 5 → 2
        // (7, 5); c 4 → 2 (7, 9); d 3 → 1 (10, 9); e 3 → 2 (10, 12); f 2 → 1 (12, 12).
        let runs = [
            ("c", 4u128),
            ("a", 7),
            ("f", 2),
            ("d", 3),
            ("b", 5),
            ("e", 3),
        ];
        let a = ShardAssignment::new(runs.iter().copied(), n(2));
        let shard = |i| a.shard_of(i).index();
        assert_eq!(
            [shard(1), shard(4), shard(0), shard(3), shard(5), shard(2)],
            [1, 2, 2, 1, 2, 1]
        );
        assert_eq!(a.loads(), &[12, 12]);
        assert_eq!(a.imbalance(), 1.0);
    }

    #[test]
    fn equal_costs_are_ordered_by_run_id_then_dealt_round_robin() {
        let runs = [("d", 1u128), ("b", 1), ("a", 1), ("c", 1)];
        let a = ShardAssignment::new(runs.iter().copied(), n(3));
        // Order a, b, c, d → shards 1, 2, 3, then d to the least loaded,
        // the lowest index among equal loads: 1.
        let by_id: Vec<u32> = [2usize, 1, 3, 0]
            .iter()
            .map(|&i| a.shard_of(i).index())
            .collect();
        assert_eq!(by_id, [1, 2, 3, 1]);
    }

    #[test]
    fn more_shards_than_runs_leaves_some_empty_and_still_covers() {
        let runs = [("x", 5u128), ("y", 3)];
        let a = ShardAssignment::new(runs.iter().copied(), n(4));
        assert_eq!(a.loads(), &[5, 3, 0, 0]);
        assert!(a.members(ShardSpec::new(4, 4).unwrap()).is_empty());
        assert_eq!(a.imbalance(), 5.0 * 4.0 / 8.0);
        let empty = ShardAssignment::new(std::iter::empty(), n(3));
        assert!(empty.is_empty());
        assert_eq!(empty.imbalance(), 1.0);
    }
}
