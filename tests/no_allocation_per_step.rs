//! The per-step loop allocates nothing: a run of 10× the steps makes exactly
//! as many heap allocations as a short one (a counting global allocator).

mod common;

use neurointerface::config::RunConfig;
use neurointerface::sim::simulate;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

fn allocations_for(yaml: &str, duration: f64) -> usize {
    let mut config = RunConfig::from_yaml_str(yaml, "test").unwrap().into_inner();
    config.sim.duration = duration;
    let config = config.validate().unwrap();
    let before = common::allocations();
    simulate(&config, None, &mut ()).unwrap();
    common::allocations() - before
}

// The count is this thread's own (`common::Counting`): `simulate` runs here.
#[test]
fn the_loop_allocates_nothing_per_step_for_pd_and_fuzzy_stacks() {
    for yaml in [
        "controller: {pd: {}, torque_limit: 1.0}\ndisturbance: {mass_change: {at: 1.0, factor: 2.0}}",
        "controller: {pd: {}, fuzzy: {labels: 5, eta: 1.0}}",
        "controller: {pd: {}, fuzzy: {inputs: [e_long, e_lat, de_theta], output: acceleration, eta: 1.0, eta_center: 0.1, eta_width: 0.1}}",
    ] {
        let short = allocations_for(yaml, 2.0);
        let long = allocations_for(yaml, 20.0);
        assert_eq!(
            short, long,
            "allocations grew with the number of steps: {yaml}"
        );
    }
}
