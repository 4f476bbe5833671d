//! CMA-ES: the (μ/μ_W, λ) covariance matrix adaptation evolution strategy
//! with rank-one and rank-μ covariance updates and cumulative step-size
//! adaptation, restricted to the unit box `[0, 1]^d` by a mirror map.
//!
//! The algorithm and all default parameters follow N. Hansen, "The CMA
//! Evolution Strategy: A Tutorial", arXiv:1604.00772, 2016: Appendix A
//! ("Algorithm Summary", equations (38)–(47)) and Table 1 (default strategy
//! parameters, equations (48)–(58)), including the negative ("active")
//! recombination weights of Table 1 for the covariance update. Equation
//! numbers in the comments below refer to that tutorial.
//!
//! The search runs over an unbounded genotype `x ∈ R^d`. Each genotype is
//! shown to the caller as the phenotype `y = reflect(x) ∈ [0, 1]^d`
//! ([`reflect`]: a mirror map with period 2), so every point handed out lies
//! in the box while the strategy itself never sees a bound.
//!
//! Usage is ask-and-tell: [`CmaEs::ask`] returns λ points, the caller
//! evaluates them (lower is better) and passes the values, in the same
//! order, to [`CmaEs::tell`]. All randomness comes from a
//! `ChaCha20Rng` seeded with the seed given to [`CmaEs::new`], so a run is
//! reproducible bit for bit on a given platform.

use std::cmp::Ordering;
use std::error::Error;
use std::fmt;

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// Natural logarithm: the portable one, so a seed gives the same candidates on every platform.
fn ln(x: f64) -> f64 {
    crate::stats::portable::ln(x)
}

/// Cosine of an angle in radians (portable, as `ln`).
fn cos(x: f64) -> f64 {
    crate::math::cos(x)
}

/// Exponential function (portable, as `ln`).
fn exp(x: f64) -> f64 {
    crate::math::exp(x)
}

/// `x²`, by one multiplication (exact to IEEE rounding on every platform).
fn square(x: f64) -> f64 {
    x * x
}

/// `α_cov` of Table 1, equations (57) and (58).
const ALPHA_COV: f64 = 2.0;

/// Eigenvalues of `C` below this fraction of the largest one are raised to
/// it, so that `C^{-1/2}` stays finite (a numerical safeguard; not in the
/// tutorial, and inactive in well-conditioned runs).
const EIGENVALUE_FLOOR_RATIO: f64 = 1e-20;

/// `2^-53`: converts the top 53 bits of a random `u64` into `[0, 1)`.
const UNIT_53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// Errors reported for bad arguments or misuse of the ask-and-tell protocol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CmaEsError {
    /// `dims` was 0; at least one dimension is required.
    ZeroDims,
    /// `initial_mean` did not have `dims` entries.
    MeanLength {
        /// The number of dimensions.
        expected: usize,
        /// The length of `initial_mean`.
        got: usize,
    },
    /// An entry of `initial_mean` was not a finite number in `[0, 1]`.
    MeanOutOfBox {
        /// Index of the offending coordinate.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `initial_sigma` was not a finite number greater than 0.
    InvalidSigma(f64),
    /// `population` was below 2.
    PopulationTooSmall(usize),
    /// [`CmaEs::tell`] was called without a preceding [`CmaEs::ask`] whose
    /// points are still waiting for their fitness.
    NoPendingAsk,
    /// [`CmaEs::tell`] got a number of fitness values different from the
    /// number of points of the last ask.
    FitnessLength {
        /// The population size λ.
        expected: usize,
        /// The number of fitness values given.
        got: usize,
    },
    /// A fitness value was NaN (`+inf` is allowed and ranks last).
    NanFitness {
        /// Index of the NaN value in the slice given to [`CmaEs::tell`].
        index: usize,
    },
}

impl fmt::Display for CmaEsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CmaEsError::ZeroDims => write!(f, "CMA-ES needs at least one dimension"),
            CmaEsError::MeanLength { expected, got } => {
                write!(f, "initial mean has {got} coordinates, expected {expected}")
            }
            CmaEsError::MeanOutOfBox { index, value } => write!(
                f,
                "initial mean coordinate {index} is {value}, expected a number in [0, 1]"
            ),
            CmaEsError::InvalidSigma(sigma) => write!(
                f,
                "initial sigma is {sigma}, expected a finite number greater than 0"
            ),
            CmaEsError::PopulationTooSmall(lambda) => {
                write!(f, "population size is {lambda}, expected at least 2")
            }
            CmaEsError::NoPendingAsk => write!(f, "tell called without a pending ask"),
            CmaEsError::FitnessLength { expected, got } => write!(
                f,
                "tell got {got} fitness values, expected {expected} (one per asked point)"
            ),
            CmaEsError::NanFitness { index } => write!(f, "fitness value {index} is NaN"),
        }
    }
}

