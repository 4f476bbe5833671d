//! Lane-batched simulation: runs of one [`LaneShape`] advance together, one
//! run per SIMD lane (structure of arrays), with results bit-identical to
//! [`crate::sim::simulate`] run by run.
//!
//! # One engine
//!
//! Every law of a step is written once, generic over the number type
//! [`Real`](crate::math::real::Real): the tracking error and its rate
//! (`sim::run`), the divergence check, the model feedforward
//! (`control::master::Nominal`), PD (`control::pd::pd_law`), the fuzzy term
//! with fixed antecedents (`control::fuzzy::FixedFuzzy`), the torque clamp
//! (`control::clamp_law`), both plants and the Euler step
//! (`robot::euler_step`), and the metric sums (`metrics::MetricSums`). The
//! scalar loop ([`crate::sim::simulate`]) calls them at `f64`; the kernel
//! here calls them at [`Lanes<L>`](crate::math::real::Lanes), one run per
//! lane. (The NN feedforward is one network call per reference stream, the
//! same call on both paths; learned antecedents and trajectories are the
//! scalar path's alone.)
//!
//! Why a number trait rather than laws written over a lane width with the
//! scalar loop as width 1: the scalar loop keeps what only it does (a
//! trajectory row per step with each term's torque, learned antecedents,
//! the `Compensator` terms of `control::stack`) in plain `f64` code, and a
//! law reads the same at both widths: `kp[j] * e[j] + kd[j] * de[j]` is one
//! multiply-add per lane or one per run. Lane operations are
//! `#[inline(always)]` loops over `[f64; L]`, so a law inlined into the
//! kernel compiles to the vector code the hand-written lane loops gave
//! (measured: `cargo bench --bench lanes` and `scripts/bench_runner.sh`,
//! in the commit that introduced it).
//!
//! # Why the bits are the same
//!
//! Each lane performs the scalar loop's IEEE operations in the scalar
//! order, since both run the same law (no FMA: Rust never contracts, also
//! under `target_feature`), and the elementary functions are the portable
//! ones of [`crate::math`], which give the same bits per lane as per scalar
//! call. Where the scalar code branches on a per-run value the law selects
//! per lane ([`Real::select`](crate::math::real::Real::select)). Lanes never
//! mix, so a run's bits do not depend on its batch, its lane, the batch's
//! other runs, their durations or the thread that runs the batch. A lane
//! whose run ends (its N steps, or divergence) is masked: its outcome is
//! taken at that step and nothing it computes afterwards is read.
//!
//! # Dispatch
//!
//! [`simulate_batch`] runs the same kernel compiled for AVX-512F, AVX2 or
//! the baseline target, chosen at run time like the NN training
//! (`control::nn::mlp`). The lane loops are plain Rust over `[f64; LANES]`
//! arrays that the compiler turns into vector code (the `wide` crate picks
//! its instruction set at compile time and its `exp`/`sin_cos` use FMA
//! where the target has it, so neither dispatch nor bit-identity would
//! hold with it). With [`LANES`] = 32 each lane operation is four
//! independent AVX-512 operations (eight with AVX2): the step's long
//! dependency chains (the exp and sin polynomials) overlap. Measured on the
//! benchmark grid (1,000 × 27 rules, whole process, user CPU time, 3 runs
//! each): 16 lanes 0.22–0.25 s, 32 lanes 0.18–0.21 s (the scalar path
//! 0.68–0.72 s); see the README's performance table. A batch of at most 16
//! or at most 8 runs (a shape's last, or a shape of few runs) takes a
//! 16- or 8-lane kernel instead, since padding lanes cost as much as used
//! ones: a grid of four shapes of 4–8 runs each, 0.73 of the wall time of
//! 32 lanes for all (15 pairs, `--jobs 1`).
//!
//! # What runs in lanes
//!
//! Shapes with feedforward none, model or NN (each lane its own network or a
//! shared one; a shared network is evaluated once per step per reference
//! stream), PD on or off, the fuzzy term off or with fixed antecedents
//! (torque or acceleration output, any inputs and labels), either plant,
//! a torque limit or none, every reference. Learned antecedents
//! ([`LaneShape::of`] is `None`) and recorded trajectories stay on the
//! scalar path.

// Lane loops index several per-lane arrays by the lane number (`for i in
// 0..L`): the form that mirrors the scalar code line by line and that the
// compiler vectorises; zipped iterators over three or four arrays would hide
// which lane an operation reads.
#![allow(clippy::needless_range_loop)]

mod kernel;
mod plan;
mod reference;
mod shape;

use std::sync::Arc;

pub use plan::{WorkItem, work_items};
pub use shape::LaneShape;

