//! Adaptive fuzzy compensator (Figs. 5–7, paper §III–IV, docs/model.md §10):
//! simplified fuzzy reasoning — Gaussian memberships (Eq. 11), product firing
//! (Eq. 10), weighted mean of singleton consequents (Eq. 12) — whose
//! consequents, and optionally centres and widths, learn online by gradient
//! descent on J = ½ Σ e_k² (Eq. 13).
//!
//! # Rules
//!
//! Rule i is one tuple of labels (a_1, …, a_n), a_j ∈ 0 … ℓ−1, enumerated in
//! mixed radix with the first input as the most significant digit:
//! i = ((a_1 ℓ + a_2) ℓ + …) ℓ + a_n. So with inputs [e_x, e_y] and ℓ = 2 the
//! rules are (0,0), (0,1), (1,0), (1,1).
//!
//! # Two evaluation paths
//!
//! While centres and widths are fixed (η_c = η_wd = 0, the default), every rule
//! that uses label a of input j sees the same membership μ_j(a). So only the
//! n·ℓ values μ_j(a) are formed per step, with two exponentials per input, by
//! an exact recurrence on the evenly spaced grid. Then
//! S = Π_j Σ_a μ_j(a), and one pass over the rules forms h_i (an outer
//! product of the per-input vectors), the weighted mean and the consequent
//! update together.
//! When antecedents learn they become per-rule parameters c_ij, w_dij and
//! differ from rule to rule. Then h_i = Π_j μ_ij is evaluated per rule as a
//! single exp(ln 0.5 Σ_j (x_j − c_ij)² w_dij²) (Eqs. 10–11 combined), r
//! exponentials per step. Either way a step costs O(r·n) and allocates nothing.
//!
//! # Order of operations (docs/model.md §10, §11 step 3)
//!
//! `torque` clips the inputs, forms the output from the current parameters,
//! then takes one gradient step on every learned parameter. All of these steps
//! use the parameters and memberships from before the update (simultaneous
//! update). When S is not a positive finite number, which only learned
//! antecedents can cause, the output is zero and nothing is learned on that
//! step. docs/model.md §10 does not cover this case.

use nalgebra::{Vector2, Vector3};

use super::term::{BuiltTerm, TermInputs, TermKind};
use super::{Compensator, MasterModel, StepContext, Torque};
#[cfg(test)]
use crate::config::FuzzyOutput;
use crate::config::{FuzzyConfig, FuzzyInput};
use crate::math;
use crate::math::real::Portable;

mod cost;
mod grid;

#[cfg(test)]
pub(crate) use cost::fuzzy_step_cost;
pub(crate) use grid::FixedFuzzy;
use grid::outer_product;

/// ln 0.5, the constant of Eq. 11 (a membership is 0.5 at one "width" away).
const LN_HALF: f64 = -std::f64::consts::LN_2;

/// Smallest width w_d kept by the width update (docs/model.md §10).
pub(crate) const MIN_WIDTH: f64 = 1e-6;

/// Inputs are distinct names out of eight, so n ≤ 8 and per-step input
/// vectors live on the stack.
pub(crate) const MAX_INPUTS: usize = FuzzyInput::NAMES.len();

/// τ_FZ in the stack: `controller.fuzzy` (docs/model.md §10).
pub(crate) const TERM: TermKind = TermKind {
    columns: ["tau_fz_r", "tau_fz_l"],
    build: |inputs: &TermInputs<'_>| -> BuiltTerm {
        let config = inputs.config;
        Ok(config
            .controller
            .fuzzy
            .as_ref()
            .map(|fz| Box::new(FuzzyCompensator::new(fz, inputs.master, config.sim.dt)) as _))
    },
    step_cost: cost::step_cost,
};

/// Centres and widths as per-rule parameters (used only when they learn).
#[derive(Debug, Clone)]
struct RuleAntecedents {
    /// c_ij, r×n row-major [input units].
    centers: Vec<f64>,
    /// w_dij, r×n row-major [1/input units].
    widths: Vec<f64>,
}

