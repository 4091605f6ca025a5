//! A counting global allocator shows that `FlightController::step` never touches the heap,
//! with every attitude estimator and position filter, in every mode, and when rejecting.

use core::alloc::{GlobalAlloc, Layout};
use core::cell::Cell;
use std::alloc::System;

use quad_control::{
    AttitudeEstimator, FlightConfig, FlightController, ImuSample, PositionFilterKind, PositionFix,
    SetPoints,
};

struct Counting;

thread_local! {
    /// Only this thread's allocations inside its measured window count (the harness runs the
    /// tests on several threads, which allocate freely).
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    if ARMED.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

// SAFETY: forwards every call to the system allocator unchanged; only counts.
#[allow(
    unsafe_code,
    reason = "a GlobalAlloc impl is unsafe by definition; it only forwards"
)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCATIONS.with(Cell::get);
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (r, ALLOCATIONS.with(Cell::get) - before)
}

#[test]
fn the_counter_sees_an_allocation() {
    // The instrument works: a Vec allocates once.
    let (v, n) = count(|| vec![1u8; 16]);
    assert_eq!(v.len(), 16);
    assert_eq!(n, 1);
}

#[test]
fn step_never_allocates() {
    let estimators = [
        AttitudeEstimator::HighPass {
            time_constant_s: 2.0,
        },
        AttitudeEstimator::Complementary {
            time_constant_s: 0.5,
        },
        AttitudeEstimator::Kalman(Default::default()),
        AttitudeEstimator::DriverKalman(Default::default()),
    ];
    let filters = [
        PositionFilterKind::LowPass {
            position_time_constant_s: 0.05,
            velocity_time_constant_s: 0.1,
        },
        PositionFilterKind::Complementary(Default::default()),
        PositionFilterKind::Kalman(Default::default()),
    ];
    for attitude_estimator in estimators {
        for position_filter in filters {
            let config = {
                let mut c = FlightConfig::ardrone();
                c.attitude_estimator = attitude_estimator;
                c.position_filter = position_filter;
                c
            };
            let mut fc = FlightController::new(config).unwrap();
            let mut sample = ImuSample {
                gyro_rad_s: [0.01, -0.02, 0.003],
                accel_g: [0.01, 0.0, 1.0],
                height_m: Some(0.9),
                dt_s: 0.005,
            };
            let sp = SetPoints {
                height_m: 1.0,
                position_m: Some([0.5, 0.2]),
                ..SetPoints::default()
            };
            let fix = PositionFix { x_m: 0.1, y_m: 0.0 };
            let (_, n) = count(|| {
                for k in 0..2000u32 {
                    sample.height_m = (k % 8 == 0).then_some(0.9);
                    let f = (k % 8 == 4).then_some(&fix);
                    let sp = if k == 1500 { SetPoints::default() } else { sp };
                    let _ = fc.step(&sample, &sp, f);
                    if k % 500 == 7 {
                        // Rejected samples too.
                        let bad = ImuSample {
                            dt_s: f32::NAN,
                            ..sample
                        };
                        let _ = fc.step(&bad, &sp, f);
                    }
                }
            });
            assert_eq!(n, 0, "{attitude_estimator:?} / {position_filter:?}");
        }
    }
}
