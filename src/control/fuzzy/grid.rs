//! The fuzzy term with fixed antecedents at any width (docs/model.md §10): one run
//! at `f64` ([`super::FuzzyCompensator`]) or one run per lane at
//! [`Lanes`](crate::math::real::Lanes) (`crate::lanes`), the same code.
//! Where the scalar recurrence branches on a per-run value (the nearest
//! label of an input, the up and down recurrences from it), a lane vector
//! computes every branch and selects, adding +0 where a lane has no term
//! (x + 0 = x for the non-negative sums here, so the bits are the scalar
//! ones); at `f64` the recurrence runs as written.

// Lane loops index several per-lane arrays by the lane (or label) number:
// the form that the compiler vectorises and that mirrors the scalar code;
// zipped iterators over three or four arrays would hide which lane an
// operation reads.
#![allow(clippy::needless_range_loop)]

use super::{LN_HALF, MAX_INPUTS};
use crate::config::{FuzzyConfig, FuzzyInput, FuzzyOutput};
use crate::control::MasterModel;
use crate::math::real::{Mask, Math, Real, gather, gather_matrix, mat_t_vec, mat_vec};

/// Above this many labels a lane vector runs the scalar recurrence lane by
/// lane (the select form costs O(ℓ²) per input).
const MAX_SELECT_LABELS: usize = 16;

/// The fixed-antecedent fuzzy term: its numbers (one set per lane), its
/// learned consequents and its scratch. Built once per run or batch; a step
/// allocates nothing.
#[derive(Debug, Clone)]
pub(crate) struct FixedFuzzy<R> {
    /// Selected inputs; the first `n` are used.
    pub inputs: [FuzzyInput; MAX_INPUTS],
    /// n.
    pub n: usize,
    /// ℓ, labels per input.
    pub labels: usize,
    pub output: FuzzyOutput,
    /// E_j, clipping range per input.
    pub range: [R; MAX_INPUTS],
    /// c_j0, the first label's centre, per input.
    center0: [R; MAX_INPUTS],
    /// w_dj0, the (common) width, per input.
    width0: [R; MAX_INPUTS],
    /// η.
    pub eta: R,
    /// Δt^p of the output Jacobian (Eq. 23; `jacobian_dt`, default p = 2:
    /// Δt·Δt) [s^p].
    pub jacobian_scale: R,
    /// s, the term's length unit per metre (`length_unit`, default 1).
    pub length_scale: R,
    /// s², the position rows of G times the position errors, both in the
    /// term's unit.
    pub length_scale_sq: R,
    /// ρR̂ = m̂R̂/Î, third row of the output Jacobian (Eq. 23) [1/m].
    pub rho_half_tread: R,
    /// T_I (Fig. 7), nominal, row-major.
    pub torque_transform: [R; 4],
    /// μ_j(a) of the last step, n×ℓ row-major.
    pub memberships: Vec<R>,
    /// Firing over the first n − 1 inputs, r/ℓ.
    partial: Vec<R>,
    /// w_il, r×2 row-major [N m for torque output, m/s² and rad/s² for acceleration].
    pub consequents: Vec<R>,
    /// μ(a* + m) and μ(a* − m), m = 0 … ℓ − 1 (scratch of the select form).
    up: Vec<R>,
    down: Vec<R>,
    /// Copy of the consequents for lanes whose S is not usable (lanes only;
    /// never with fixed antecedents, whose S ≥ 0.5ⁿ).
    saved: Vec<R>,
}