/// Simplified fuzzy reasoning with online-learned consequents (docs/model.md §10).
///
/// Built once per run by `FuzzyCompensator::new`; [`Compensator::torque`]
/// forms τ_FZ(k) from e(k), ė(k) and then learns from e(k) (docs/model.md §11 step 3).
/// The fixed-antecedent path is [`FixedFuzzy`] at `f64`, the code the lane
/// kernel runs at its lane width; learned antecedents add per-rule centres
/// and widths here. (`pub` only so that `internals` can re-export it.)
#[derive(Debug, Clone)]
pub struct FuzzyCompensator {
    /// The term's numbers, consequents and grid memberships.
    core: FixedFuzzy<f64>,
    /// η_c, η_wd.
    eta_center: f64,
    eta_width: f64,
    /// Initial centres per (input, label), n×ℓ row-major (docs/model.md §10).
    grid_centers: Vec<f64>,
    /// Initial widths per (input, label), n×ℓ row-major (docs/model.md §10).
    grid_widths: Vec<f64>,
    /// Per-rule antecedents, present when η_c > 0 or η_wd > 0.
    antecedents: Option<RuleAntecedents>,
    /// h_i of the last step, r.
    firing: Vec<f64>,
}

impl FuzzyCompensator {
    /// Build from the `controller.fuzzy` section, the nominal master model
    /// (ρ = m̂/Î, R̂ and T_I) and Δt [s], all of a validated run
    /// configuration: its ranges (n ≥ 1 distinct inputs, ℓ ≥ 1, r ≤
    /// `MAX_RULES`, E_j > 0, η's ≥ 0, finite ρ > 0, Δt > 0) are relied on,
    /// not checked again. All buffers are sized here;
    /// [`Compensator::torque`] allocates nothing.
    pub(crate) fn new(config: &FuzzyConfig, master: &MasterModel, dt: f64) -> Self {
        Self::build(config, master, dt, false)
    }

    /// As [`FuzzyCompensator::new`]; `per_rule` forces per-rule antecedents
    /// even when they do not learn (tests compare the two paths).
    fn build(config: &FuzzyConfig, master: &MasterModel, dt: f64, per_rule: bool) -> Self {
        let core = FixedFuzzy::<f64>::new(&[(config, master, dt)]);
        let (n, labels) = (core.n, core.labels);
        let rules = core.rules();
        // Centres evenly spaced on [−E_j, E_j], widths (ℓ−1)/E_j so that
        // neighbours cross at 0.5; one label: centre 0, width 1/E_j (docs/model.md §10).
        let mut grid_centers = Vec::with_capacity(n * labels);
        let mut grid_widths = Vec::with_capacity(n * labels);
        for &e in &core.range[..n] {
            for a in 0..labels {
                if labels == 1 {
                    grid_centers.push(0.0);
                    grid_widths.push(1.0 / e);
                } else {
                    let spacing = 2.0 * e / (labels - 1) as f64;
                    grid_centers.push(-e + spacing * a as f64);
                    grid_widths.push((labels - 1) as f64 / e);
                }
            }
        }

        let mut this = Self {
            core,
            eta_center: config.eta_center,
            eta_width: config.eta_width,
            grid_centers,
            grid_widths,
            antecedents: None,
            firing: vec![0.0; rules],
        };
        if per_rule || config.eta_center > 0.0 || config.eta_width > 0.0 {
            let mut centers = vec![0.0; rules * n];
            let mut widths = vec![0.0; rules * n];
            for i in 0..rules {
                for j in 0..n {
                    let a = this.label_of(i, j);
                    centers[i * n + j] = this.grid_centers[j * labels + a];
                    widths[i * n + j] = this.grid_widths[j * labels + a];
                }
            }
            this.antecedents = Some(RuleAntecedents { centers, widths });
        }
        this
    }

    /// r = ℓⁿ.
    #[cfg(test)]
    pub(crate) fn rule_count(&self) -> usize {
        self.firing.len()
    }

    /// The label a_j of input j in rule i (the mixed-radix digit, see the module docs).
    pub(crate) fn label_of(&self, rule: usize, input: usize) -> usize {
        let below = self.core.labels.pow((self.core.n - 1 - input) as u32);
        (rule / below) % self.core.labels
    }

    /// c_ij, the centre of input j in rule i [input units].
    #[cfg(test)]
    pub(crate) fn center(&self, rule: usize, input: usize) -> f64 {
        match &self.antecedents {
            Some(ant) => ant.centers[rule * self.core.n + input],
            None => self.grid_centers[input * self.core.labels + self.label_of(rule, input)],
        }
    }

