//! Adaptive fuzzy compensator (Figs. 5–7, paper §III–IV, SPEC §10):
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
//! # Order of operations (SPEC §10, §11 step 3)
//!
//! `torque` clips the inputs, forms the output from the current parameters,
//! then takes one gradient step on every learned parameter. All of these steps
//! use the parameters and memberships from before the update (simultaneous
//! update). When S is not a positive finite number, which only learned
//! antecedents can cause, the output is zero and nothing is learned on that
//! step. SPEC §10 does not cover this case.

use nalgebra::{Matrix2, Vector2};

use super::{Compensator, MasterModel, StepContext, Torque};
use crate::config::{FuzzyConfig, FuzzyInput, FuzzyOutput};
use crate::math;

/// ln 0.5, the constant of Eq. 11 (a membership is 0.5 at one "width" away).
const LN_HALF: f64 = -std::f64::consts::LN_2;

/// Smallest width w_d kept by the width update (SPEC §10).
pub(crate) const MIN_WIDTH: f64 = 1e-6;

/// Inputs are distinct names out of eight, so n ≤ 8 and per-step input
/// vectors live on the stack.
const MAX_INPUTS: usize = FuzzyInput::NAMES.len();

/// Centres and widths as per-rule parameters (used only when they learn).
#[derive(Debug, Clone)]
struct RuleAntecedents {
    /// c_ij, r×n row-major [input units].
    centers: Vec<f64>,
    /// w_dij, r×n row-major [1/input units].
    widths: Vec<f64>,
}

/// Simplified fuzzy reasoning with online-learned consequents (SPEC §10).
///
/// Built once per run by `FuzzyCompensator::new`; [`Compensator::torque`]
/// forms τ_FZ(k) from e(k), ė(k) and then learns from e(k) (SPEC §11 step 3).
/// (`pub` only so that `bench_support` can re-export it.)
#[derive(Debug, Clone)]
pub struct FuzzyCompensator {
    /// Selected inputs, the first `n` entries are used.
    inputs: [FuzzyInput; MAX_INPUTS],
    /// n.
    n: usize,
    /// ℓ, labels per input.
    labels: usize,
    /// E_j, clipping range per input.
    range: [f64; MAX_INPUTS],
    output: FuzzyOutput,
    /// η, η_c, η_wd.
    eta: f64,
    eta_center: f64,
    eta_width: f64,
    /// Δt² of the output Jacobian (Eq. 23) [s²].
    dt2: f64,
    /// ρR̂ = m̂R̂/Î, third row of the output Jacobian (Eq. 23) [1/m].
    rho_half_tread: f64,
    /// T_I (Fig. 7), nominal.
    torque_transform: Matrix2<f64>,
    /// Initial centres per (input, label), n×ℓ row-major (SPEC §10).
    grid_centers: Vec<f64>,
    /// Initial widths per (input, label), n×ℓ row-major (SPEC §10).
    grid_widths: Vec<f64>,
    /// μ per (input, label) of the last step, n×ℓ (fixed-antecedent path).
    label_memberships: Vec<f64>,
    /// Firing strengths over the first n − 1 inputs, r/ℓ (fixed-antecedent path).
    partial_firing: Vec<f64>,
    /// Per-rule antecedents, present when η_c > 0 or η_wd > 0.
    antecedents: Option<RuleAntecedents>,
    /// h_i of the last step, r.
    firing: Vec<f64>,
    /// w_il, r×2 row-major [N m for torque output, m/s² and rad/s² for acceleration].
    consequents: Vec<f64>,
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
        let rho = master.mass / master.inertia;
        let n = config.inputs.len();
        let labels = config.labels;
        // Validation bounded the count by MAX_RULES, so this cannot overflow.
        let rules = labels.pow(n as u32);
        let mut inputs = [FuzzyInput::EX; MAX_INPUTS];
        inputs[..n].copy_from_slice(&config.inputs);
        let mut range = [0.0; MAX_INPUTS];
        range[..n].copy_from_slice(&config.ranges());

