//! The fixed-antecedent fuzzy term over lanes (SPEC §10; the scalar twin is
//! `FuzzyCompensator::step_fixed` in `control::fuzzy`). Every operation is
//! the scalar one, in the same order, on each lane; where the scalar code
//! branches on a per-run value (the nearest label of an input, the up and
//! down recurrences from it), the lanes compute every branch and select,
//! adding +0 where a lane has no term (x + 0 = x for the non-negative sums
//! here, so the bits are the scalar ones).

use super::Math;
use crate::config::{FuzzyConfig, FuzzyInput, FuzzyOutput};
use crate::control::MasterModel;

/// ln 0.5, the constant of Eq. 11.
const LN_HALF: f64 = -std::f64::consts::LN_2;

/// The fuzzy term of `L` runs: per-lane numbers and learned consequents.
#[derive(Debug, Clone)]
pub(super) struct FuzzyLanes<const L: usize> {
    inputs: Vec<FuzzyInput>,
    labels: usize,
    output: FuzzyOutput,
    /// E_j per input.
    range: Vec<[f64; L]>,
    /// c_j0, the first label's centre, per input.
    center0: Vec<[f64; L]>,
    /// w_dj0, the (common) width, per input.
    width0: Vec<[f64; L]>,
    eta: [f64; L],
    dt2: [f64; L],
    rho_half_tread: [f64; L],
    /// T_I row-major [00, 01, 10, 11].
    torque_transform: [[f64; L]; 4],
    /// μ_j(a), n×ℓ.
    memberships: Vec<[f64; L]>,
    /// Firing over the first n − 1 inputs, r/ℓ.
    partial: Vec<[f64; L]>,
    /// w_il, 2r (rule i: [2i], [2i + 1]).
    consequents: Vec<[f64; L]>,
    /// μ(a* + m) and μ(a* − m) for m = 0 … ℓ − 1 (scratch of the recurrence).
    up: Vec<[f64; L]>,
    down: Vec<[f64; L]>,
    /// Copy of the consequents for lanes whose S is not usable (never with fixed antecedents).
    saved: Vec<[f64; L]>,
}

impl<const L: usize> FuzzyLanes<L> {
    /// From each lane's validated configuration, nominal model and Δt.
    pub fn new(lanes: &[(&FuzzyConfig, &MasterModel, f64)]) -> Self {
        let (first, _, _) = lanes[0];
        let n = first.inputs.len();
        let l = first.labels;
        let rules = l.pow(n as u32);
        let per_input = |f: &dyn Fn(&FuzzyConfig, usize) -> f64| -> Vec<[f64; L]> {
            (0..n)
                .map(|j| std::array::from_fn(|i| f(lanes[i.min(lanes.len() - 1)].0, j)))
                .collect()
        };
        let lane = |f: &dyn Fn(&FuzzyConfig, &MasterModel, f64) -> f64| -> [f64; L] {
            std::array::from_fn(|i| {
                let (c, m, dt) = lanes[i.min(lanes.len() - 1)];
                f(c, m, dt)
            })
        };
        // Centres evenly spaced on [−E, E], widths (ℓ−1)/E; one label: 0 and 1/E
        // (as FuzzyCompensator::build forms them).
        let range = per_input(&|c, j| c.ranges()[j]);
        let center0 = per_input(&|c, j| {
            let e = c.ranges()[j];
            if l == 1 {
                0.0
            } else {
                let spacing = 2.0 * e / (l - 1) as f64;
                -e + spacing * 0.0
            }
        });
        let width0 = per_input(&|c, j| {
            let e = c.ranges()[j];
            if l == 1 { 1.0 / e } else { (l - 1) as f64 / e }
        });
        let tt = |r: usize, col: usize| lane(&|_, m, _| m.torque_transform[(r, col)]);
        Self {
            inputs: first.inputs.clone(),
            labels: l,
            output: first.output,
            range,
            center0,
            width0,
            eta: lane(&|c, _, _| c.eta),
            dt2: lane(&|_, _, dt| dt * dt),
            rho_half_tread: lane(&|_, m, _| (m.mass / m.inertia) * m.half_tread),
            torque_transform: [tt(0, 0), tt(0, 1), tt(1, 0), tt(1, 1)],
            memberships: vec![[0.0; L]; n * l],
            partial: vec![[0.0; L]; rules / l],
            consequents: vec![[0.0; L]; 2 * rules],
            saved: vec![[0.0; L]; 2 * rules],
            up: vec![[0.0; L]; l],
            down: vec![[0.0; L]; l],
        }
    }

