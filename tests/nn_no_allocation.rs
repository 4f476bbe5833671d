//! The NN feedforward allocates nothing per step: the network's forward pass
//! uses the caller's scratch (SPEC §7; issue 3 "allocation-free forward pass").

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;

use nalgebra::Vector2;
use neurointerface::config::RunConfig;
use neurointerface::control::InverseModel;
use neurointerface::control::nn::train;
use neurointerface::sim::simulate;

struct Counting;

thread_local! {
    /// This thread's allocations only: the test harness's own threads may
    /// allocate at any time (seen under load: 4 allocations at random).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const YAML: &str = "controller:\n  feedforward: nn\n  pd: {}\n  nn: {hidden: [8, 6], epochs: 50, training: {duration: 10.0}}\n";

#[test]
fn nn_feedforward_loop_and_forward_pass_allocate_nothing_per_step() {
    let config = RunConfig::from_yaml_str(YAML, "test").unwrap();
    let network: Arc<dyn InverseModel> = Arc::new(train(&config).unwrap());

    let mut scratch = vec![0.0; network.scratch_len()];
    let before = ALLOCATIONS.with(Cell::get);
    let mut total = Vector2::zeros();
    for k in 0..1000 {
        let v = 0.3 + 1e-4 * k as f64;
        total += network.torque(
            &Vector2::new(v, 0.1),
            &Vector2::new(v - 1e-3, 0.1),
            &mut scratch,
        );
    }
    assert_eq!(ALLOCATIONS.with(Cell::get), before, "torque() allocated");
    assert!(total.iter().all(|t| t.is_finite()));

    let allocations_for = |duration: f64| {
        let mut c = config.clone();
        c.sim.duration = duration;
        let before = ALLOCATIONS.with(Cell::get);
        simulate(&c, Some(network.clone()), &mut ()).unwrap();
        ALLOCATIONS.with(Cell::get) - before
    };
    assert_eq!(
        allocations_for(2.0),
        allocations_for(20.0),
        "allocations grew with the steps"
    );
}
