//! The multilayer perceptron of SPEC §7: tanh hidden layers, a linear output
//! layer, uniform initialisation from a seed; batched forward and backward
//! passes for training and an allocation-free forward pass for the control loop.
//!
//! Parameters live in one flat vector (what Adam updates), layer by layer:
//! the weights W_l (n_out × n_in, row-major, so W_l[u, i] = p[o + u n_in + i]),
//! then the biases b_l (n_out). Batches are column-major [`DMatrix`]es with
//! one row per sample and one column per unit, so every unit's values over
//! the batch are contiguous and the kernels below stream over them.
//!
//! Determinism: the kernels fix the order of every sum (no parallel or
//! library-chosen reduction order, no FMA), so the same inputs give
//! bit-identical results on every machine. nalgebra's own `DMatrix` product
//! calls `matrixmultiply`, which picks AVX2+FMA or AVX-512 kernels at run
//! time, so it is not used here.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::math;

/// Samples processed together by the batched kernels: keeps a block of every
/// layer's activations in the L1 cache.
const CHUNK: usize = 256;

/// A fully connected network `widths[0] → … → widths[L]`, tanh on every
/// hidden layer, identity on the last.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    widths: Vec<usize>,
    params: Vec<f64>,
}

/// Where layer `l`'s weights and biases start in the flat parameter vector.
#[derive(Debug, Clone, Copy)]
struct LayerSlice {
    n_in: usize,
    n_out: usize,
    weights: usize,
    biases: usize,
}

/// Number of parameters of a network with these widths.
pub fn parameter_count(widths: &[usize]) -> usize {
    widths.windows(2).map(|w| w[1] * w[0] + w[1]).sum()
}

impl Mlp {
    /// Every weight and bias uniform in [−a, a] (SPEC §7, paper §V "uniform
    /// random numbers"), drawn in parameter order from ChaCha8 seeded by
    /// `seed`: u = (next_u64 >> 11) · 2⁻⁵³ ∈ [0, 1), p = a (2u − 1).
    /// The mapping is written out here so that it never depends on a
    /// library's choice of float sampling.
    pub fn new(widths: &[usize], init_range: f64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let params = (0..parameter_count(widths))
            .map(|_| {
                let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                init_range * (2.0 * u - 1.0)
            })
            .collect();
        Self {
            widths: widths.to_vec(),
            params,
        }
    }

    /// A network from its widths and flat parameters; `None` when the
    /// lengths disagree or there are fewer than two layers of widths.
    pub fn from_parts(widths: Vec<usize>, params: Vec<f64>) -> Option<Self> {
        let ok = widths.len() >= 2
            && widths.iter().all(|&w| w > 0)
            && params.len() == parameter_count(&widths);
        ok.then_some(Self { widths, params })
    }

    /// Layer widths, inputs first.
    pub fn widths(&self) -> &[usize] {
        &self.widths
    }

    /// The flat parameter vector (layout in the module docs).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Mutable parameters, for the optimiser.
    pub fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// Scratch length the single-sample [`Mlp::forward_one`] needs: two
    /// buffers of the widest layer.
    pub fn scratch_len(&self) -> usize {
        2 * self.widths.iter().copied().max().unwrap_or(0)
    }

