//! Training of the inverse model (docs/model.md §7): standardise the data, then
//! full-batch Adam on the mean squared error until `nn.epochs` or
//! `nn.target_mse`.

use nalgebra::DMatrix;

use super::NnError;
use super::data::{self, Dataset, INPUTS, OUTPUTS};
use super::mlp::{Mlp, Workspace};
use super::network::{Standardiser, TrainedNetwork};
use crate::config::{FeedforwardKind, NnConfig, ValidRunConfig};
use crate::control::MasterModel;

/// Adam's β₁ (docs/model.md §7).
pub(crate) const BETA1: f64 = 0.9;
/// Adam's β₂ (docs/model.md §7).
pub(crate) const BETA2: f64 = 0.999;
/// Adam's ε (docs/model.md §7).
pub(crate) const EPSILON: f64 = 1e-8;

impl Standardiser {
    /// Column means and population standard deviations of `m`, summed in
    /// row order (deterministic). A constant column gets std 1.
    pub(crate) fn fit(m: &DMatrix<f64>) -> Self {
        let n = m.nrows() as f64;
        let (mut mean, mut std) = (Vec::new(), Vec::new());
        for column in m.column_iter() {
            let mu = column.iter().sum::<f64>() / n;
            let var = column.iter().map(|v| (v - mu) * (v - mu)).sum::<f64>() / n;
            let sigma = var.sqrt();
            mean.push(mu);
            std.push(if sigma.is_finite() && sigma > 0.0 {
                sigma
            } else {
                1.0
            });
        }
        Self { mean, std }
    }

    /// (x − mean)/std, column by column.
    pub(crate) fn apply(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = m.clone();
        for (j, mut column) in out.column_iter_mut().enumerate() {
            for v in column.iter_mut() {
                *v = (*v - self.mean[j]) / self.std[j];
            }
        }
        out
    }
}

/// Train the network `config.controller.nn` describes for this robot and Δt
/// (no cache; see [`super::load_or_train`]), on data of the master model
/// with the robot's true parameters (docs/model.md §7). The configuration must have
/// `feedforward: nn`, else [`NnError::NotNn`].
pub fn train(config: &ValidRunConfig) -> Result<TrainedNetwork, NnError> {
    if config.controller.feedforward != FeedforwardKind::Nn {
        return Err(NnError::NotNn);
    }
    train_on(
        &config.controller.nn,
        &MasterModel::true_robot(config),
        config.sim.dt,
    )
}

/// Root mean squared error [N m] of the de-standardised outputs of the last
/// batched pass against the targets, over every sample and both wheels.
fn rmse(
    mlp: &Mlp,
    x: &DMatrix<f64>,
    targets: &DMatrix<f64>,
    scaling: &Standardiser,
    ws: &mut Workspace,
) -> f64 {
    mlp.forward_batch(x, ws);
    let out = ws.output();
    let mut sum = 0.0;
    for j in 0..OUTPUTS {
        for s in 0..targets.nrows() {
            let tau = out[(s, j)] * scaling.std[j] + scaling.mean[j];
            let r = tau - targets[(s, j)];
            sum += r * r;
        }
    }
    (sum / (targets.len() as f64)).sqrt()
}

/// Train on the data of `truth` (docs/model.md §7) with the settings of `nn`
/// (validated, as part of a [`ValidRunConfig`]).
pub(crate) fn train_on(
    nn: &NnConfig,
    truth: &MasterModel,
    dt: f64,
) -> Result<TrainedNetwork, NnError> {
    let training: Dataset = data::generate(&nn.training, truth, dt, nn.features, 0.0);
    let validation: Dataset = data::generate(
        &nn.training,
        truth,
        dt,
        nn.features,
        std::f64::consts::FRAC_PI_2,
    );
    let input_scaling = Standardiser::fit(&training.inputs);
    let target_scaling = Standardiser::fit(&training.targets);
    let x = input_scaling.apply(&training.inputs);
    let y = target_scaling.apply(&training.targets);

    let mut widths = Vec::with_capacity(nn.hidden.len() + 2);
    widths.push(INPUTS);
    widths.extend_from_slice(&nn.hidden);
    widths.push(OUTPUTS);
    let mut mlp = Mlp::new(&widths, nn.init_range, nn.seed);
    let mut ws = Workspace::new(&widths, x.nrows());
    let count = mlp.params().len();
    let mut gradient = vec![0.0; count];
    let mut first_moment = vec![0.0; count];
    let mut second_moment = vec![0.0; count];
    // β^t as running products (exact order, no powi).
    let (mut beta1_t, mut beta2_t) = (1.0, 1.0);
    let mut epochs_run = 0;
    let mut stopped_early = false;
    let mut train_mse = f64::NAN;
    for epoch in 0..nn.epochs {
        let loss = mlp.loss_and_gradient(&x, &y, &mut ws, &mut gradient);
        if !loss.is_finite() {
            return Err(NnError::TrainingDiverged {
                epoch,
                loss,
                learning_rate: nn.learning_rate,
            });
        }
        train_mse = loss;
        // Paper: "a finite output error ends training" (docs/model.md §7).
        if loss < nn.target_mse {
            stopped_early = true;
            break;
        }
        beta1_t *= BETA1;
        beta2_t *= BETA2;
        let (c1, c2) = (1.0 - beta1_t, 1.0 - beta2_t);
        for (((p, g), m), v) in mlp
            .params_mut()
            .iter_mut()
            .zip(&gradient)
            .zip(first_moment.iter_mut())
            .zip(second_moment.iter_mut())
        {
            *m = BETA1 * *m + (1.0 - BETA1) * g;
            *v = BETA2 * *v + (1.0 - BETA2) * g * g;
            *p -= nn.learning_rate * (*m / c1) / ((*v / c2).sqrt() + EPSILON);
        }
        epochs_run += 1;
    }
    if !stopped_early {
        // The MSE of the weights after the last update.
        train_mse = mlp.loss(&x, &y, &mut ws);
        if !train_mse.is_finite() {
            return Err(NnError::TrainingDiverged {
                epoch: epochs_run,
                loss: train_mse,
                learning_rate: nn.learning_rate,
            });
        }
    }
    let train_rmse = rmse(&mlp, &x, &training.targets, &target_scaling, &mut ws);
    let xv = input_scaling.apply(&validation.inputs);
    let validation_rmse = rmse(&mlp, &xv, &validation.targets, &target_scaling, &mut ws);
    Ok(TrainedNetwork::new(
        nn.features,
        dt,
        mlp,
        input_scaling,
        target_scaling,
        epochs_run,
        stopped_early,
        train_mse,
        train_rmse,
        validation_rmse,
    ))
}
