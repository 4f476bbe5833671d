//! The multilayer perceptron of docs/model.md §7: tanh hidden layers, a linear output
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

use crate::math;

/// Samples processed together by the batched kernels: a multiple of
/// [`LANES`], small enough that a block of every layer's activations and
/// deltas (128 × 20 × 8 B = 20 kB each for the default network) stays in cache.
const CHUNK: usize = 128;

/// A fully connected network `widths[0] → … → widths[L]`, tanh on every
/// hidden layer, identity on the last.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Mlp {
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
pub(crate) fn parameter_count(widths: &[usize]) -> usize {
    widths.windows(2).map(|w| w[1] * w[0] + w[1]).sum()
}

impl Mlp {
    /// Every weight and bias uniform in [−a, a] (docs/model.md §7, paper §V "uniform
    /// random numbers"), drawn in parameter order from ChaCha8 seeded by
    /// `seed`: u = (next_u64 >> 11) · 2⁻⁵³ ∈ [0, 1), p = a (2u − 1).
    /// The mapping is written out here so that it never depends on a
    /// library's choice of float sampling.
    pub(crate) fn new(widths: &[usize], init_range: f64, seed: u64) -> Self {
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
    pub(crate) fn from_parts(widths: Vec<usize>, params: Vec<f64>) -> Option<Self> {
        let ok = widths.len() >= 2
            && widths.iter().all(|&w| w > 0)
            && params.len() == parameter_count(&widths);
        ok.then_some(Self { widths, params })
    }

    /// Layer widths, inputs first.
    pub(crate) fn widths(&self) -> &[usize] {
        &self.widths
    }

    /// The flat parameter vector (layout in the module docs).
    pub(crate) fn params(&self) -> &[f64] {
        &self.params
    }

    /// Mutable parameters, for the optimiser.
    pub(crate) fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// Scratch length the single-sample [`Mlp::forward_one`] needs: two
    /// buffers of the widest layer.
    pub(crate) fn scratch_len(&self) -> usize {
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
    pub(crate) fn forward_one(&self, input: &[f64], scratch: &mut [f64], output: &mut [f64]) {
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
    pub(crate) fn forward_batch(&self, x: &DMatrix<f64>, ws: &mut Workspace) {
        ws.ensure(&self.widths, x.nrows());
        let n = x.nrows();
        let last = self.widths.len() - 2;
        for (l, layer) in self.layers().enumerate() {
            let w = &self.params[layer.weights..layer.biases];
            let b = &self.params[layer.biases..layer.biases + layer.n_out];
            let (before, after) = ws.activations.split_at_mut(l);
            let input = if l == 0 {
                x.as_slice()
            } else {
                before[l - 1].as_slice()
            };
            let output = after[0].as_mut_slice();
            let mut start = 0;
            while start < n {
                let len = CHUNK.min(n - start);
                forward_block(
                    w,
                    b,
                    layer.n_in,
                    (&input[start..], n),
                    (&mut output[start..], n),
                    len,
                    l != last,
                );
                start += len;
            }
        }
    }

    /// Mean squared error over every sample and output,
    /// L = Σ_s Σ_o (ŷ_so − y_so)² / (n · n_out), and its gradient with
    /// respect to every parameter (backpropagation) written to `gradient`.
    ///
    /// One fused pass, block by block of 128 samples (forward, then
    /// backward, while the block is in cache). Every gradient entry is a
    /// sum over samples with sample s added to lane s mod 8 of its own
    /// accumulator, the lanes combined in a fixed tree at the end: the same
    /// order whatever the CPU. It runs with AVX-512 or AVX2 instructions
    /// when the CPU has them (never FMA, so every operation rounds as in
    /// the portable build and the result is bit-identical).
    pub(crate) fn loss_and_gradient(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        ws: &mut Workspace,
        gradient: &mut [f64],
    ) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F (checked on the line above).
                return unsafe { self.loss_and_gradient_avx512(x, y, ws, gradient) };
            }
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked on the line above).
                return unsafe { self.loss_and_gradient_avx2(x, y, ws, gradient) };
            }
        }
        self.fused_loss_and_gradient(x, y, ws, gradient)
    }

    /// [`Mlp::loss_and_gradient`] compiled for AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn loss_and_gradient_avx512(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        ws: &mut Workspace,
        gradient: &mut [f64],
    ) -> f64 {
        self.fused_loss_and_gradient(x, y, ws, gradient)
    }

    /// [`Mlp::loss_and_gradient`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn loss_and_gradient_avx2(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        ws: &mut Workspace,
        gradient: &mut [f64],
    ) -> f64 {
        self.fused_loss_and_gradient(x, y, ws, gradient)
    }

    /// The portable body of [`Mlp::loss_and_gradient`] (public to the
    /// crate so that tests can compare it with the dispatched versions).
    #[inline(always)]
    pub(crate) fn fused_loss_and_gradient(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        ws: &mut Workspace,
        gradient: &mut [f64],
    ) -> f64 {
        let depth = self.widths.len() - 1;
        let n = x.nrows();
        let n_out = y.ncols();
        ws.ensure_blocks(&self.widths, self.params.len());
        let Workspace {
            block_activations: acts,
            block_deltas: deltas,
            lanes,
            ..
        } = ws;
        lanes.fill(0.0);
        // ∂L/∂ŷ = 2(ŷ − y)/(n n_out), the output layer's δ (it is linear).
        let scale = 2.0 / (n * n_out) as f64;
        let mut loss_sum = 0.0;
        let (xs, ys) = (x.as_slice(), y.as_slice());
        let mut start = 0;
        while start < n {
            let len = CHUNK.min(n - start);
            let mut layers = self.layers();
            // Forward through the block.
            for l in 0..depth {
                let layer = layers.next().expect("one slice per layer");
                let w = &self.params[layer.weights..layer.biases];
                let b = &self.params[layer.biases..layer.biases + layer.n_out];
                let (before, after) = acts.split_at_mut(l);
                let input = if l == 0 {
                    (&xs[start..], n)
                } else {
                    (&before[l - 1][..], CHUNK)
                };
                forward_block(
                    w,
                    b,
                    layer.n_in,
                    input,
                    (&mut after[0][..], CHUNK),
                    len,
                    l + 1 != depth,
                );
            }
            // Output error.
            {
                let out = &acts[depth - 1];
                let delta = &mut deltas[depth - 1];
                for o in 0..n_out {
                    for s in 0..len {
                        let r = out[o * CHUNK + s] - ys[o * n + start + s];
                        loss_sum += r * r;
                        delta[o * CHUNK + s] = scale * r;
                    }
                }
            }
            // Backward through the block.
            for l in (0..depth).rev() {
                let layer = self.layer(l);
                let (below, rest) = deltas.split_at_mut(l);
                let delta = &rest[0][..];
                let (input, stride): (&[f64], usize) = if l == 0 {
                    (&xs[start..], n)
                } else {
                    (&acts[l - 1][..], CHUNK)
                };
                // ∂L/∂W[u, i] = Σ_s δ_su a_si, ∂L/∂b_u = Σ_s δ_su.
                for u in 0..layer.n_out {
                    let du = &delta[u * CHUNK..u * CHUNK + len];
                    for i in 0..layer.n_in {
                        let p = layer.weights + u * layer.n_in + i;
                        let ai = &input[i * stride..i * stride + len];
                        accumulate_dot(lane_block(lanes, p), du, ai);
                    }
                    accumulate_sum(lane_block(lanes, layer.biases + u), du);
                }
                if l > 0 {
                    // δ_{l−1} = (δ_l W_l) ⊙ (1 − a²), tanh' = 1 − tanh².
                    let w = &self.params[layer.weights..layer.biases];
                    backward_block(
                        w,
                        layer.n_out,
                        layer.n_in,
                        delta,
                        input,
                        &mut below[l - 1][..],
                        len,
                    );
                }
            }
            start += len;
        }
        for (p, g) in gradient.iter_mut().enumerate() {
            *g = combine(lane_block(lanes, p));
        }
        loss_sum / (n * n_out) as f64
    }

    /// Mean squared error of the batch without the gradient.
    pub(crate) fn loss(&self, x: &DMatrix<f64>, y: &DMatrix<f64>, ws: &mut Workspace) -> f64 {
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

/// The eight lane accumulators of parameter `p`.
#[inline(always)]
fn lane_block(lanes: &mut [f64], p: usize) -> &mut [f64; LANES] {
    (&mut lanes[p * LANES..(p + 1) * LANES])
        .try_into()
        .expect("a block of LANES accumulators")
}

/// Preallocated matrices, reused every epoch (no allocation in the
/// training loop).
#[derive(Debug, Clone, Default)]
pub(crate) struct Workspace {
    /// Outputs of each layer for the whole batch (samples × widths[l+1]),
    /// for [`Mlp::forward_batch`].
    activations: Vec<DMatrix<f64>>,
    /// One block of [`CHUNK`] samples of each layer's outputs, column-major.
    block_activations: Vec<Vec<f64>>,
    /// ∂L/∂z of one block, same shapes.
    block_deltas: Vec<Vec<f64>>,
    /// [`LANES`] partial sums per parameter.
    lanes: Vec<f64>,
}

impl Workspace {
    /// Matrices for `samples` rows of a network with these widths.
    pub(crate) fn new(widths: &[usize], samples: usize) -> Self {
        let mut ws = Self::default();
        ws.ensure(widths, samples);
        ws.ensure_blocks(widths, parameter_count(widths));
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
        }
    }

    fn ensure_blocks(&mut self, widths: &[usize], parameters: usize) {
        let fits = self.block_activations.len() == widths.len() - 1
            && self
                .block_activations
                .iter()
                .zip(&widths[1..])
                .all(|(a, &w)| a.len() == CHUNK * w)
            && self.lanes.len() == parameters * LANES;
        if !fits {
            self.block_activations = widths[1..].iter().map(|&w| vec![0.0; CHUNK * w]).collect();
            self.block_deltas = self.block_activations.clone();
            self.lanes = vec![0.0; parameters * LANES];
        }
    }

    /// The network output of the last batched pass (samples × outputs).
    pub(crate) fn output(&self) -> &DMatrix<f64> {
        &self.activations[self.activations.len() - 1]
    }
}