    fn layers(&self) -> impl Iterator<Item = LayerSlice> + '_ {
        let mut offset = 0;
        self.widths.windows(2).map(move |w| {
            let (n_in, n_out) = (w[0], w[1]);
            let layer = LayerSlice {
                n_in,
                n_out,
                weights: offset,
                biases: offset + n_out * n_in,
            };
            offset += n_out * n_in + n_out;
            layer
        })
    }

    /// Layer `l`'s place in the parameter vector.
    fn layer(&self, l: usize) -> LayerSlice {
        self.layers()
            .nth(l)
            .expect("layer index within the network's depth")
    }

    /// One sample through the network, allocation-free: `input` has
    /// `widths[0]` entries, `scratch` at least [`Mlp::scratch_len`]; the
    /// output is written to `output` (`widths[L]` entries). Same arithmetic,
    /// in the same order, as the batched pass.
    pub fn forward_one(&self, input: &[f64], scratch: &mut [f64], output: &mut [f64]) {
        let width = self.scratch_len() / 2;
        let (mut current, mut next) = scratch[..2 * width].split_at_mut(width);
        current[..input.len()].copy_from_slice(input);
        let last = self.widths.len() - 2;
        for (l, layer) in self.layers().enumerate() {
            let w = &self.params[layer.weights..layer.biases];
            let b = &self.params[layer.biases..layer.biases + layer.n_out];
            for u in 0..layer.n_out {
                let mut z = b[u];
                for i in 0..layer.n_in {
                    z += w[u * layer.n_in + i] * current[i];
                }
                next[u] = if l == last { z } else { math::tanh(z) };
            }
            std::mem::swap(&mut current, &mut next);
        }
        output.copy_from_slice(&current[..output.len()]);
    }

    /// Batched forward pass: `ws.activations[l]` ← layer l's outputs for
    /// every row of `x` (samples × widths[0]); the last one is the output.
    pub fn forward_batch(&self, x: &DMatrix<f64>, ws: &mut Workspace) {
        ws.ensure(&self.widths, x.nrows());
        let last = self.widths.len() - 2;
        for (l, layer) in self.layers().enumerate() {
            let w = &self.params[layer.weights..layer.biases];
            let b = &self.params[layer.biases..layer.biases + layer.n_out];
            let (before, after) = ws.activations.split_at_mut(l);
            let input = if l == 0 { x } else { &before[l - 1] };
            layer_forward(w, b, layer.n_in, input, &mut after[0], l != last);
        }
    }

    /// Mean squared error over every sample and output,
    /// L = Σ_s Σ_o (ŷ_so − y_so)² / (n · n_out), and its gradient with
    /// respect to every parameter (backpropagation) written to `gradient`.
    pub fn loss_and_gradient(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        ws: &mut Workspace,
        gradient: &mut [f64],
    ) -> f64 {
        self.forward_batch(x, ws);
        let depth = self.widths.len() - 1;
        let n = x.nrows();
        // ∂L/∂ŷ = 2(ŷ − y)/(n n_out), the output layer's δ (it is linear).
        let scale = 2.0 / (n * y.ncols()) as f64;
        let mut loss_sum = 0.0;
        {
            let out = ws.activations[depth - 1].as_slice();
            let delta = ws.deltas[depth - 1].as_mut_slice();
            for ((d, yh), yt) in delta.iter_mut().zip(out).zip(y.as_slice()) {
                let r = yh - yt;
                loss_sum += r * r;
                *d = scale * r;
            }
        }
        for l in (0..depth).rev() {
            let layer = self.layer(l);
            let (below, rest) = ws.deltas.split_at_mut(l);
            let delta = &rest[0];
            let input = if l == 0 { x } else { &ws.activations[l - 1] };
            let (gw, gb) = gradient[layer.weights..layer.biases + layer.n_out]
                .split_at_mut(layer.n_out * layer.n_in);
            // ∂L/∂W[u, i] = Σ_s δ_su a_si, ∂L/∂b_u = Σ_s δ_su.
            for u in 0..layer.n_out {
                let du = delta.column(u);
                let du = du.as_slice();
                for i in 0..layer.n_in {
                    gw[u * layer.n_in + i] = dot(du, input.column(i).as_slice());
                }
                gb[u] = sum(du);
            }
            if l > 0 {
                // δ_{l−1} = (δ_l W_l) ⊙ (1 − a²), tanh' = 1 − tanh².
                let w = &self.params[layer.weights..layer.biases];
                layer_backward(w, layer.n_out, delta, input, &mut below[l - 1]);
            }
        }
        loss_sum / (n * y.ncols()) as f64
    }

    /// Mean squared error of the batch without the gradient.
    pub fn loss(&self, x: &DMatrix<f64>, y: &DMatrix<f64>, ws: &mut Workspace) -> f64 {
        self.forward_batch(x, ws);
        let out = ws.output();
        let sum: f64 = out
            .as_slice()
            .iter()
            .zip(y.as_slice())
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        sum / (x.nrows() * y.ncols()) as f64
    }
}

/// Preallocated batch matrices, reused every epoch (no allocation in the
/// training loop).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    /// Outputs of each layer (samples × widths[l+1]).
    activations: Vec<DMatrix<f64>>,
    /// ∂L/∂z of each layer, same shapes.
    deltas: Vec<DMatrix<f64>>,
}