impl Error for CmaEsError {}

/// The mirror map from genotype to phenotype: folds the real line onto
/// `[0, 1]` with period 2, `r = x mod 2 ∈ [0, 2)`, `y = r` if `r <= 1`, else
/// `2 − r`. For example `−0.25 → 0.25`, `1.25 → 0.75`, `2.5 → 0.5`.
/// A non-finite `x` gives NaN.
pub fn reflect(x: f64) -> f64 {
    let r = x.rem_euclid(2.0);
    if r <= 1.0 { r } else { 2.0 - r }
}

/// Default population size λ = 4 + ⌊3 ln d⌋ (Table 1, equation (48)), for
/// example 4 for d = 1, 6 for d = 2, 9 for d = 6, 14 for d = 32.
/// Returns 4 for `dims == 0`.
pub fn default_population(dims: usize) -> usize {
    if dims <= 1 {
        return 4;
    }
    4 + (3.0 * ln(dims as f64)).floor() as usize
}

/// Strategy parameters of Table 1, fixed by `d` and λ.
#[derive(Debug, Clone)]
struct StrategyParameters {
    /// Population size λ.
    lambda: usize,
    /// Number of parents μ = ⌊λ/2⌋ (those with positive weights).
    mu: usize,
    /// Recombination weights `w_1 .. w_λ`, equation (53): the first μ
    /// positive and summing to 1, the rest non-positive.
    weights: Vec<f64>,
    /// Variance-effective selection mass μ_eff of the positive weights.
    mu_eff: f64,
    /// Learning rate of the mean, c_m = 1, equation (54).
    c_m: f64,
    /// Cumulation constant of the step-size path, equation (55).
    c_sigma: f64,
    /// Step-size damping d_σ, equation (55).
    d_sigma: f64,
    /// Cumulation constant of the rank-one path, equation (56).
    c_c: f64,
    /// Rank-one learning rate c_1, equation (57).
    c_1: f64,
    /// Rank-μ learning rate c_μ, equation (58).
    c_mu: f64,
    /// E‖N(0, I)‖ ≈ √d (1 − 1/(4d) + 1/(21 d²)) (tutorial, Appendix A).
    expected_norm: f64,
}

impl StrategyParameters {
    /// Computes every default of Table 1 for dimension `dims` and
    /// population `lambda` (≥ 2).
    fn new(dims: usize, lambda: usize) -> StrategyParameters {
        let n = dims as f64;
        let mu = lambda / 2;
        let raw = raw_weights(lambda);
        let mu_eff = selection_mass(&raw[..mu]);
        let mu_eff_minus = selection_mass(&raw[mu..]);
        let c_sigma = (mu_eff + 2.0) / (n + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / n) / (n + 4.0 + 2.0 * mu_eff / n);
        let c_1 = ALPHA_COV / (square(n + 1.3) + mu_eff);
        let c_mu = (1.0 - c_1).min(
            ALPHA_COV * (mu_eff - 2.0 + 1.0 / mu_eff)
                / (square(n + 2.0) + ALPHA_COV * mu_eff / 2.0),
        );
        let weights = final_weights(&raw, n, c_1, c_mu, mu_eff, mu_eff_minus);
        StrategyParameters {
            lambda,
            mu,
            weights,
            mu_eff,
            c_m: 1.0,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            expected_norm: expected_norm_of_standard_normal(n),
        }
    }
}

/// Preliminary weights `w'_i = ln((λ+1)/2) − ln i`, `i = 1..λ`, equation (49).
fn raw_weights(lambda: usize) -> Vec<f64> {
    let centre = ln((lambda as f64 + 1.0) / 2.0);
    (1..=lambda).map(|i| centre - ln(i as f64)).collect()
}

/// `(Σ w)^2 / Σ w^2`: μ_eff for the positive, μ_eff^- for the negative part.
fn selection_mass(weights: &[f64]) -> f64 {
    let sum: f64 = weights.iter().sum();
    let sum_of_squares: f64 = weights.iter().map(|w| w * w).sum();
    sum * sum / sum_of_squares
}

