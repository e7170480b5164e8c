//! The step loop allocates nothing: a counting global allocator (the workspace's one `unsafe`)
//! watches full 4 s runs, after setup, with RK4 and RK45, recording every 1 ms into a
//! fixed-size observer. It counts the allocations of the test's own thread only: the test
//! harness's other threads allocate now and then (seen as 4 stray allocations under load).

use core::cell::Cell;
use core::ops::ControlFlow;
use std::alloc::{GlobalAlloc, Layout, System};

use evdyn_core::{
    rk45_tape_len, simulate, simulate_rk45_from, simulate_rk45_until, steady, GridPoint, Maneuver, Method, Observer,
    Record, Rk45Head, Tolerances, Wheel,
};
use evdyn_tests::{brake_fault, config, vehicle};

struct Counting;

thread_local! {
    /// Allocations made by this thread (const-initialised, no destructor: usable inside the
    /// allocator).
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

/// Allocations made by the calling thread so far.
fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

#[allow(unsafe_code)]
// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Keeps peaks only: a realistic non-allocating consumer of every record.
#[derive(Default)]
struct Peaks {
    n: u64,
    r_max: f64,
    ay_max: f64,
}

impl Observer for Peaks {
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        self.n += 1;
        self.r_max = self.r_max.max(rec.yaw_rate_rad_s.abs());
        self.ay_max = self.ay_max.max(rec.ay_m_s2.abs());
        ControlFlow::Continue(())
    }
}

#[test]
fn full_runs_allocate_nothing() {
    let veh = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
    let before_trim = allocations();
    let x0 = steady::trim(&veh.without_fault(), -1.0).unwrap().x;
    let trim_allocs = allocations() - before_trim;
    assert_eq!(trim_allocs, 0, "the trim allocated");
    for method in [
        Method::Rk4 { dt_s: 1e-3 },
        Method::Rk45 {
            tol: Tolerances { rtol: 1e-6, atol: 1e-9 },
            h_max_s: 0.0,
        },
    ] {
        let cfg = config(-1.0, 3.0, method);
        let mut peaks = Peaks::default();
        let before = allocations();
        let stats = simulate(&veh, &x0, &cfg, &mut peaks).unwrap();
        let allocs = allocations() - before;
        assert_eq!(allocs, 0, "{method:?} allocated {allocs} times");
        assert_eq!(peaks.n, 4001);
        assert!(stats.steps.accepted > 100 && peaks.r_max > 0.3);
    }
}

#[test]
fn an_rk45_split_and_its_continuations_allocate_nothing() {
    // the twin's head to the onset, its tail, and the faulty run from the twin's split
    let veh = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
    let twin = veh.without_fault();
    let x0 = steady::trim(&twin, -1.0).unwrap().x;
    let cfg = config(
        -1.0,
        3.0,
        Method::Rk45 {
            tol: Tolerances { rtol: 1e-6, atol: 1e-9 },
            h_max_s: 0.0,
        },
    );
    let mut tape = vec![GridPoint::default(); rk45_tape_len(&cfg, 0.0)];
    let (mut twin_peaks, mut peaks) = (Peaks::default(), Peaks::default());
    let before = allocations();
    let Rk45Head::Split(split) = simulate_rk45_until(&twin, &x0, &cfg, 0.0, None, &mut twin_peaks, &mut tape).unwrap()
    else {
        panic!("the twin did not reach the onset")
    };
    simulate_rk45_from(&twin, &split, &[], &cfg, None, &mut twin_peaks).unwrap();
    let tape = &tape[..split.grid_points()];
    simulate_rk45_from(&veh, &split, tape, &cfg, None, &mut peaks).unwrap();
    let allocs = allocations() - before;
    assert_eq!(allocs, 0, "the split runs allocated {allocs} times");
    assert_eq!((twin_peaks.n, peaks.n), (4001, 4001));
}