impl<R: Real> FixedFuzzy<R> {
    /// From each lane's validated `controller.fuzzy`, nominal master model
    /// and Δt [s]; lanes past the slice repeat its last entry. The fuzzy
    /// structure (inputs, ℓ, output) is the first entry's: the caller groups
    /// runs of one structure.
    pub(crate) fn new(lanes: &[(&FuzzyConfig, &MasterModel, f64)]) -> Self {
        let lane = |i: usize| lanes[i.min(lanes.len() - 1)];
        let (first, _, _) = lanes[0];
        let n = first.inputs.len();
        let l = first.labels;
        // Validation bounded the count by MAX_RULES, so this cannot overflow.
        let rules = l.pow(n as u32);
        let ranges: Vec<Vec<f64>> = (0..R::WIDTH).map(|i| lane(i).0.ranges()).collect();
        let per_input = |f: &dyn Fn(f64) -> f64| -> [R; MAX_INPUTS] {
            std::array::from_fn(|j| {
                if j < n {
                    gather(|i| f(ranges[i][j]))
                } else {
                    R::splat(0.0)
                }
            })
        };
        let mut inputs = [FuzzyInput::EX; MAX_INPUTS];
        inputs[..n].copy_from_slice(&first.inputs);
        Self {
            inputs,
            n,
            labels: l,
            output: first.output,
            range: per_input(&|e| e),
            // Centres evenly spaced on [−E, E], widths (ℓ−1)/E so that
            // neighbours cross at 0.5; one label: centre 0, width 1/E (docs/model.md §10).
            center0: per_input(&|e| {
                if l == 1 {
                    0.0
                } else {
                    let spacing = 2.0 * e / (l - 1) as f64;
                    -e + spacing * 0.0
                }
            }),
            width0: per_input(&|e| if l == 1 { 1.0 / e } else { (l - 1) as f64 / e }),
            eta: gather(|i| lane(i).0.eta),
            jacobian_scale: gather(|i| lane(i).0.jacobian_scale(lane(i).2)),
            length_scale: gather(|i| lane(i).0.length_unit.per_metre()),
            length_scale_sq: gather(|i| {
                let s = lane(i).0.length_unit.per_metre();
                s * s
            }),
            rho_half_tread: gather(|i| {
                let m = lane(i).1;
                (m.mass / m.inertia) * m.half_tread
            }),
            torque_transform: gather_matrix(|i| {
                let t = &lane(i).1.torque_transform;
                [t[(0, 0)], t[(0, 1)], t[(1, 0)], t[(1, 1)]]
            }),
            memberships: vec![R::splat(0.0); n * l],
            partial: vec![R::splat(0.0); rules / l],
            consequents: vec![R::splat(0.0); 2 * rules],
            up: vec![R::splat(0.0); l],
            down: vec![R::splat(0.0); l],
            saved: vec![R::splat(0.0); if R::WIDTH > 1 { 2 * rules } else { 0 }],
        }
    }

    /// r = ℓⁿ.
    pub(crate) fn rules(&self) -> usize {
        self.consequents.len() / 2
    }

    /// The input vector x(k), each component clipped to [−E_j, E_j]; the
    /// length inputs in the term's unit, s times their value in metres
    /// (docs/model.md §10; s = 1 leaves them as they are, bit for bit).
    #[inline(always)]
    pub(crate) fn inputs(&self, e: &[R; 3], de: &[R; 3], sin: R, cos: R) -> [R; MAX_INPUTS] {
        let mut x = [R::splat(0.0); MAX_INPUTS];
        let s = self.length_scale;
        for j in 0..self.n {
            let raw = match self.inputs[j] {
                FuzzyInput::EX => e[0] * s,
                FuzzyInput::EY => e[1] * s,
                FuzzyInput::ETheta => e[2],
                // The error in the robot frame, θ measured (docs/model.md §10).
                FuzzyInput::ELong => (cos * e[0] + sin * e[1]) * s,
                FuzzyInput::ELat => (-sin * e[0] + cos * e[1]) * s,
                FuzzyInput::DeX => de[0] * s,
                FuzzyInput::DeY => de[1] * s,
                FuzzyInput::DeTheta => de[2],
            };
            // f64::clamp without its assert (E > 0 is validated).
            let range = self.range[j];
            let v = R::select(raw.lt(-range), -range, raw);
            x[j] = R::select(v.gt(range), range, v);
        }
        x
    }

    /// g_l = Σ_k e_k (G_u)_kl with G of Eq. 23 (measured θ) and G_u = G T_I
    /// for acceleration output (docs/model.md §10). G = Δt^p [[cos θ, cos θ],
    /// [sin θ, sin θ], [ρR̂, −ρR̂]] with its position rows times s, and the
    /// position errors s e_x, s e_y: the position part carries s² (exactly
    /// 1 in metres, so the default is the printed Eq. 23 bit for bit).
    #[inline(always)]
    pub(crate) fn error_signal(&self, e: &[R; 3], sin: R, cos: R) -> [R; 2] {
        let planar = (cos * e[0] + sin * e[1]) * self.length_scale_sq;
        let turn = self.rho_half_tread * e[2];
        let g = [
            self.jacobian_scale * (planar + turn),
            self.jacobian_scale * (planar - turn),
        ];
        match self.output {
            FuzzyOutput::Torque => g,
            // eᵀ G T_I = (T_Iᵀ Gᵀ e)ᵀ.
            FuzzyOutput::Acceleration => mat_t_vec(&self.torque_transform, g),
        }
    }