/// Normalised weights of equation (53): positive ones scaled to sum to 1,
/// negative ones scaled to sum to −min(α_μ^-, α_μeff^-, α_posdef^-) with
/// equations (50), (51) and (52).
fn final_weights(
    raw: &[f64],
    n: f64,
    c_1: f64,
    c_mu: f64,
    mu_eff: f64,
    mu_eff_minus: f64,
) -> Vec<f64> {
    let alpha_mu_minus = 1.0 + c_1 / c_mu;
    let alpha_mu_eff_minus = 1.0 + 2.0 * mu_eff_minus / (mu_eff + 2.0);
    let alpha_posdef_minus = (1.0 - c_1 - c_mu) / (n * c_mu);
    let alpha_minus = alpha_mu_minus
        .min(alpha_mu_eff_minus)
        .min(alpha_posdef_minus);
    let positive_sum: f64 = raw.iter().filter(|&&w| w > 0.0).sum();
    let negative_sum: f64 = raw.iter().filter(|&&w| w < 0.0).map(|w| -w).sum();
    raw.iter()
        .map(|&w| {
            if w >= 0.0 {
                w / positive_sum
            } else {
                alpha_minus * w / negative_sum
            }
        })
        .collect()
}

/// E‖N(0, I)‖ ≈ √n (1 − 1/(4n) + 1/(21 n²)) (tutorial, Appendix A).
fn expected_norm_of_standard_normal(n: f64) -> f64 {
    n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n))
}

/// `C = B D² Bᵀ` and derived matrices, recomputed after every update.
#[derive(Debug, Clone)]
struct Decomposition {
    /// Orthonormal eigenvectors of `C`, as columns.
    basis: DMatrix<f64>,
    /// Square roots of the eigenvalues of `C` (standard deviations along the
    /// principal axes).
    axis_lengths: DVector<f64>,
    /// `C^{-1/2} = B D^{-1} Bᵀ`.
    inverse_sqrt: DMatrix<f64>,
}

impl Decomposition {
    /// Eigendecomposition of the symmetric part of `cov`.
    fn of(cov: &DMatrix<f64>) -> Decomposition {
        let symmetric = (cov + cov.transpose()) * 0.5;
        let eigen = SymmetricEigen::new(symmetric);
        let largest = eigen.eigenvalues.max();
        let floor = (largest * EIGENVALUE_FLOOR_RATIO).max(f64::MIN_POSITIVE);
        let axis_lengths = eigen.eigenvalues.map(|e| e.max(floor).sqrt());
        let inverse_axes = DMatrix::from_diagonal(&axis_lengths.map(|d| 1.0 / d));
        let inverse_sqrt = &eigen.eigenvectors * inverse_axes * eigen.eigenvectors.transpose();
        Decomposition {
            basis: eigen.eigenvectors,
            axis_lengths,
            inverse_sqrt,
        }
    }

    /// `y = B D z ~ N(0, C)` for `z ~ N(0, I)`, equation (39).
    fn correlate(&self, z: &DVector<f64>) -> DVector<f64> {
        &self.basis * z.component_mul(&self.axis_lengths)
    }
}

/// A CMA-ES optimiser over `[0, 1]^d` (see the module documentation).
#[derive(Debug, Clone)]
pub struct CmaEs {
    /// Table 1 parameters.
    params: StrategyParameters,
    /// Distribution mean `m` in genotype space.
    mean: DVector<f64>,
    /// Step size σ, in units of the box.
    sigma: f64,
    /// Covariance matrix `C`.
    cov: DMatrix<f64>,
    /// Eigendecomposition of `cov`.
    decomposition: Decomposition,
    /// Evolution path of the step size, `p_σ`.
    path_sigma: DVector<f64>,
    /// Evolution path of the covariance, `p_c`.
    path_cov: DVector<f64>,
    /// Number of completed generations (successful tells), g.
    generation: u64,
    /// `(1 − c_σ)^{2g}`, kept by repeated multiplication so that the h_σ
    /// test needs no `powf`.
    path_sigma_decay: f64,
    /// Source of all randomness.
    rng: ChaCha20Rng,
    /// Steps `y_k = (x_k − m) / σ` of the genotypes of the last ask, waiting
    /// for their fitness.
    pending_steps: Option<Vec<DVector<f64>>>,
}

impl CmaEs {
    /// Creates an optimiser.
    ///
    /// - `dims`: number of coordinates d ≥ 1.
    /// - `initial_mean`: starting mean, `dims` finite values in `[0, 1]`
    ///   (used directly as the initial genotype mean).
    /// - `initial_sigma`: initial step size σ > 0 in units of the box
    ///   (the box has side 1; 0.3 is a typical choice). `C` starts as `I`.
    /// - `population`: λ ≥ 2 points per generation; [`default_population`]
    ///   gives Hansen's default.
    /// - `seed`: seeds `ChaCha20Rng::seed_from_u64`, the only randomness.
    pub fn new(
        dims: usize,
        initial_mean: &[f64],
        initial_sigma: f64,
        population: usize,
        seed: u64,
    ) -> Result<CmaEs, CmaEsError> {
        check_arguments(dims, initial_mean, initial_sigma, population)?;
        let cov = DMatrix::identity(dims, dims);
        Ok(CmaEs {
            params: StrategyParameters::new(dims, population),
            mean: DVector::from_column_slice(initial_mean),
            sigma: initial_sigma,
            decomposition: Decomposition::of(&cov),
            cov,
            path_sigma: DVector::zeros(dims),
            path_cov: DVector::zeros(dims),
            generation: 0,
            path_sigma_decay: 1.0,
            rng: ChaCha20Rng::seed_from_u64(seed),
            pending_steps: None,
        })
    }

