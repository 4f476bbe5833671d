//! The per-step loop allocates nothing: a run of 10× the steps makes exactly
//! as many heap allocations as a short one (a counting global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use neurointerface::config::RunConfig;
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

fn allocations_for(yaml: &str, duration: f64) -> usize {
    let mut config = RunConfig::from_yaml_str(yaml, "test").unwrap();
    config.sim.duration = duration;
    let before = ALLOCATIONS.with(Cell::get);
    simulate(&config, None, &mut ()).unwrap();
    ALLOCATIONS.with(Cell::get) - before
}

// One test function, on one thread: the counter counts that thread only.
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
