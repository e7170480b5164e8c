//! The step loop allocates nothing: a counting global allocator (the workspace's one `unsafe`)
//! watches full 4 s runs, after setup, with RK4 and RK45, recording every 1 ms into a
//! fixed-size observer.

use core::ops::ControlFlow;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use evdyn_core::{simulate, steady, Maneuver, Method, Observer, Record, Tolerances, Wheel};
use evdyn_tests::{brake_fault, config, vehicle};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

#[allow(unsafe_code)]
// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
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
    let before_trim = ALLOCATIONS.load(Ordering::SeqCst);
    let x0 = steady::trim(&veh.without_fault(), -1.0).unwrap().x;
    let trim_allocs = ALLOCATIONS.load(Ordering::SeqCst) - before_trim;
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
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let stats = simulate(&veh, &x0, &cfg, &mut peaks).unwrap();
        let allocs = ALLOCATIONS.load(Ordering::SeqCst) - before;
        assert_eq!(allocs, 0, "{method:?} allocated {allocs} times");
        assert_eq!(peaks.n, 4001);
        assert!(stats.steps.accepted > 100 && peaks.r_max > 0.3);
    }
}
