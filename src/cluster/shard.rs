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

/// Per-step and per-run costs of the expected-cost model outside the
/// controller's terms, in picoseconds on one core of the reference machine
/// (release build). Each term's own cost per step is the term's
/// (`control::TERMS`, `step_cost`), measured the same way. Where these come
/// from:
///
/// - `scripts/shard_costs.sh`: the runner's own per-run timings (`sim_ms`),
///   scaled so that model feedforward + PD is the 125.6 ns per step of
///   `cargo bench --bench fuzzy_step`; medians of three runs on a loaded
///   machine, good to about ±20 %. The bare loop with PD and no feedforward
///   is 119 ns, without PD but with the model feedforward 121.7 ns: bare loop
///   115 ns.
/// - `scripts/bench_runner.sh` (docs/performance.md): 998–1,181 runs/s at
///   `--jobs 1` with 8.8–9.6 % of the wall time outside the simulation, i.e.
///   about 80 µs per run of overhead (planning share, record, rename); 6 M
///   recorded rows in 5.8 s at `--jobs 2`, i.e. about 1.8 µs per recorded row
///   beyond the simulation.
pub(crate) mod per_step {
    /// Fixed cost of one run outside its steps (record, rename, bookkeeping).
    pub const RUN_PS: u64 = 80_000_000;
    /// The bare loop: plant, reference, errors, metrics, divergence check.
    pub const BASE_PS: u64 = 115_000;
    /// One recorded trajectory row (conversion, Parquet encoding, write).
    pub const RECORDED_ROW_PS: u64 = 1_800_000;
}

/// What the expected cost of one run depends on: plain numbers, so that the
/// model does not depend on how configurations are represented.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunCost {
    /// Simulation steps N = round(duration/Δt). A run that diverges stops
    /// early; that cannot be known before it runs, so the model takes N.
    pub steps: u64,
    /// The controller's terms per step [ps]: the sum of each term's own
    /// cost (`control::TERMS`).
    pub terms_step_ps: u64,
    /// Trajectory rows stored (⌈N / every⌉ with `record.trajectories`, else 0).
    pub recorded_rows: u64,
}

impl RunCost {
    /// Expected cost of one simulation step, in picoseconds.
    pub fn step_picoseconds(&self) -> u128 {
        u128::from(per_step::BASE_PS) + u128::from(self.terms_step_ps)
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

    /// A run of `steps` steps whose terms cost 10.6 ns a step.
    fn pd_run(steps: u64) -> RunCost {
        RunCost {
            steps,
            terms_step_ps: 10_600,
            recorded_rows: 0,
        }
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

    /// A grid of runs of mixed durations, rule counts, learning and
    /// feedforwards, with many equal costs, in plan order.
    fn mixed_grid() -> Vec<(String, u128)> {
        let mut runs = Vec::new();
        for (d, &seconds) in [10u64, 60, 120, 600].iter().enumerate() {
            for (l, &labels) in [0u64, 3, 5, 7].iter().enumerate() {
                for learns in [false, true] {
                    // Model feedforward / NN [20] feedforward, PD, and the
                    // fuzzy term's cost at 3 inputs (control::fuzzy's model).
                    for (f, feedforward) in [6_600u64, 331_200].into_iter().enumerate() {
                        for seed in 0..2 {
                            let fuzzy = match (labels, learns) {
                                (0, _) => 0,
                                (3, false) => 134_100,
                                (3, true) => 328_900,
                                (5, false) => 251_800,
                                (5, true) => 1_291_000,
                                (_, false) => 403_500,
                                (_, true) => 3_427_400,
                            };
                            let run = RunCost {
                                steps: seconds * 50,
                                terms_step_ps: feedforward + 4_000 + fuzzy,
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
                let steps = (5 + u64::from(rng.next_u32() % 596)) * 50;
                let learns = learning && rng.next_u32() % 4 == 0;
                let fuzzy = if labels > 0 {
                    crate::control::fuzzy::fuzzy_step_cost(labels.pow(inputs), inputs, learns)
                } else {
                    0
                };
                // Model feedforward (6.6 ns) + PD (4 ns) + the fuzzy term.
                let run = RunCost {
                    steps,
                    terms_step_ps: 10_600 + fuzzy,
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