    /// w_dij, the width (reciprocal deviation) of input j in rule i [1/input units].
    #[cfg(test)]
    pub(crate) fn width(&self, rule: usize, input: usize) -> f64 {
        match &self.antecedents {
            Some(ant) => ant.widths[rule * self.core.n + input],
            None => self.grid_widths[input * self.core.labels + self.label_of(rule, input)],
        }
    }

    /// μ_ij(x_j) with rule i's current centre and width (Eq. 11).
    #[cfg(test)]
    pub(crate) fn membership(&self, rule: usize, input: usize, x: f64) -> f64 {
        let d = x - self.center(rule, input);
        let w = self.width(rule, input);
        math::exp(LN_HALF * d * d * w * w)
    }

    /// Firing strengths h_i of the last step (Eq. 10).
    #[cfg(test)]
    pub(crate) fn firing(&self) -> &[f64] {
        &self.firing
    }

    /// The input vector x(k), each component clipped to [−E_j, E_j] (docs/model.md §10).
    #[inline]
    fn inputs(&self, step: &StepContext<'_>, sin: f64, cos: f64) -> [f64; MAX_INPUTS] {
        self.core
            .inputs(&v3(&step.error), &v3(&step.error_rate), sin, cos)
    }

    /// Fill `firing` for the clipped inputs and return (u, S) (Eqs. 10–12).
    /// u is zero when S is not a positive finite number (every rule silent,
    /// which only learned antecedents can cause).
    #[inline]
    fn evaluate(&mut self, x: &[f64; MAX_INPUTS]) -> (Vector2<f64>, f64) {
        let n = self.core.n;
        match &self.antecedents {
            None => {
                self.core.memberships_for::<Portable>(x);
                let l = self.core.labels;
                outer_product(&self.core.memberships, l, n, &mut self.firing);
            }
            Some(ant) => {
                // h_i = Π_j exp(ln 0.5 d_ij² w_dij²) = exp(ln 0.5 Σ_j d_ij² w_dij²).
                for ((h, c), w) in self
                    .firing
                    .iter_mut()
                    .zip(ant.centers.chunks_exact(n))
                    .zip(ant.widths.chunks_exact(n))
                {
                    let mut s = 0.0;
                    for j in 0..n {
                        let d = x[j] - c[j];
                        s += d * d * w[j] * w[j];
                    }
                    *h = math::exp(LN_HALF * s);
                }
            }
        }
        let (s, u0, u1) = weighted_sums(&self.firing, &self.core.consequents);
        if s > 0.0 && s.is_finite() {
            (Vector2::new(u0 / s, u1 / s), s)
        } else {
            (Vector2::zeros(), s)
        }
    }

    /// μ_j(a) per (input, label) from the fixed grid (Eq. 11), into the
    /// core's memberships; returns S ([`FixedFuzzy::memberships_for`]).
    #[cfg(test)]
    fn label_memberships_for(&mut self, x: &[f64; MAX_INPUTS]) -> f64 {
        self.core.memberships_for::<Portable>(x)
    }

    /// g_l = Σ_k e_k (G_u)_kl with G of Eq. 23 (measured θ) and G_u = G T_I
    /// for acceleration output (docs/model.md §10).
    #[inline]
    fn error_signal(&self, step: &StepContext<'_>, sin: f64, cos: f64) -> Vector2<f64> {
        Vector2::from(self.core.error_signal(&v3(&step.error), sin, cos))
    }