        // Centres evenly spaced on [−E_j, E_j], widths (ℓ−1)/E_j so that
        // neighbours cross at 0.5; one label: centre 0, width 1/E_j (SPEC §10).
        let mut grid_centers = Vec::with_capacity(n * labels);
        let mut grid_widths = Vec::with_capacity(n * labels);
        for &e in &range[..n] {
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
            inputs,
            n,
            labels,
            range,
            output: config.output,
            eta: config.eta,
            eta_center: config.eta_center,
            eta_width: config.eta_width,
            dt2: dt * dt,
            rho_half_tread: rho * master.half_tread,
            torque_transform: master.torque_transform,
            label_memberships: vec![0.0; n * labels],
            partial_firing: vec![0.0; rules / labels],
            grid_centers,
            grid_widths,
            antecedents: None,
            firing: vec![0.0; rules],
            consequents: vec![0.0; 2 * rules],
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
        let below = self.labels.pow((self.n - 1 - input) as u32);
        (rule / below) % self.labels
    }

    /// c_ij, the centre of input j in rule i [input units].
    #[cfg(test)]
    pub(crate) fn center(&self, rule: usize, input: usize) -> f64 {
        match &self.antecedents {
            Some(ant) => ant.centers[rule * self.n + input],
            None => self.grid_centers[input * self.labels + self.label_of(rule, input)],
        }
    }