/// One block of `len` samples of a layer: out[:, u] = act(b_u + Σ_i W[u, i] in[:, i]).
/// `input` and `output` are (slice starting at the block's first sample,
/// column stride). The sum is in the order b, then i = 0, 1, … .
#[inline(always)]
fn forward_block(
    w: &[f64],
    b: &[f64],
    n_in: usize,
    input: (&[f64], usize),
    output: (&mut [f64], usize),
    len: usize,
    hidden: bool,
) {
    let (input, in_stride) = input;
    let (output, out_stride) = output;
    for (u, &bias) in b.iter().enumerate() {
        let wu = &w[u * n_in..(u + 1) * n_in];
        let z = &mut output[u * out_stride..u * out_stride + len];
        // Eight samples at a time, their sums kept in registers.
        let mut s = 0;
        while s + LANES <= len {
            let mut acc = [bias; LANES];
            for (i, &weight) in wu.iter().enumerate() {
                let a: &[f64; LANES] = input[i * in_stride + s..i * in_stride + s + LANES]
                    .try_into()
                    .expect("LANES samples");
                for j in 0..LANES {
                    acc[j] += weight * a[j];
                }
            }
            z[s..s + LANES].copy_from_slice(&acc);
            s += LANES;
        }
        for t in s..len {
            let mut acc = bias;
            for (i, &weight) in wu.iter().enumerate() {
                acc += weight * input[i * in_stride + t];
            }
            z[t] = acc;
        }
        // tanh in its own loop over the block: the compiler interleaves
        // several vectors, hiding the latency of exp's polynomial and the division.
        if hidden {
            for v in z.iter_mut() {
                *v = math::tanh(*v);
            }
        }
    }
}