    /// τ_FZ from the term's output u: u (torque output) or T_I u
    /// (acceleration output, Fig. 7).
    #[inline(always)]
    pub(crate) fn output_torque(&self, u: [R; 2]) -> [R; 2] {
        match self.output {
            FuzzyOutput::Torque => u,
            FuzzyOutput::Acceleration => mat_vec(&self.torque_transform, u),
        }
    }

    /// τ_FZ(k) from e(k), ė(k) and (sin θ, cos θ), then one learning step
    /// from e(k) (docs/model.md §10, §11 step 3).
    #[inline(always)]
    pub(crate) fn torque<M: Math>(&mut self, e: &[R; 3], de: &[R; 3], sin: R, cos: R) -> [R; 2] {
        let x = self.inputs(e, de, sin, cos);
        // g depends on e(k) and θ(k) only, so it can be formed first; every
        // update still uses the parameters from before the step.
        let g = self.error_signal(e, sin, cos);
        let u = self.step::<M>(&x, g, None);
        self.output_torque(u)
    }

    /// Output and consequent update in one pass over the rules (Eqs. 10–12,
    /// then 20/27 with g of Eq. 23), for clipped inputs `x`; `firing`, if
    /// given, receives h_i. The last input's labels are the innermost loop,
    /// so h_i = p·μ_n(a) with p the firing over the other inputs, and
    /// Σ_i h_i w_il = Σ_p p Σ_a μ_n(a) w_il. u is zero, and nothing is
    /// learned, where S is not a positive finite number.
    #[inline(always)]
    pub(crate) fn step<M: Math>(
        &mut self,
        x: &[R; MAX_INPUTS],
        g: [R; 2],
        mut firing: Option<&mut [R]>,
    ) -> [R; 2] {
        let (n, l) = (self.n, self.labels);
        let zero = R::splat(0.0);
        let s = self.memberships_for::<M>(x);
        let ok = s.gt(zero) & s.is_finite();
        if !ok.any() {
            return [zero; 2];
        }
        let all_ok = ok.all();
        if !all_ok {
            self.saved.copy_from_slice(&self.consequents);
        }
        outer_product(&self.memberships, l, n - 1, &mut self.partial);
        // w_il ← w_il + η g_l h_i / S (Eqs. 20, 27), from w before the step.
        let k0 = self.eta * g[0] / s;
        let k1 = self.eta * g[1] / s;
        let last = &self.memberships[(n - 1) * l..n * l];
        let (mut u0, mut u1) = (zero, zero);
        for (parent, (&p, w)) in self
            .partial
            .iter()
            .zip(self.consequents.chunks_exact_mut(2 * l))
            .enumerate()
        {
            let (mut t0, mut t1) = (zero, zero);
            for (a, (&mu, w)) in last.iter().zip(w.chunks_exact_mut(2)).enumerate() {
                let hi = p * mu;
                if let Some(h) = firing.as_deref_mut() {
                    h[parent * l + a] = hi;
                }
                // In place: the output reads w before its update.
                t0 += mu * w[0];
                t1 += mu * w[1];
                w[0] += k0 * hi;
                w[1] += k1 * hi;
            }
            u0 += p * t0;
            u1 += p * t1;
        }
        let u = [R::select(ok, u0 / s, zero), R::select(ok, u1 / s, zero)];
        if !all_ok {
            for (w, saved) in self.consequents.iter_mut().zip(&self.saved) {
                *w = R::select(ok, *w, *saved);
            }
        }
        u
    }

    /// μ_j(a) per (input, label) from the fixed grid (Eq. 11), into
    /// `memberships`. Returns S = Σ_i h_i = Π_j Σ_a μ_j(a), which holds
    /// because the rules are every label tuple (Eq. 10).
    #[inline(always)]
    pub(crate) fn memberships_for<M: Math>(&mut self, x: &[R; MAX_INPUTS]) -> R {
        let mut s = R::splat(1.0);
        for j in 0..self.n {
            s *= self.memberships_of::<M>(j, x[j]);
        }
        s
    }