    /// Samples λ new points, equations (38)–(40), and returns their
    /// phenotypes, each a vector of `dims()` coordinates in `[0, 1]`.
    ///
    /// The genotypes are kept until [`CmaEs::tell`]; asking again before
    /// telling discards the previous points and samples new ones.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let steps: Vec<DVector<f64>> = (0..self.params.lambda)
            .map(|_| {
                let z = self.standard_normal_vector();
                self.decomposition.correlate(&z)
            })
            .collect();
        let phenotypes = steps.iter().map(|y| self.phenotype_of_step(y)).collect();
        self.pending_steps = Some(steps);
        phenotypes
    }

    /// Updates the distribution from the fitness of the points of the last
    /// [`CmaEs::ask`]: `fitness[k]` belongs to point `k` of that ask, lower
    /// is better, `+inf` is allowed (ranks last), NaN is refused. Equal
    /// values rank by index, so results are deterministic.
    ///
    /// On error nothing changes and the asked points stay pending (unless
    /// there were none).
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), CmaEsError> {
        let expected = match &self.pending_steps {
            None => return Err(CmaEsError::NoPendingAsk),
            Some(steps) => steps.len(),
        };
        check_fitness(fitness, expected)?;
        let steps = self.pending_steps.take().unwrap_or_default();
        let ranked: Vec<DVector<f64>> = rank_order(fitness)
            .into_iter()
            .map(|k| steps[k].clone())
            .collect();
        self.update(&ranked);
        Ok(())
    }

    /// Current distribution mean as a phenotype in `[0, 1]^d` (the mirror
    /// image of the genotype mean).
    #[cfg(test)]
    pub fn mean(&self) -> Vec<f64> {
        self.mean.iter().map(|&x| reflect(x)).collect()
    }

    /// Current step size σ, in units of the box (starts at `initial_sigma`).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Number of completed generations, i.e. successful calls of
    /// [`CmaEs::tell`] (starts at 0).
    #[cfg(test)]
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Number of coordinates d of every point.
    pub fn dims(&self) -> usize {
        self.mean.len()
    }

    /// Population size λ: the number of points returned by each ask.
    #[cfg(test)]
    pub fn population(&self) -> usize {
        self.params.lambda
    }

    /// Phenotype `reflect(m + σ y)` of a sampled step `y`, equation (40).
    fn phenotype_of_step(&self, step: &DVector<f64>) -> Vec<f64> {
        self.mean
            .iter()
            .zip(step.iter())
            .map(|(&m, &y)| reflect(m + self.sigma * y))
            .collect()
    }

    /// One generation's update from the steps `y_{1:λ} .. y_{λ:λ}`, sorted
    /// best first (Appendix A).
    fn update(&mut self, ranked: &[DVector<f64>]) {
        let p = &self.params;
        let weighted_step = weighted_parent_step(self.dims(), ranked, &p.weights[..p.mu]);
        // Equation (42): m ← m + c_m σ ⟨y⟩_w.
        self.mean += &weighted_step * (p.c_m * self.sigma);
        self.update_path_sigma(&weighted_step);
        let stalled = self.path_sigma_stalls();
        self.update_path_cov(&weighted_step, stalled);
        self.update_covariance(ranked, stalled);
        self.update_sigma();
        self.generation += 1;
        self.path_sigma_decay *= square(1.0 - self.params.c_sigma);
        self.decomposition = Decomposition::of(&self.cov);
    }

    /// Equation (43):
    /// `p_σ ← (1 − c_σ) p_σ + √(c_σ (2 − c_σ) μ_eff) C^{-1/2} ⟨y⟩_w`.
    fn update_path_sigma(&mut self, weighted_step: &DVector<f64>) {
        let p = &self.params;
        let gain = (p.c_sigma * (2.0 - p.c_sigma) * p.mu_eff).sqrt();
        let whitened = &self.decomposition.inverse_sqrt * weighted_step;
        self.path_sigma = &self.path_sigma * (1.0 - p.c_sigma) + whitened * gain;
    }

    /// `h_σ = 0` (the stall) when
    /// `‖p_σ‖ / √(1 − (1 − c_σ)^{2(g+1)}) ≥ (1.4 + 2/(n+1)) E‖N(0, I)‖`
    /// (the h_σ definition in Appendix A); returns true when stalled.
    fn path_sigma_stalls(&self) -> bool {
        let p = &self.params;
        let n = self.dims() as f64;
        // (1 − c_σ)^{2(g+1)} = (1 − c_σ)^{2g} (1 − c_σ)^2.
        let decay_after_this_generation = self.path_sigma_decay * square(1.0 - p.c_sigma);
        let bias_correction = (1.0 - decay_after_this_generation).sqrt();
        let threshold = (1.4 + 2.0 / (n + 1.0)) * p.expected_norm;
        self.path_sigma.norm() / bias_correction >= threshold
    }

    /// Equation (45):
    /// `p_c ← (1 − c_c) p_c + h_σ √(c_c (2 − c_c) μ_eff) ⟨y⟩_w`.
    fn update_path_cov(&mut self, weighted_step: &DVector<f64>, stalled: bool) {
        let p = &self.params;
        self.path_cov *= 1.0 - p.c_c;
        if !stalled {
            let gain = (p.c_c * (2.0 - p.c_c) * p.mu_eff).sqrt();
            self.path_cov += weighted_step * gain;
        }
    }

    /// Equations (46) and (47):
    /// `C ← (1 + c_1 δ(h_σ) − c_1 − c_μ Σ w_j) C + c_1 p_c p_cᵀ
    ///      + c_μ Σ_i w_i° y_{i:λ} y_{i:λ}ᵀ`,
    /// with `δ(h_σ) = (1 − h_σ) c_c (2 − c_c)`.
    fn update_covariance(&mut self, ranked: &[DVector<f64>], stalled: bool) {
        let p = &self.params;
        let stall_compensation = if stalled { p.c_c * (2.0 - p.c_c) } else { 0.0 };
        let weight_sum: f64 = p.weights.iter().sum();
        let decay = 1.0 + p.c_1 * stall_compensation - p.c_1 - p.c_mu * weight_sum;
        let rank_one = &self.path_cov * self.path_cov.transpose();
        let rank_mu = self.rank_mu_matrix(ranked);
        self.cov = &self.cov * decay + rank_one * p.c_1 + rank_mu * p.c_mu;
    }

    /// `Σ_i w_i° y_{i:λ} y_{i:λ}ᵀ` with the weights of equation (46):
    /// `w_i° = w_i` for `w_i ≥ 0`, else `w_i n / ‖C^{-1/2} y_{i:λ}‖²`.
    fn rank_mu_matrix(&self, ranked: &[DVector<f64>]) -> DMatrix<f64> {
        let n = self.dims() as f64;
        let mut sum = DMatrix::zeros(self.dims(), self.dims());
        for (y, &w) in ranked.iter().zip(&self.params.weights) {
            let adjusted = if w >= 0.0 {
                w
            } else {
                let whitened_sq = (&self.decomposition.inverse_sqrt * y).norm_squared();
                if whitened_sq > 0.0 {
                    w * n / whitened_sq
                } else {
                    0.0
                }
            };
            if adjusted != 0.0 {
                sum += y * y.transpose() * adjusted;
            }
        }
        sum
    }

    /// Equation (44): `σ ← σ exp((c_σ / d_σ) (‖p_σ‖ / E‖N(0, I)‖ − 1))`.
    fn update_sigma(&mut self) {
        let p = &self.params;
        let ratio = self.path_sigma.norm() / p.expected_norm;
        self.sigma *= exp((p.c_sigma / p.d_sigma) * (ratio - 1.0));
    }

    /// A vector of `dims()` independent standard normals, equation (38).
    fn standard_normal_vector(&mut self) -> DVector<f64> {
        let dims = self.dims();
        DVector::from_iterator(dims, (0..dims).map(|_| self.standard_normal()))
    }

    /// One standard normal by the Box–Muller transform,
    /// `√(−2 ln u_1) cos(2π u_2)`, with `u_1 ∈ (0, 1]` and `u_2 ∈ [0, 1)`
    /// from 53-bit uniforms; the sine partner is not used.
    fn standard_normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform_53();
        let u2 = self.uniform_53();
        (-2.0 * ln(u1)).sqrt() * cos(2.0 * std::f64::consts::PI * u2)
    }

    /// A uniform number in `[0, 1)` on the grid `k / 2^53`.
    fn uniform_53(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * UNIT_53
    }
}