    /// τ_FZ of every lane for this step, then one learning step (SPEC §10,
    /// §11 step 3). `e`, `de`: error and its rate; `sin`, `cos` of θ(k).
    #[inline(always)]
    pub fn torque<M: Math>(
        &mut self,
        e: &[[f64; L]; 3],
        de: &[[f64; L]; 3],
        sin: &[f64; L],
        cos: &[f64; L],
    ) -> [[f64; L]; 2] {
        let n = self.inputs.len();
        let l = self.labels;
        // x(k), clipped (SPEC §10), and S = Π_j Σ_a μ_j(a).
        let mut s = [1.0; L];
        for j in 0..n {
            let mut x = match self.inputs[j] {
                FuzzyInput::EX => e[0],
                FuzzyInput::EY => e[1],
                FuzzyInput::ETheta => e[2],
                FuzzyInput::DeX => de[0],
                FuzzyInput::DeY => de[1],
                FuzzyInput::DeTheta => de[2],
                // The error in the robot frame, θ measured (SPEC §10).
                FuzzyInput::ELong => std::array::from_fn(|i| cos[i] * e[0][i] + sin[i] * e[1][i]),
                FuzzyInput::ELat => std::array::from_fn(|i| -sin[i] * e[0][i] + cos[i] * e[1][i]),
            };
            let range = &self.range[j];
            for i in 0..L {
                // f64::clamp without its assert (E > 0 is validated).
                let v = if x[i] < -range[i] { -range[i] } else { x[i] };
                x[i] = if v > range[i] { range[i] } else { v };
            }
            let sum = self.memberships_of::<M>(j, &x);
            for i in 0..L {
                s[i] *= sum[i];
            }
        }
        // g = Δt² [c e_x + s e_y ± ρR̂ e_θ] (Eq. 23), through T_Iᵀ for acceleration output.
        let mut g = [[0.0; L]; 2];
        for i in 0..L {
            let planar = cos[i] * e[0][i] + sin[i] * e[1][i];
            let turn = self.rho_half_tread[i] * e[2][i];
            g[0][i] = self.dt2[i] * (planar + turn);
            g[1][i] = self.dt2[i] * (planar - turn);
        }
        if self.output == FuzzyOutput::Acceleration {
            let t = &self.torque_transform;
            for i in 0..L {
                let (g0, g1) = (g[0][i], g[1][i]);
                g[0][i] = t[0][i] * g0 + t[2][i] * g1;
                g[1][i] = t[1][i] * g0 + t[3][i] * g1;
            }
        }
        let mut ok = [true; L];
        let mut all_ok = true;
        for i in 0..L {
            ok[i] = s[i] > 0.0 && s[i].is_finite();
            all_ok &= ok[i];
        }
        if !all_ok {
            self.saved.copy_from_slice(&self.consequents);
        }
        // h over the first n − 1 inputs, in place, in the mixed-radix order.
        self.partial[0] = [1.0; L];
        let mut len = 1;
        for j in 0..n - 1 {
            for parent in (0..len).rev() {
                let p = self.partial[parent];
                for a in 0..l {
                    let mu = self.memberships[j * l + a];
                    let mut child = [0.0; L];
                    for i in 0..L {
                        child[i] = p[i] * mu[i];
                    }
                    self.partial[parent * l + a] = child;
                }
            }
            len *= l;
        }
        // One pass: u = Σ h_i w_i / S, w_il += η g_l h_i / S (Eqs. 12, 20, 27).
        let mut k0 = [0.0; L];
        let mut k1 = [0.0; L];
        for i in 0..L {
            k0[i] = self.eta[i] * g[0][i] / s[i];
            k1[i] = self.eta[i] * g[1][i] / s[i];
        }
        let last = &self.memberships[(n - 1) * l..n * l];
        let mut u0 = [0.0; L];
        let mut u1 = [0.0; L];
        // Values are copied into locals so that each lane loop is a plain
        // vector operation (no aliasing between the slices for the compiler to fear).
        for (p, w) in self
            .partial
            .iter()
            .zip(self.consequents.chunks_exact_mut(2 * l))
        {
            let p = *p;
            let mut t0 = [0.0; L];
            let mut t1 = [0.0; L];
            for (mu, w) in last.iter().zip(w.chunks_exact_mut(2)) {
                let mu = *mu;
                let mut w0 = w[0];
                let mut w1 = w[1];
                for i in 0..L {
                    let hi = p[i] * mu[i];
                    t0[i] += mu[i] * w0[i];
                    t1[i] += mu[i] * w1[i];
                    w0[i] += k0[i] * hi;
                    w1[i] += k1[i] * hi;
                }
                w[0] = w0;
                w[1] = w1;
            }
            for i in 0..L {
                u0[i] += p[i] * t0[i];
                u1[i] += p[i] * t1[i];
            }
        }
        let mut u = [[0.0; L]; 2];
        for i in 0..L {
            u[0][i] = if ok[i] { u0[i] / s[i] } else { 0.0 };
            u[1][i] = if ok[i] { u1[i] / s[i] } else { 0.0 };
        }
        if !all_ok {
            for (w, saved) in self.consequents.iter_mut().zip(&self.saved) {
                for i in 0..L {
                    if !ok[i] {
                        w[i] = saved[i];
                    }
                }
            }
        }
        match self.output {
            FuzzyOutput::Torque => u,
            FuzzyOutput::Acceleration => {
                let t = &self.torque_transform;
                let mut out = [[0.0; L]; 2];
                for i in 0..L {
                    out[0][i] = t[0][i] * u[0][i] + t[1][i] * u[1][i];
                    out[1][i] = t[2][i] * u[0][i] + t[3][i] * u[1][i];
                }
                out
            }
        }
    }

