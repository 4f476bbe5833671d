//! The shape of a run: what must be equal for runs to share a lane batch.

use crate::config::{
    ControllerConfig, DisturbanceConfig, FeedforwardKind, FuzzyConfig, FuzzyInput, FuzzyOutput,
    InitialConfig, MassChange, NnConfig, NominalConfig, PdConfig, PlantModel, ReferenceConfig,
    RobotConfig, RunConfig, SimConfig, TrainingConfig,
};

/// Which terms are on, the fuzzy structure and the plant equations. Runs of
/// one shape execute the same instructions step by step, whatever their
/// numbers (gains, η, ranges, robot and nominal parameters, mass change,
/// duration, Δt, initial offset, reference kind and parameters, torque limit).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaneShape {
    /// Plant equations (docs/model.md §3).
    pub plant: PlantModel,
    /// Feedforward term (docs/model.md §6); the timing is a number of the reference stream.
    pub feedforward: FeedforwardKind,
    /// PD on (docs/model.md §9).
    pub pd: bool,
    /// Per-wheel saturation on.
    pub torque_limit: bool,
    /// The fuzzy term with fixed antecedents, if on (docs/model.md §10).
    pub fuzzy: Option<FuzzyShape>,
}

/// The structure of a fixed-antecedent fuzzy term.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FuzzyShape {
    /// Inputs x_j in order.
    pub inputs: Vec<FuzzyInput>,
    /// ℓ labels per input.
    pub labels: usize,
    /// Torque or acceleration output.
    pub output: FuzzyOutput,
}

impl LaneShape {
    /// The shape of a run, or `None` when it needs the scalar path: learned
    /// antecedents (η_c > 0 or η_wd > 0; per-rule parameters). Whether
    /// trajectories are recorded is the caller's decision (the lanes record
    /// metrics only).
    ///
    /// Every field of every section is named here, with where the lanes
    /// take it from: a field added to a configuration struct does not
    /// compile until it is placed (a number each lane gathers in
    /// `Kernel::new`, part of the shape, or a reason for the scalar path).
    pub fn of(config: &RunConfig) -> Option<Self> {
        let RunConfig {
            robot,
            sim,
            reference,
            initial,
            disturbance,
            controller,
        } = config;
        // The plant: its equations are the shape; its numbers per lane.
        let RobotConfig {
            model,
            mass: _,
            inertia: _,
            half_tread: _,
            wheel_radius: _,
            offset: _,
            coulomb_friction: _,
            viscous_friction: _,
        } = robot;
        // Per lane: Δt, N and the threshold.
        let SimConfig {
            dt: _,
            duration: _,
            divergence_threshold: _,
        } = sim;
        // Any reference: each distinct stream is sampled by the scalar
        // loop's own window (`RefGroups`) and handed to its lanes.
        let _: &ReferenceConfig = reference;
        let InitialConfig {
            offset: _,
            velocity: _,
        } = initial;
        // k_c, the changed mass and inertia, per lane.
        let DisturbanceConfig { mass_change } = disturbance;
        if let Some(MassChange {
            at: _,
            factor: _,
            inertia_factor: _,
        }) = mass_change
        {}
        let ControllerConfig {
            nominal,
            known_friction: _,
            feedforward,
            // Part of the reference stream's key.
            feedforward_timing: _,
            pd,
            torque_limit,
            nn,
            fuzzy,
        } = controller;
        // The nominal model per lane (`MasterModel::nominal`).
        let NominalConfig {
            mass: _,
            inertia: _,
            half_tread: _,
            wheel_radius: _,
        } = nominal;
        // Gains per lane.
        if let Some(PdConfig { kp: _, kd: _ }) = pd {}
        // Training only: each lane is handed its trained network.
        let NnConfig {
            hidden: _,
            features: _,
            epochs: _,
            learning_rate: _,
            target_mse: _,
            init_range: _,
            seed: _,
            training:
                TrainingConfig {
                    duration: _,
                    right: _,
                    left: _,
                },
        } = &**nn;
        let fuzzy = match fuzzy {
            None => None,
            Some(FuzzyConfig {
                inputs,
                labels,
                // Per lane: E_j, η.
                range: _,
                output,
                eta: _,
                eta_center,
                eta_width,
                // Per lane: Δt^p and s (numbers of `FixedFuzzy`).
                jacobian_dt: _,
                length_unit: _,
            }) => {
                if *eta_center > 0.0 || *eta_width > 0.0 {
                    return None;
                }
                Some(FuzzyShape {
                    inputs: inputs.clone(),
                    labels: *labels,
                    output: *output,
                })
            }
        };
        Some(Self {
            plant: *model,
            feedforward: *feedforward,
            pd: pd.is_some(),
            torque_limit: torque_limit.is_some(),
            fuzzy,
        })
    }
}