impl Workspace {
    /// Matrices for `samples` rows of a network with these widths.
    pub fn new(widths: &[usize], samples: usize) -> Self {
        let mut ws = Self::default();
        ws.ensure(widths, samples);
        ws
    }

    fn ensure(&mut self, widths: &[usize], samples: usize) {
        let fits = self.activations.len() == widths.len() - 1
            && self
                .activations
                .iter()
                .zip(&widths[1..])
                .all(|(a, &w)| a.shape() == (samples, w));
        if !fits {
            self.activations = widths[1..]
                .iter()
                .map(|&w| DMatrix::zeros(samples, w))
                .collect();
            self.deltas = self.activations.clone();
        }
    }

    /// The network output of the last batched pass (samples × outputs).
    pub fn output(&self) -> &DMatrix<f64> {
        &self.activations[self.activations.len() - 1]
    }
}

/// out[:, u] = act(b_u + Σ_i W[u, i] in[:, i]), block by block of samples.
fn layer_forward(
    w: &[f64],
    b: &[f64],
    n_in: usize,
    input: &DMatrix<f64>,
    output: &mut DMatrix<f64>,
    hidden: bool,
) {
    let n = input.nrows();
    let input = input.as_slice();
    let output = output.as_mut_slice();
    let mut start = 0;
    while start < n {
        let end = (start + CHUNK).min(n);
        for (u, &bias) in b.iter().enumerate() {
            let z = &mut output[u * n + start..u * n + end];
            z.fill(bias);
            for i in 0..n_in {
                let weight = w[u * n_in + i];
                let a = &input[i * n + start..i * n + end];
                for (zs, av) in z.iter_mut().zip(a) {
                    *zs += weight * av;
                }
            }
            if hidden {
                for zs in z.iter_mut() {
                    *zs = math::tanh(*zs);
                }
            }
        }
        start = end;
    }
}

/// below[:, i] = (Σ_u W[u, i] δ[:, u]) (1 − a[:, i]²), block by block.
fn layer_backward(
    w: &[f64],
    n_out: usize,
    delta: &DMatrix<f64>,
    activation: &DMatrix<f64>,
    below: &mut DMatrix<f64>,
) {
    let n = delta.nrows();
    let n_in = activation.ncols();
    let delta = delta.as_slice();
    let activation = activation.as_slice();
    let below = below.as_mut_slice();
    let mut start = 0;
    while start < n {
        let end = (start + CHUNK).min(n);
        for i in 0..n_in {
            let d = &mut below[i * n + start..i * n + end];
            d.fill(0.0);
            for u in 0..n_out {
                let weight = w[u * n_in + i];
                let du = &delta[u * n + start..u * n + end];
                for (ds, dv) in d.iter_mut().zip(du) {
                    *ds += weight * dv;
                }
            }
            let a = &activation[i * n + start..i * n + end];
            for (ds, av) in d.iter_mut().zip(a) {
                *ds *= 1.0 - av * av;
            }
        }
        start = end;
    }
}

/// Lanes of the fixed-order reductions below.
const LANES: usize = 8;

/// Σ a_s b_s with eight interleaved partial sums combined in a fixed tree:
/// vectorisable yet bit-reproducible (the order never depends on the CPU).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for j in 0..LANES {
            acc[j] += x[j] * y[j];
        }
    }
    for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
        acc[j] += x * y;
    }
    combine(&acc)
}

/// Σ a_s in the same fixed order as [`dot`].
#[inline]
fn sum(a: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    let ca = a.chunks_exact(LANES);
    let ra = ca.remainder();
    for x in ca {
        for j in 0..LANES {
            acc[j] += x[j];
        }
    }
    for (j, x) in ra.iter().enumerate() {
        acc[j] += x;
    }
    combine(&acc)
}