    /// μ_j(a) for every label of input j, returning Σ_a μ_j(a).
    ///
    /// Two exponentials per input instead of ℓ: on the grid, spacing times
    /// width is exactly 2, so with z = w_d (x − c_0) the memberships are
    /// μ(a) = 0.5^((z − 2a)²). From the nearest label a*, with δ = z − 2a* ∈
    /// [−1, 1], the ratio of neighbours going up is 0.5^(4 − 4δ + 8m) and going
    /// down 0.5^(4 + 4δ + 8m) (m steps out), each ratio 1/256 of the one before
    /// (an exact scaling). Far labels underflow to 0 as exp would.
    #[inline(always)]
    fn memberships_of<M: Math>(&mut self, j: usize, x: R) -> R {
        let l = self.labels;
        let c0 = self.center0[j];
        let w0 = self.width0[j];
        let mu = &mut self.memberships[j * l..(j + 1) * l];
        if l == 1 {
            let d = x - c0;
            mu[0] = M::exp(R::splat(LN_HALF) * d * d * w0 * w0);
            return mu[0];
        }
        let top = R::splat((l - 1) as f64);
        let z = w0 * (x - c0);
        // x is clipped, so z ∈ [0, 2(ℓ − 1)]; the clamp guards rounding:
        // floor(z/2 + 1/2) for z ≥ 0, then min(ℓ − 1); negatives and NaN to 0
        // (what `as usize` does).
        let t = (R::splat(0.5) * z + R::splat(0.5)).trunc();
        let t = R::select(t.gt(R::splat(0.0)), t, R::splat(0.0));
        let nearest = R::select(t.gt(top), top, t);
        let delta = z - R::splat(2.0) * nearest;
        let centre = M::exp(R::splat(LN_HALF) * delta * delta);
        let e4 = M::exp(R::splat(4.0 * LN_HALF) * delta); // 0.5^(4δ)
        let step = R::splat(1.0 / 256.0);
        if R::WIDTH > 1 && l <= MAX_SELECT_LABELS {
            // up[m] = μ(a* + m), down[m] = μ(a* − m), for every m (used or not).
            let (up, down) = (&mut self.up, &mut self.down);
            up[0] = centre;
            down[0] = centre;
            let mut ratio_up = R::splat(0.0625) / e4;
            let mut ratio_down = R::splat(0.0625) * e4;
            for m in 1..l {
                up[m] = up[m - 1] * ratio_up;
                down[m] = down[m - 1] * ratio_down;
                ratio_up *= step;
                ratio_down *= step;
            }
            let zero = R::splat(0.0);
            let mut sum = centre;
            for m in 1..l {
                let mf = R::splat(m as f64);
                sum += R::select(mf.le(top - nearest), up[m], zero);
            }
            for m in 1..l {
                let mf = R::splat(m as f64);
                sum += R::select(mf.le(nearest), down[m], zero);
            }
            // μ(a) = up[a − a*] above the nearest label, down[a* − a] below
            // (a − a* is an exact small integer in f64).
            for (a, mu_a) in mu.iter_mut().enumerate() {
                let offset = R::splat(a as f64) - nearest;
                let mut v = centre;
                for m in 1..l {
                    let mf = R::splat(m as f64);
                    v = R::select(offset.eq(mf), up[m], v);
                    v = R::select(offset.eq(-mf), down[m], v);
                }
                *mu_a = v;
            }
            return sum;
        }
        // The recurrence as written, lane by lane.
        let mut sum = R::splat(0.0);
        for i in 0..R::WIDTH {
            let n = nearest.lane(i) as usize;
            let step = step.lane(i);
            let mut value = centre.lane(i);
            mu[n].set_lane(i, value);
            let mut total = value;
            let mut ratio = 0.0625 / e4.lane(i);
            for m in mu.iter_mut().skip(n + 1) {
                value *= ratio;
                m.set_lane(i, value);
                total += value;
                ratio *= step;
            }
            let mut value = centre.lane(i);
            let mut ratio = 0.0625 * e4.lane(i);
            for m in mu[..n].iter_mut().rev() {
                value *= ratio;
                m.set_lane(i, value);
                total += value;
                ratio *= step;
            }
            sum.set_lane(i, total);
        }
        sum
    }
}

/// h = μ_1 ⊗ μ_2 ⊗ … ⊗ μ_inputs (Eq. 10) over the first `inputs` rows of
/// `memberships` (ℓ = `labels` per row), into `out[..ℓ^inputs]`, in the
/// mixed-radix rule order. Built in place: level j widens `len` entries to
/// len·ℓ, walking backwards so that each parent is read before its slot is
/// overwritten.
#[inline(always)]
pub(crate) fn outer_product<R: Real>(
    memberships: &[R],
    labels: usize,
    inputs: usize,
    out: &mut [R],
) {
    out[0] = R::splat(1.0);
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
