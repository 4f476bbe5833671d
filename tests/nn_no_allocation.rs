//! The NN feedforward allocates nothing per step: the network's forward pass
//! uses the caller's scratch (docs/model.md §7; issue 3 "allocation-free forward pass").

mod common;

use std::sync::Arc;

use nalgebra::Vector2;
use neurointerface::config::RunConfig;
use neurointerface::control::InverseModel;
use neurointerface::control::nn::train;
use neurointerface::sim::simulate;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

const YAML: &str = "controller:\n  feedforward: nn\n  pd: {}\n  nn: {hidden: [8, 6], epochs: 50, training: {duration: 10.0}}\n";

#[test]
fn nn_feedforward_loop_and_forward_pass_allocate_nothing_per_step() {
    let config = RunConfig::from_yaml_str(YAML, "test").unwrap();
    let network: Arc<dyn InverseModel> = Arc::new(train(&config).unwrap());

    let mut scratch = vec![0.0; network.scratch_len()];
    let before = common::allocations();
    let mut total = Vector2::zeros();
    for k in 0..1000 {
        let v = 0.3 + 1e-4 * k as f64;
        total += network.torque(
            &Vector2::new(v, 0.1),
            &Vector2::new(v - 1e-3, 0.1),
            &mut scratch,
        );
    }
    assert_eq!(common::allocations(), before, "torque() allocated");
    assert!(total.iter().all(|t| t.is_finite()));

    let allocations_for = |duration: f64| {
        let mut c = config.clone().into_inner();
        c.sim.duration = duration;
        let c = c.validate().unwrap();
        let before = common::allocations();
        simulate(&c, Some(network.clone()), &mut ()).unwrap();
        common::allocations() - before
    };
    assert_eq!(
        allocations_for(2.0),
        allocations_for(20.0),
        "allocations grew with the steps"
    );
}
