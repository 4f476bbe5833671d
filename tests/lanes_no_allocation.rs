//! The lane kernel allocates nothing per step: a batch of runs 10× as long
//! makes exactly as many heap allocations as a short one (a counting
//! global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use neurointerface::config::RunConfig;
use neurointerface::internals::{LaneRun, simulate_batch};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // Only this thread's allocations: the test harness's own threads
        // may allocate at any time.
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_for(yaml: &str, duration: f64) -> usize {
    let mut configs: Vec<RunConfig> = (0..5)
        .map(|n| {
            let mut c = RunConfig::from_yaml_str(yaml, "test").unwrap().into_inner();
            c.sim.duration = duration * (1.0 + 0.1 * n as f64);
            c
        })
        .collect();
    // One lane diverges at once (its error is beyond the threshold from the start).
    configs[2].initial.offset = [5.0, 0.0, 0.0];
    configs[2].sim.divergence_threshold = 1.0;
    let configs: Vec<_> = configs.into_iter().map(|c| c.validate().unwrap()).collect();
    let runs: Vec<LaneRun<'_>> = configs
        .iter()
        .map(|config| LaneRun {
            config,
            network: None,
        })
        .collect();
    let before = ALLOCATIONS.with(Cell::get);
    for out in simulate_batch(&runs) {
        out.unwrap();
    }
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn the_lane_kernel_allocates_nothing_per_step() {
    for yaml in [
        "controller: {pd: {}, torque_limit: 1.0}\ndisturbance: {mass_change: {at: 1.0, factor: 2.0}}",
        "controller: {pd: {}, fuzzy: {labels: 5, eta: 1.0}}",
        "controller: {pd: {}, fuzzy: {inputs: [e_long, e_lat, de_theta], output: acceleration, labels: 20}}",
        "reference: {kind: circle}\ncontroller: {feedforward: none, pd: {}, fuzzy: {labels: 1}}",
    ] {
        let short = allocations_for(yaml, 2.0);
        let long = allocations_for(yaml, 20.0);
        assert_eq!(
            short, long,
            "allocations grew with the number of steps: {yaml}"
        );
    }
}