    /// μ_j(a) for every label into `memberships`, returning Σ_a μ_j(a)
    /// (the recurrence of `label_memberships_for`: two exponentials, then
    /// exact ratios from the nearest label up and down).
    #[inline(always)]
    fn memberships_of<M: Math>(&mut self, j: usize, x: &[f64; L]) -> [f64; L] {
        let l = self.labels;
        let c0 = self.center0[j];
        let w0 = self.width0[j];
        if l == 1 {
            let mut arg = [0.0; L];
            for i in 0..L {
                let d = x[i] - c0[i];
                arg[i] = LN_HALF * d * d * w0[i] * w0[i];
            }
            let mu = M::exp_lanes(&arg);
            self.memberships[j] = mu;
            return mu;
        }
        let top = (l - 1) as f64;
        let mut nearest = [0.0; L];
        let mut a1 = [0.0; L];
        let mut a2 = [0.0; L];
        for i in 0..L {
            let z = w0[i] * (x[i] - c0[i]);
            // (0.5 z + 0.5) as usize, then min(ℓ − 1): truncation, negatives and NaN to 0.
            let t = (0.5 * z + 0.5).trunc();
            let t = if t > 0.0 { t } else { 0.0 };
            let t = if t > top { top } else { t };
            nearest[i] = t;
            let delta = z - 2.0 * t;
            a1[i] = LN_HALF * delta * delta;
            a2[i] = 4.0 * LN_HALF * delta;
        }
        let centre = M::exp_lanes(&a1);
        let e4 = M::exp_lanes(&a2); // 0.5^(4δ)
        // up[m] = μ(a* + m), down[m] = μ(a* − m), for every m (used or not).
        const MAX_LABELS: usize = 16;
        let mu = &mut self.memberships[j * l..(j + 1) * l];
        if l <= MAX_LABELS {
            let (up, down) = (&mut self.up, &mut self.down);
            up[0] = centre;
            down[0] = centre;
            let mut ratio_up = [0.0; L];
            let mut ratio_down = [0.0; L];
            for i in 0..L {
                ratio_up[i] = 0.0625 / e4[i];
                ratio_down[i] = 0.0625 * e4[i];
            }
            for m in 1..l {
                for i in 0..L {
                    up[m][i] = up[m - 1][i] * ratio_up[i];
                    down[m][i] = down[m - 1][i] * ratio_down[i];
                    ratio_up[i] *= 1.0 / 256.0;
                    ratio_down[i] *= 1.0 / 256.0;
                }
            }
            let mut sum = centre;
            for m in 1..l {
                let mf = m as f64;
                let above = up[m];
                for i in 0..L {
                    sum[i] += if mf <= top - nearest[i] {
                        above[i]
                    } else {
                        0.0
                    };
                }
            }
            for m in 1..l {
                let mf = m as f64;
                let below = down[m];
                for i in 0..L {
                    sum[i] += if mf <= nearest[i] { below[i] } else { 0.0 };
                }
            }
            // μ(a) = up[a − a*] above the nearest label, down[a* − a] below
            // (a − a* is an exact small integer in f64); lanes innermost.
            for (a, mu_a) in mu.iter_mut().enumerate() {
                let mut offset = [0.0; L];
                for i in 0..L {
                    offset[i] = a as f64 - nearest[i];
                }
                let mut v = centre;
                for m in 1..l {
                    let mf = m as f64;
                    // Unconditional loads, then selects (no branch per lane).
                    let (above, below) = (up[m], down[m]);
                    for i in 0..L {
                        v[i] = if offset[i] == mf { above[i] } else { v[i] };
                        v[i] = if offset[i] == -mf { below[i] } else { v[i] };
                    }
                }
                *mu_a = v;
            }
            return sum;
        }
        // Many labels: lane by lane, exactly the scalar recurrence.
        let mut sum = [0.0; L];
        for i in 0..L {
            let n = nearest[i] as usize;
            mu[n][i] = centre[i];
            let mut total = mu[n][i];
            let mut ratio = 0.0625 / e4[i];
            for a in n + 1..l {
                mu[a][i] = mu[a - 1][i] * ratio;
                total += mu[a][i];
                ratio *= 1.0 / 256.0;
            }
            let mut ratio = 0.0625 * e4[i];
            for a in (0..n).rev() {
                mu[a][i] = mu[a + 1][i] * ratio;
                total += mu[a][i];
                ratio *= 1.0 / 256.0;
            }
            sum[i] = total;
        }
        sum
    }
}