/// The elementary functions a batch runs with ([`Portable`]: the scalar bits in every lane).
pub use crate::math::real::{Math, Portable};

use crate::config::{FeedforwardKind, ValidRunConfig};
use crate::control::InverseModel;
use crate::sim::{RunOutcome, SimError, simulate};
use kernel::{Kernel, LaneInput};

/// Runs per lane batch: four AVX-512 vectors of f64.
pub const LANES: usize = 32;

/// Kernel width for a batch of at most 16 runs (two AVX-512 vectors).
const HALF_LANES: usize = LANES / 2;

/// Kernel width for a batch of at most 8 runs (one AVX-512 vector).
const NARROW_LANES: usize = LANES / 4;

/// Instruction set of a kernel call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512F.
    Avx512,
    /// AVX2.
    Avx2,
    /// The build's baseline target.
    Portable,
}

impl Isa {
    /// The best this CPU runs.
    pub fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Self::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return Self::Avx2;
            }
        }
        Self::Portable
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Self::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// One run of a batch.
#[derive(Clone)]
pub struct LaneRun<'a> {
    /// Its validated configuration.
    pub config: &'a ValidRunConfig,
    /// The trained network, for `feedforward: nn`.
    pub network: Option<Arc<dyn InverseModel>>,
}

/// Simulate runs in lane batches of [`LANES`], with the portable functions
/// and the best instruction set of this CPU. The outcome of each run is
/// what `simulate` gives for it: runs of the first lane-able run's shape go
/// through lanes; any other run (another shape, learned antecedents, a
/// missing network) is simulated alone by `simulate`, which gives it the
/// same bits or the same error.
pub fn simulate_batch(runs: &[LaneRun<'_>]) -> Vec<Result<RunOutcome, SimError>> {
    simulate_batch_with::<Portable>(runs, Isa::best())
}

/// [`simulate_batch`] with a chosen math and instruction set (tests and
/// benchmarks; an `isa` this CPU lacks falls back to the baseline).
pub fn simulate_batch_with<M: Math>(
    runs: &[LaneRun<'_>],
    isa: Isa,
) -> Vec<Result<RunOutcome, SimError>> {
    let mut results: Vec<Option<Result<RunOutcome, SimError>>> = vec![None; runs.len()];
    let mut lanes: Vec<usize> = Vec::with_capacity(runs.len());
    let mut shape: Option<LaneShape> = None;
    for (i, run) in runs.iter().enumerate() {
        let missing_network =
            run.config.controller.feedforward == FeedforwardKind::Nn && run.network.is_none();
        let own = if missing_network {
            None
        } else {
            LaneShape::of(run.config)
        };
        match (own, &shape) {
            (Some(s), None) => {
                shape = Some(s);
                lanes.push(i);
            }
            (Some(s), Some(first)) if s == *first => lanes.push(i),
            _ => results[i] = Some(simulate(run.config, run.network.clone(), &mut ())),
        }
    }
    if let Some(shape) = shape {
        for chunk in lanes.chunks(LANES) {
            let inputs: Vec<LaneInput<'_>> = chunk
                .iter()
                .map(|&i| LaneInput {
                    config: runs[i].config,
                    network: runs[i].network.clone(),
                })
                .collect();
            // A short batch (a shape's last, or a shape of few runs) takes
            // the narrowest kernel that holds it: padding lanes cost as much
            // as used ones. The width does not change a lane's bits.
            let outcomes = match inputs.len() {
                n if n <= NARROW_LANES => {
                    run_dispatched::<M, NARROW_LANES>(Kernel::new(&shape, &inputs), isa)
                }
                n if n <= HALF_LANES => {
                    run_dispatched::<M, HALF_LANES>(Kernel::new(&shape, &inputs), isa)
                }
                _ => run_dispatched::<M, LANES>(Kernel::new(&shape, &inputs), isa),
            };
            for (&i, outcome) in chunk.iter().zip(outcomes) {
                results[i] = Some(Ok(outcome));
            }
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every run has a result"))
        .collect()
}

fn run_dispatched<M: Math, const L: usize>(kernel: Kernel<L>, isa: Isa) -> Vec<RunOutcome> {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn avx512<M: Math, const L: usize>(kernel: Kernel<L>) -> Vec<RunOutcome> {
        kernel.run::<M>()
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn avx2<M: Math, const L: usize>(kernel: Kernel<L>) -> Vec<RunOutcome> {
        kernel.run::<M>()
    }
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX-512F (checked by `available`).
        Isa::Avx512 if isa.available() => unsafe { avx512::<M, L>(kernel) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX2 (checked by `available`).
        Isa::Avx2 if isa.available() => unsafe { avx2::<M, L>(kernel) },
        _ => kernel.run::<M>(),
    }
}

#[cfg(test)]
mod tests;