#[inline]
fn combine(acc: &[f64; LANES]) -> f64 {
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A small random batch from a seed.
    fn batch(seed: u64, rows: usize, cols: usize) -> DMatrix<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        DMatrix::from_fn(rows, cols, |_, _| {
            (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        })
    }

    #[test]
    fn parameter_count_by_hand() {
        // 4→20: 80 + 20; 20→2: 40 + 2.
        assert_eq!(parameter_count(&[4, 20, 2]), 142);
        assert_eq!(parameter_count(&[4, 5, 3, 2]), 25 + 18 + 8);
    }

    #[test]
    fn initial_weights_are_uniform_in_the_range() {
        let net = Mlp::new(&[4, 200, 2], 0.5, 7);
        let p = net.params();
        assert!(p.iter().all(|v| (-0.5..0.5).contains(v)));
        let mean = p.iter().sum::<f64>() / p.len() as f64;
        let var = p.iter().map(|v| v * v).sum::<f64>() / p.len() as f64;
        // Uniform on [−a, a]: mean 0, variance a²/3 = 0.0833 (n = 1402).
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 0.5f64.powi(2) / 3.0).abs() < 0.01, "variance {var}");
    }

    #[test]
    fn single_sample_pass_matches_the_batched_pass_bit_for_bit() {
        let net = Mlp::new(&[4, 7, 5, 2], 0.8, 3);
        let x = batch(11, 300, 4);
        let mut ws = Workspace::new(net.widths(), x.nrows());
        net.forward_batch(&x, &mut ws);
        let mut scratch = vec![0.0; net.scratch_len()];
        let mut out = [0.0; 2];
        for s in [0, 1, 255, 256, 299] {
            let row: Vec<f64> = (0..4).map(|j| x[(s, j)]).collect();
            net.forward_one(&row, &mut scratch, &mut out);
            assert_eq!(out[0].to_bits(), ws.output()[(s, 0)].to_bits());
            assert_eq!(out[1].to_bits(), ws.output()[(s, 1)].to_bits());
        }
    }

    #[test]
    fn fixed_order_reductions_by_hand() {
        let a: Vec<f64> = (1..=19).map(f64::from).collect();
        assert_eq!(sum(&a), 190.0);
        assert_eq!(dot(&a, &a), (1..=19).map(|i| (i * i) as f64).sum::<f64>());
        assert_eq!(sum(&[]), 0.0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Backpropagation against central finite differences of the loss,
        /// for random shapes, weights and data (SPEC §7; issue 3).
        #[test]
        fn backprop_gradient_matches_central_differences(
            seed in 0u64..1000,
            h1 in 1usize..6,
            h2 in 0usize..4,
            rows in 1usize..40,
        ) {
            let mut widths = vec![4, h1];
            if h2 > 0 {
                widths.push(h2);
            }
            widths.push(2);
            let mut net = Mlp::new(&widths, 1.0, seed);
            let x = batch(seed + 1, rows, 4);
            let y = batch(seed + 2, rows, 2);
            let mut ws = Workspace::new(&widths, rows);
            let mut gradient = vec![0.0; net.params().len()];
            net.loss_and_gradient(&x, &y, &mut ws, &mut gradient);
            let h = 1e-5;
            for p in 0..gradient.len() {
                let original = net.params()[p];
                net.params_mut()[p] = original + h;
                let up = net.loss(&x, &y, &mut ws);
                net.params_mut()[p] = original - h;
                let down = net.loss(&x, &y, &mut ws);
                net.params_mut()[p] = original;
                let numeric = (up - down) / (2.0 * h);
                // Truncation O(h²) ≈ 1e−10 and rounding ≈ 1e−16/h ≈ 1e−11.
                let tolerance = 1e-8 + 1e-6 * numeric.abs();
                prop_assert!(
                    (gradient[p] - numeric).abs() < tolerance,
                    "parameter {} of {:?}: backprop {} vs numeric {}", p, widths, gradient[p], numeric
                );
            }
        }
    }

    #[test]
    fn loss_and_gradient_reports_the_same_loss_as_loss() {
        let net = Mlp::new(&[4, 6, 2], 0.5, 5);
        let x = batch(1, 600, 4);
        let y = batch(2, 600, 2);
        let mut ws = Workspace::new(net.widths(), 600);
        let mut gradient = vec![0.0; net.params().len()];
        let a = net.loss_and_gradient(&x, &y, &mut ws, &mut gradient);
        let b = net.loss(&x, &y, &mut ws);
        assert!((a - b).abs() <= 1e-15 * a.abs());
    }
}