/// One block: below[:, i] = (Σ_u W[u, i] δ[:, u]) (1 − a[:, i]²); `delta`
/// and `below` have stride [`CHUNK`]; `activation` (stride [`CHUNK`]) is the
/// input of this layer, the tanh outputs of the layer below.
#[inline(always)]
fn backward_block(
    w: &[f64],
    n_out: usize,
    n_in: usize,
    delta: &[f64],
    activation: &[f64],
    below: &mut [f64],
    len: usize,
) {
    for i in 0..n_in {
        let d = &mut below[i * CHUNK..i * CHUNK + len];
        let a = &activation[i * CHUNK..i * CHUNK + len];
        let mut s = 0;
        while s + LANES <= len {
            let mut acc = [0.0; LANES];
            for u in 0..n_out {
                let weight = w[u * n_in + i];
                let du: &[f64; LANES] = delta[u * CHUNK + s..u * CHUNK + s + LANES]
                    .try_into()
                    .expect("LANES samples");
                for j in 0..LANES {
                    acc[j] += weight * du[j];
                }
            }
            for j in 0..LANES {
                d[s + j] = acc[j] * (1.0 - a[s + j] * a[s + j]);
            }
            s += LANES;
        }
        for t in s..len {
            let mut acc = 0.0;
            for u in 0..n_out {
                acc += w[u * n_in + i] * delta[u * CHUNK + t];
            }
            d[t] = acc * (1.0 - a[t] * a[t]);
        }
    }
}