/// Validates the arguments of [`CmaEs::new`].
fn check_arguments(
    dims: usize,
    initial_mean: &[f64],
    initial_sigma: f64,
    population: usize,
) -> Result<(), CmaEsError> {
    if dims == 0 {
        return Err(CmaEsError::ZeroDims);
    }
    if initial_mean.len() != dims {
        return Err(CmaEsError::MeanLength {
            expected: dims,
            got: initial_mean.len(),
        });
    }
    if let Some((index, &value)) = initial_mean
        .iter()
        .enumerate()
        .find(|&(_, &v)| !(0.0..=1.0).contains(&v))
    {
        return Err(CmaEsError::MeanOutOfBox { index, value });
    }
    if !(initial_sigma.is_finite() && initial_sigma > 0.0) {
        return Err(CmaEsError::InvalidSigma(initial_sigma));
    }
    if population < 2 {
        return Err(CmaEsError::PopulationTooSmall(population));
    }
    Ok(())
}

/// Validates the fitness values given to [`CmaEs::tell`].
fn check_fitness(fitness: &[f64], expected: usize) -> Result<(), CmaEsError> {
    if fitness.len() != expected {
        return Err(CmaEsError::FitnessLength {
            expected,
            got: fitness.len(),
        });
    }
    match fitness.iter().position(|f| f.is_nan()) {
        Some(index) => Err(CmaEsError::NanFitness { index }),
        None => Ok(()),
    }
}