    /// One gradient step on every learned parameter (Eqs. 20/27, 39, 48 with
    /// the chain rule of docs/model.md §10), all from the values before the step.
    #[inline]
    fn learn(&mut self, x: &[f64; MAX_INPUTS], u: &Vector2<f64>, s: f64, g: &Vector2<f64>) {
        if !(s > 0.0 && s.is_finite()) {
            return;
        }
        let inv_s = 1.0 / s;
        // w_il ← w_il + η g_l h_i / S (Eqs. 20, 27).
        let k0 = self.core.eta * g[0] * inv_s;
        let k1 = self.core.eta * g[1] * inv_s;
        let n = self.core.n;
        match &mut self.antecedents {
            None => {
                if self.core.eta == 0.0 {
                    return;
                }
                for (h, w) in self
                    .firing
                    .iter()
                    .zip(self.core.consequents.chunks_exact_mut(2))
                {
                    w[0] += k0 * h;
                    w[1] += k1 * h;
                }
            }
            Some(ant) => {
                let (eta_c, eta_wd) = (self.eta_center, self.eta_width);
                for (((&h, w), c), wd) in self
                    .firing
                    .iter()
                    .zip(self.core.consequents.chunks_exact_mut(2))
                    .zip(ant.centers.chunks_exact_mut(n))
                    .zip(ant.widths.chunks_exact_mut(n))
                {
                    // δ_i = Σ_l g_l (w_il − u_l)/S = Σ_l g_l ∂u_l/∂h_i (Eq. 34,
                    // summed over outputs), with w before its update.
                    let delta = (g[0] * (w[0] - u[0]) + g[1] * (w[1] - u[1])) * inv_s;
                    // P_ij μ_ij = h_i (Eq. 35 times μ_ij), so the centre step
                    // η_c δ_i P_ij (−2 ln 0.5 (x_j − c_ij) w_dij² μ_ij) (Eqs. 36, 39)
                    // and the width step η_wd δ_i P_ij (2 ln 0.5 (x_j − c_ij)² w_dij μ_ij)
                    // (Eqs. 45, 48) share the factor δ_i h_i.
                    let dh = delta * h;
                    if dh != 0.0 {
                        for j in 0..n {
                            let d = x[j] - c[j];
                            let old_w = wd[j];
                            c[j] += eta_c * dh * (-2.0 * LN_HALF * d * old_w * old_w);
                            wd[j] = (old_w + eta_wd * dh * (2.0 * LN_HALF * d * d * old_w))
                                .max(MIN_WIDTH);
                        }
                    }
                    w[0] += k0 * h;
                    w[1] += k1 * h;
                }
            }
        }
    }
}

/// The components of a 3-vector.
#[inline(always)]
fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

/// Lanes of [`weighted_sums`]: independent accumulators hide the latency of
/// floating-point addition (one serial chain would cost ~4 cycles per rule).
const LANES: usize = 4;

/// (S, Σ h_i w_i1, Σ h_i w_i2) of Eq. 12, summed in [`LANES`] interleaved lanes.
#[inline]
fn weighted_sums(firing: &[f64], consequents: &[f64]) -> (f64, f64, f64) {
    let mut s = [0.0; LANES];
    let mut u0 = [0.0; LANES];
    let mut u1 = [0.0; LANES];
    let h_chunks = firing.chunks_exact(LANES);
    let w_chunks = consequents.chunks_exact(2 * LANES);
    let (h_rest, w_rest) = (h_chunks.remainder(), w_chunks.remainder());
    for (h, w) in h_chunks.zip(w_chunks) {
        for k in 0..LANES {
            s[k] += h[k];
            u0[k] += h[k] * w[2 * k];
            u1[k] += h[k] * w[2 * k + 1];
        }
    }
    for (k, (h, w)) in h_rest.iter().zip(w_rest.chunks_exact(2)).enumerate() {
        s[k] += h;
        u0[k] += h * w[0];
        u1[k] += h * w[1];
    }
    let total = |a: [f64; LANES]| (a[0] + a[1]) + (a[2] + a[3]);
    (total(s), total(u0), total(u1))
}

impl Compensator for FuzzyCompensator {
    /// τ_FZ(k) = u (torque output) or T_I u (acceleration output, Fig. 7),
    /// then one learning step from e(k) (docs/model.md §10, §11 step 3).
    #[inline]
    fn torque(&mut self, step: &StepContext<'_>) -> Torque {
        let (sin, cos) = math::sin_cos(step.q[2]);
        let x = self.inputs(step, sin, cos);
        // g depends on e(k) and θ(k) only, so it can be formed first; every
        // update still uses the parameters from before the step.
        let g = self.error_signal(step, sin, cos);
        let u = if self.antecedents.is_none() {
            Vector2::from(
                self.core
                    .step::<Portable>(&x, [g[0], g[1]], Some(&mut self.firing)),
            )
        } else {
            let (u, s) = self.evaluate(&x);
            self.learn(&x, &u, s, &g);
            u
        };
        Torque::from(self.core.output_torque([u[0], u[1]]))
    }
}

#[cfg(test)]
mod tests;