/// acc[s mod 8] += a_s b_s over a block whose first sample index is a
/// multiple of 8 (blocks are [`CHUNK`] long, a multiple of [`LANES`]), so
/// that the lane of every sample is the same as in one unblocked pass.
#[inline(always)]
fn accumulate_dot(acc: &mut [f64; LANES], a: &[f64], b: &[f64]) {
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
}

/// acc[s mod 8] += a_s, like [`accumulate_dot`].
#[inline(always)]
fn accumulate_sum(acc: &mut [f64; LANES], a: &[f64]) {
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
}

/// Lanes of the fixed-order reductions below.
const LANES: usize = 8;

#[inline(always)]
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
        let mut acc = [0.0; LANES];
        accumulate_sum(&mut acc, &a);
        // Lane j holds j+1, j+9, j+17 (the last only for j < 3).
        assert_eq!(acc, [27.0, 30.0, 33.0, 16.0, 18.0, 20.0, 22.0, 24.0]);
        assert_eq!(combine(&acc), 190.0);
        let mut acc = [0.0; LANES];
        accumulate_dot(&mut acc, &a, &a);
        assert_eq!(combine(&acc), (1..=19).map(|i| (i * i) as f64).sum::<f64>());
    }

    #[test]
    fn dispatched_gradient_is_bit_identical_to_the_portable_one() {
        // Whatever instruction set the CPU offers, the gradient is the same.
        let net = Mlp::new(&[4, 20, 2], 0.5, 9);
        let x = batch(3, 1001, 4);
        let y = batch(4, 1001, 2);
        let mut ws = Workspace::new(net.widths(), 1001);
        let mut g1 = vec![0.0; net.params().len()];
        let mut g2 = g1.clone();
        let l1 = net.loss_and_gradient(&x, &y, &mut ws, &mut g1);
        let l2 = net.fused_loss_and_gradient(&x, &y, &mut ws, &mut g2);
        assert_eq!(l1.to_bits(), l2.to_bits());
        let bits = |g: &[f64]| g.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&g1), bits(&g2));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Backpropagation against central finite differences of the loss,
        /// for random shapes, weights and data (docs/model.md §7; issue 3).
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
            for (p, &analytic) in gradient.iter().enumerate() {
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
                    (analytic - numeric).abs() < tolerance,
                    "parameter {} of {:?}: backprop {} vs numeric {}", p, widths, analytic, numeric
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
        // Summed in another order (block by block): equal to rounding.
        assert!((a - b).abs() <= 1e-13 * a.abs());
    }
}