/// Indices of `fitness` from best (lowest) to worst; equal values keep index
/// order. `fitness` must hold no NaN.
fn rank_order(fitness: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| {
        fitness[a]
            .partial_cmp(&fitness[b])
            .unwrap_or(Ordering::Equal)
            .then(a.cmp(&b))
    });
    order
}

/// Equation (41): `⟨y⟩_w = Σ_{i=1}^{μ} w_i y_{i:λ}` over the μ best steps.
fn weighted_parent_step(
    dims: usize,
    ranked: &[DVector<f64>],
    parent_weights: &[f64],
) -> DVector<f64> {
    let mut sum = DVector::zeros(dims);
    for (y, &w) in ranked.iter().zip(parent_weights) {
        sum += y * w;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeds each convergence test is run with. The generation bounds below
    /// hold for every one of them with a margin of roughly 1.5x over the
    /// worst measured count, so that swapping `ln`/`cos`/`exp` for other
    /// correctly-rounded-ish versions (which changes the random trajectory)
    /// should not break them.
    const SEEDS: std::ops::Range<u64> = 0..8;

    /// Runs until the best fitness of a generation is below `target`;
    /// returns the number of generations used, or `None` after `max_gens`.
    fn generations_to_reach(
        optimiser: &mut CmaEs,
        objective: impl Fn(&[f64]) -> f64,
        target: f64,
        max_gens: u64,
    ) -> Option<u64> {
        while optimiser.generation() < max_gens {
            let points = optimiser.ask();
            let fitness: Vec<f64> = points.iter().map(|y| objective(y)).collect();
            optimiser.tell(&fitness).expect("valid fitness");
            if fitness.iter().copied().fold(f64::INFINITY, f64::min) < target {
                return Some(optimiser.generation());
            }
        }
        None
    }

    fn sphere_at(centre: f64) -> impl Fn(&[f64]) -> f64 {
        move |y: &[f64]| y.iter().map(|v| (v - centre).powi(2)).sum()
    }

    /// 2-D Rosenbrock on `z = 4y − 2 ∈ [−2, 2]^2`; minimum 0 at `y = 0.75`.
    fn scaled_rosenbrock(y: &[f64]) -> f64 {
        let z: Vec<f64> = y.iter().map(|v| 4.0 * v - 2.0).collect();
        100.0 * (z[1] - z[0] * z[0]).powi(2) + (1.0 - z[0]).powi(2)
    }

    fn optimiser(dims: usize, mean: &[f64], seed: u64) -> CmaEs {
        CmaEs::new(dims, mean, 0.3, default_population(dims), seed).expect("valid arguments")
    }

    #[test]
    fn sphere_in_two_dimensions_converges() {
        // Measured over seeds 0..20: 38..=76 generations (λ = 6).
        for seed in SEEDS {
            let mut cma = optimiser(2, &[0.8, 0.1], seed);
            let used = generations_to_reach(&mut cma, sphere_at(0.3), 1e-10, 120);
            assert!(
                used.is_some(),
                "seed {seed}: no f < 1e-10 in 120 generations"
            );
        }
    }

    #[test]
    fn sphere_in_six_dimensions_converges() {
        // Measured over seeds 0..20: 97..=127 generations (λ = 9).
        for seed in SEEDS {
            let mut cma = optimiser(6, &[0.8, 0.1, 0.5, 0.9, 0.2, 0.6], seed);
            let used = generations_to_reach(&mut cma, sphere_at(0.3), 1e-10, 180);
            assert!(
                used.is_some(),
                "seed {seed}: no f < 1e-10 in 180 generations"
            );
        }
    }

    #[test]
    fn optimum_near_the_lower_bound_is_reached() {
        // Optimum at 0.02 in every coordinate, d = 3 (λ = 7).
        // Measured over seeds 0..20: 30..=58 generations.
        for seed in SEEDS {
            let mut cma = optimiser(3, &[0.5; 3], seed);
            let used = generations_to_reach(&mut cma, sphere_at(0.02), 1e-6, 90);
            assert!(used.is_some(), "seed {seed}: no f < 1e-6 in 90 generations");
            assert!(
                sphere_at(0.02)(&cma.mean()) < 1e-4,
                "seed {seed}: mean {:?}",
                cma.mean()
            );
        }
    }

    #[test]
    fn scaled_rosenbrock_is_solved() {
        // Measured over seeds 0..20: 70..=204 generations to f < 1e-10 (λ = 6).
        for seed in SEEDS {
            let mut cma = optimiser(2, &[0.2, 0.2], seed);
            let used = generations_to_reach(&mut cma, scaled_rosenbrock, 1e-10, 300);
            assert!(
                used.is_some(),
                "seed {seed}: no f < 1e-10 in 300 generations"
            );
            for m in cma.mean() {
                assert!(
                    (m - 0.75).abs() < 1e-4,
                    "seed {seed}: mean {:?}",
                    cma.mean()
                );
            }
        }
    }

    #[test]
    fn half_infinite_population_still_converges() {
        // Every odd-indexed point gets +inf, d = 4 (λ = 8).
        // Measured over seeds 0..20: 177..=457 generations (all four finite
        // points are parents, so selection is weak; compare ~80 without +inf).
        for seed in SEEDS {
            let mut cma = optimiser(4, &[0.8, 0.1, 0.5, 0.9], seed);
            let mut reached = false;
            while cma.generation() < 700 && !reached {
                let points = cma.ask();
                let fitness: Vec<f64> = points
                    .iter()
                    .enumerate()
                    .map(|(k, y)| {
                        if k % 2 == 1 {
                            f64::INFINITY
                        } else {
                            sphere_at(0.3)(y)
                        }
                    })
                    .collect();
                cma.tell(&fitness).expect("+inf is allowed");
                reached = fitness.iter().any(|&f| f < 1e-10);
            }
            assert!(reached, "seed {seed}: no f < 1e-10 in 700 generations");
        }
    }

    fn ask_sequence(seed: u64, generations: usize) -> Vec<Vec<u64>> {
        let mut cma = optimiser(3, &[0.4, 0.6, 0.5], seed);
        let mut bits = Vec::new();
        for _ in 0..generations {
            let points = cma.ask();
            let fitness: Vec<f64> = points.iter().map(|y| sphere_at(0.3)(y)).collect();
            cma.tell(&fitness).expect("valid fitness");
            bits.extend(
                points
                    .iter()
                    .map(|y| y.iter().map(|v| v.to_bits()).collect()),
            );
        }
        bits
    }

    #[test]
    fn same_seed_gives_bit_identical_asks() {
        assert_eq!(ask_sequence(17, 40), ask_sequence(17, 40));
    }

    #[test]
    fn different_seeds_give_different_asks() {
        assert_ne!(ask_sequence(17, 1), ask_sequence(18, 1));
    }

    #[test]
    fn asked_points_lie_in_the_box() {
        let mut cma = CmaEs::new(5, &[0.0, 1.0, 0.5, 0.01, 0.99], 4.0, 20, 3).expect("valid");
        assert_eq!(cma.population(), 20);
        for _ in 0..5 {
            let points = cma.ask();
            assert_eq!(points.len(), 20);
            for y in &points {
                assert_eq!(y.len(), 5);
                assert!(y.iter().all(|v| (0.0..=1.0).contains(v)), "{y:?}");
            }
            let fitness: Vec<f64> = points.iter().map(|y| sphere_at(0.5)(y)).collect();
            cma.tell(&fitness).expect("valid fitness");
        }
        assert!(cma.mean().iter().all(|v| (0.0..=1.0).contains(v)));
    }

    #[test]
    fn tell_refuses_nan_wrong_length_and_missing_ask() {
        let mut cma = optimiser(2, &[0.5, 0.5], 1);
        assert_eq!(cma.tell(&[0.0; 6]), Err(CmaEsError::NoPendingAsk));
        let points = cma.ask();
        assert_eq!(points.len(), 6);
        assert_eq!(
            cma.tell(&[0.0; 5]),
            Err(CmaEsError::FitnessLength {
                expected: 6,
                got: 5
            })
        );
        let with_nan = [1.0, 2.0, f64::NAN, 0.5, f64::INFINITY, 3.0];
        assert_eq!(
            cma.tell(&with_nan),
            Err(CmaEsError::NanFitness { index: 2 })
        );
        assert_eq!(cma.generation(), 0, "a refused tell must not update");
        assert_eq!(cma.tell(&[1.0, 2.0, 0.0, 0.5, f64::INFINITY, 3.0]), Ok(()));
        assert_eq!(cma.generation(), 1);
        assert_eq!(cma.tell(&[0.0; 6]), Err(CmaEsError::NoPendingAsk));
    }

    #[test]
    fn constructor_refuses_bad_arguments() {
        let bad =
            |dims, mean: &[f64], sigma, lambda| CmaEs::new(dims, mean, sigma, lambda, 0).err();
        assert_eq!(bad(0, &[], 0.3, 4), Some(CmaEsError::ZeroDims));
        assert_eq!(
            bad(2, &[0.5], 0.3, 4),
            Some(CmaEsError::MeanLength {
                expected: 2,
                got: 1
            })
        );
        assert_eq!(
            bad(2, &[0.5, 1.5], 0.3, 4),
            Some(CmaEsError::MeanOutOfBox {
                index: 1,
                value: 1.5
            })
        );
        assert!(matches!(
            bad(1, &[f64::NAN], 0.3, 4),
            Some(CmaEsError::MeanOutOfBox { index: 0, .. })
        ));
        assert_eq!(bad(1, &[0.5], 0.0, 4), Some(CmaEsError::InvalidSigma(0.0)));
        assert_eq!(
            bad(1, &[0.5], f64::INFINITY, 4),
            Some(CmaEsError::InvalidSigma(f64::INFINITY))
        );
        assert_eq!(
            bad(1, &[0.5], 0.3, 1),
            Some(CmaEsError::PopulationTooSmall(1))
        );
        assert!(CmaEs::new(1, &[0.5], 0.3, 2, 0).is_ok());
    }

    #[test]
    fn mirror_map_hand_values() {
        let cases = [
            (-0.25, 0.25),
            (1.25, 0.75),
            (2.5, 0.5),
            (3.9, 0.1),
            (0.0, 0.0),
            (1.0, 1.0),
            (0.4, 0.4),
            (-1.5, 0.5),
        ];
        for (x, y) in cases {
            assert!(
                (reflect(x) - y).abs() < 1e-12,
                "reflect({x}) = {}",
                reflect(x)
            );
        }
    }

    #[test]
    fn default_population_follows_table_1() {
        assert_eq!(default_population(1), 4);
        assert_eq!(default_population(2), 6);
        assert_eq!(default_population(3), 7);
        assert_eq!(default_population(6), 9);
        assert_eq!(default_population(10), 10);
        assert_eq!(default_population(32), 14);
    }

    #[test]
    fn strategy_parameters_match_table_1() {
        // Values for d = 2, λ = 6 from Table 1's formulas evaluated in
        // Python (float64); they agree with pycma's defaults.
        let p = StrategyParameters::new(2, 6);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-14;
        assert_eq!(p.mu, 3);
        assert!(close(p.mu_eff, 2.0286114646100617));
        assert!(close(p.c_sigma, 0.44620498737831715));
        assert!(close(p.d_sigma, 1.4462049873783172));
        assert!(close(p.c_c, 0.6245545390268264));
        assert!(close(p.c_1, 0.1548153998964136));
        assert!(close(p.c_mu, 0.057859085071916304));
        let expected_weights = [
            0.6370425712412168,
            0.28457025743803294,
            0.07838717132075033,
            -0.28638378259655295,
            -0.7649580940851275,
            -1.1559817781589212,
        ];
        for (w, e) in p.weights.iter().zip(expected_weights) {
            assert!(close(*w, e), "{w} != {e}");
        }
    }

    #[test]
    fn ties_rank_by_index_and_infinity_last() {
        assert_eq!(
            rank_order(&[1.0, f64::INFINITY, 0.0, 1.0, 0.0]),
            vec![2, 4, 0, 3, 1]
        );
    }

    #[test]
    fn box_muller_normals_have_unit_moments() {
        let mut cma = optimiser(1, &[0.5], 99);
        let samples: Vec<f64> = (0..20_000).map(|_| cma.standard_normal()).collect();
        let mean = samples.iter().sum::<f64>() / samples.len() as f64;
        let var = samples.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / samples.len() as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
    }
}