    /// w_dij, the width (reciprocal deviation) of input j in rule i [1/input units].
    #[cfg(test)]
    pub(crate) fn width(&self, rule: usize, input: usize) -> f64 {
        match &self.antecedents {
            Some(ant) => ant.widths[rule * self.n + input],
            None => self.grid_widths[input * self.labels + self.label_of(rule, input)],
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

    /// The input vector x(k), each component clipped to [−E_j, E_j] (SPEC §10).
    #[inline]
    fn inputs(&self, step: &StepContext<'_>, sin: f64, cos: f64) -> [f64; MAX_INPUTS] {
        let e = &step.error;
        let de = &step.error_rate;
        let mut x = [0.0; MAX_INPUTS];
        let n = self.n;
        for ((slot, input), &e_max) in x.iter_mut().zip(&self.inputs[..n]).zip(&self.range[..n]) {
            let raw = match input {
                FuzzyInput::EX => e[0],
                FuzzyInput::EY => e[1],
                FuzzyInput::ETheta => e[2],
                // The error in the robot frame, θ measured (SPEC §10).
                FuzzyInput::ELong => cos * e[0] + sin * e[1],
                FuzzyInput::ELat => -sin * e[0] + cos * e[1],
                FuzzyInput::DeX => de[0],
                FuzzyInput::DeY => de[1],
                FuzzyInput::DeTheta => de[2],
            };
            *slot = raw.clamp(-e_max, e_max);
        }
        x
    }

    /// Fill `firing` for the clipped inputs and return (u, S) (Eqs. 10–12).
    /// u is zero when S is not a positive finite number (every rule silent,
    /// which only learned antecedents can cause).
    #[inline]
    fn evaluate(&mut self, x: &[f64; MAX_INPUTS]) -> (Vector2<f64>, f64) {
        let n = self.n;
        match &self.antecedents {
            None => {
                self.label_memberships_for(x);
                let l = self.labels;
                outer_product(&self.label_memberships, l, n, &mut self.firing);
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
        let (s, u0, u1) = weighted_sums(&self.firing, &self.consequents);
        if s > 0.0 && s.is_finite() {
            (Vector2::new(u0 / s, u1 / s), s)
        } else {
            (Vector2::zeros(), s)
        }
    }

    /// μ_j(a) per (input, label) from the fixed grid (Eq. 11), into
    /// `label_memberships`. Returns S = Σ_i h_i = Π_j Σ_a μ_j(a), which holds
    /// because the rules are every label tuple (Eq. 10).
    ///
    /// Two exponentials per input instead of ℓ: on the grid, spacing times
    /// width is exactly 2, so with z = w_d (x − c_0) the memberships are
    /// μ(a) = 0.5^((z − 2a)²). From the nearest label a*, with δ = z − 2a* ∈
    /// [−1, 1], the ratio of neighbours going up is 0.5^(4 − 4δ + 8m) and going
    /// down 0.5^(4 + 4δ + 8m) (m steps out), each ratio 1/256 of the one before
    /// (an exact scaling). Far labels underflow to 0 as exp would.
    #[inline]
    fn label_memberships_for(&mut self, x: &[f64; MAX_INPUTS]) -> f64 {
        let l = self.labels;
        let mut s = 1.0;
        let rows = self
            .label_memberships
            .chunks_exact_mut(l)
            .zip(self.grid_centers.chunks_exact(l))
            .zip(self.grid_widths.chunks_exact(l));
        for (((mu, centers), widths), &xj) in rows.zip(&x[..self.n]) {
            if l == 1 {
                let d = xj - centers[0];
                let w = widths[0];
                mu[0] = math::exp(LN_HALF * d * d * w * w);
                s *= mu[0];
                continue;
            }
            let z = widths[0] * (xj - centers[0]);
            // x is clipped, so z ∈ [0, 2(ℓ − 1)]; the clamp guards rounding.
            // (`as` truncates and saturates: floor(z/2 + 1/2) for z ≥ 0, 0 below.)
            let nearest = ((0.5 * z + 0.5) as usize).min(l - 1);
            let delta = z - 2.0 * nearest as f64;
            mu[nearest] = math::exp(LN_HALF * delta * delta);
            let e4 = math::exp(4.0 * LN_HALF * delta); // 0.5^(4δ)
            let mut sum = mu[nearest];
            let mut ratio = 0.0625 / e4;
            for a in nearest + 1..l {
                mu[a] = mu[a - 1] * ratio;
                sum += mu[a];
                ratio *= 1.0 / 256.0;
            }
            let mut ratio = 0.0625 * e4;
            for a in (0..nearest).rev() {
                mu[a] = mu[a + 1] * ratio;
                sum += mu[a];
                ratio *= 1.0 / 256.0;
            }
            s *= sum;
        }
        s
    }

    /// Output and consequent update in one pass over the rules, for fixed
    /// antecedents (Eqs. 10–12, then 20/27 with g of Eq. 23). Same result as
    /// [`Self::evaluate`] followed by [`Self::learn`], up to rounding: the
    /// last input's labels are the innermost loop, so h_i = p·μ_n(a) with p
    /// the firing over the other inputs, and Σ_i h_i w_il = Σ_p p Σ_a μ_n(a) w_il.
    #[inline]
    fn step_fixed(&mut self, x: &[f64; MAX_INPUTS], g: &Vector2<f64>) -> Vector2<f64> {
        let s = self.label_memberships_for(x);
        if !(s > 0.0 && s.is_finite()) {
            return Vector2::zeros();
        }
        let (n, l) = (self.n, self.labels);
        outer_product(&self.label_memberships, l, n - 1, &mut self.partial_firing);
        let last = &self.label_memberships[(n - 1) * l..n * l];
        // w_il ← w_il + η g_l h_i / S (Eqs. 20, 27), from w before the step.
        let k0 = self.eta * g[0] / s;
        let k1 = self.eta * g[1] / s;
        let (mut u0, mut u1) = (0.0, 0.0);
        for ((&p, h), w) in self
            .partial_firing
            .iter()
            .zip(self.firing.chunks_exact_mut(l))
            .zip(self.consequents.chunks_exact_mut(2 * l))
        {
            let (mut t0, mut t1) = (0.0, 0.0);
            for ((h, &mu), w) in h.iter_mut().zip(last).zip(w.chunks_exact_mut(2)) {
                let hi = p * mu;
                *h = hi;
                t0 += mu * w[0];
                t1 += mu * w[1];
                w[0] += k0 * hi;
                w[1] += k1 * hi;
            }
            u0 += p * t0;
            u1 += p * t1;
        }
        Vector2::new(u0 / s, u1 / s)
    }

    /// g_l = Σ_k e_k (G_u)_kl with G of Eq. 23 (measured θ) and G_u = G T_I
    /// for acceleration output (SPEC §10).
    #[inline]
    fn error_signal(&self, step: &StepContext<'_>, sin: f64, cos: f64) -> Vector2<f64> {
        let e = &step.error;
        let planar = cos * e[0] + sin * e[1];
        let turn = self.rho_half_tread * e[2];
        let g = self.dt2 * Vector2::new(planar + turn, planar - turn);
        match self.output {
            FuzzyOutput::Torque => g,
            // eᵀ G T_I = (T_Iᵀ Gᵀ e)ᵀ.
            FuzzyOutput::Acceleration => self.torque_transform.transpose() * g,
        }
    }

    /// One gradient step on every learned parameter (Eqs. 20/27, 39, 48 with
    /// the chain rule of SPEC §10), all from the values before the step.
    #[inline]
    fn learn(&mut self, x: &[f64; MAX_INPUTS], u: &Vector2<f64>, s: f64, g: &Vector2<f64>) {
        if !(s > 0.0 && s.is_finite()) {
            return;
        }
        let inv_s = 1.0 / s;
        // w_il ← w_il + η g_l h_i / S (Eqs. 20, 27).
        let k0 = self.eta * g[0] * inv_s;
        let k1 = self.eta * g[1] * inv_s;
        let n = self.n;
        match &mut self.antecedents {
            None => {
                if self.eta == 0.0 {
                    return;
                }
                for (h, w) in self.firing.iter().zip(self.consequents.chunks_exact_mut(2)) {
                    w[0] += k0 * h;
                    w[1] += k1 * h;
                }
            }
            Some(ant) => {
                let (eta_c, eta_wd) = (self.eta_center, self.eta_width);
                for (((&h, w), c), wd) in self
                    .firing
                    .iter()
                    .zip(self.consequents.chunks_exact_mut(2))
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

/// h = μ_1 ⊗ μ_2 ⊗ … ⊗ μ_inputs (Eq. 10) over the first `inputs` rows of
/// `memberships` (ℓ = `labels` per row), into `out[..ℓ^inputs]`, in the
/// mixed-radix rule order. Built in place: level j widens `len` entries to
/// len·ℓ, walking backwards so that each parent is read before its slot is
/// overwritten.
#[inline]
fn outer_product(memberships: &[f64], labels: usize, inputs: usize, out: &mut [f64]) {
    out[0] = 1.0;
    let mut len = 1;
    for j in 0..inputs {
        let mu = &memberships[j * labels..(j + 1) * labels];
        for parent in (0..len).rev() {
            let p = out[parent];
            let children = &mut out[parent * labels..(parent + 1) * labels];
            for (child, &m) in children.iter_mut().zip(mu) {
                *child = p * m;
            }
        }
        len *= labels;
    }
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
    /// then one learning step from e(k) (SPEC §10, §11 step 3).
    #[inline]
    fn torque(&mut self, step: &StepContext<'_>) -> Torque {
        let (sin, cos) = math::sin_cos(step.q[2]);
        let x = self.inputs(step, sin, cos);
        // g depends on e(k) and θ(k) only, so it can be formed first; every
        // update still uses the parameters from before the step.
        let g = self.error_signal(step, sin, cos);
        let u = if self.antecedents.is_none() {
            self.step_fixed(&x, &g)
        } else {
            let (u, s) = self.evaluate(&x);
            self.learn(&x, &u, s, &g);
            u
        };
        match self.output {
            FuzzyOutput::Torque => u,
            FuzzyOutput::Acceleration => self.torque_transform * u,
        }
    }
}

#[cfg(test)]
mod tests;
