//! The step allocates nothing: a counting global allocator sees no allocation during a
//! thousand steps (accepted, rejected, NULL inputs, fixes, clamped set points, reset, kill),
//! and exactly one for `quad_controller_new`.

#![allow(
    unsafe_code,
    reason = "the tests call the C ABI and wrap the system allocator"
)]

use core::alloc::{GlobalAlloc, Layout};
use core::cell::Cell;
use core::ptr::{null, null_mut};
use core::sync::atomic::{AtomicUsize, Ordering};
use std::alloc::System;

use quad_ffi::*;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Count only this thread's allocations (the test harness allocates on its own threads).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: forwards to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: forwarded contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded contract.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_does_not_allocate() {
    COUNTING.with(|c| c.set(true));
    let config = QuadConfig::default();
    let mut ctl = null_mut();
    let before_new = ALLOCATIONS.load(Ordering::SeqCst);
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { quad_controller_new(&config, &mut ctl) },
        QuadStatus::Ok
    );
    assert_eq!(
        ALLOCATIONS.load(Ordering::SeqCst) - before_new,
        1,
        "new allocates once"
    );

    let mut out = QuadOutput::default();
    let fix = QuadPositionFix {
        x_m: 0.1,
        y_m: -0.1,
    };
    let bad_fix = QuadPositionFix {
        x_m: f32::NAN,
        y_m: 0.0,
    };
    let start = ALLOCATIONS.load(Ordering::SeqCst);
    for i in 0..1000u32 {
        let mut s = QuadSample {
            dt_s: 0.005,
            az_g: 1.0,
            gx_rad_s: 0.01 * (i % 13) as f32,
            h_cm: 40.0 + (i % 50) as f32,
            h_meas: i32::from(i % 8 == 0),
            ..QuadSample::default()
        };
        match i % 97 {
            10 => s.dt_s = 0.0,
            20 => s.gy_rad_s = f32::INFINITY,
            _ => {}
        }
        let sp = QuadSetpoint {
            height_cm: 80.0,
            roll_rad: if i % 50 == 0 { 1.0 } else { 0.0 },
            position_hold: i32::from(i > 500),
            ..QuadSetpoint::default()
        };
        let f = match i % 7 {
            0 => &fix as *const QuadPositionFix,
            3 if i % 2 == 0 => &bad_fix,
            _ => null(),
        };
        // SAFETY: live controller, valid or NULL pointers.
        unsafe {
            let _ = quad_controller_step(ctl, &s, &sp, f, &mut out);
            let _ = quad_controller_step(ctl, null(), &sp, f, &mut out);
            let si = QuadSampleSi {
                dt_s: 0.005,
                az_m_s2: 9.81,
                h_m: 0.5,
                ..QuadSampleSi::default()
            };
            let _ = quad_controller_step_si(
                ctl,
                &si,
                &QuadSetpointSi {
                    height_m: 0.8,
                    ..QuadSetpointSi::default()
                },
                null(),
                &mut out,
            );
            if i == 700 {
                let _ = quad_controller_kill(ctl);
            }
            if i == 900 {
                let _ = quad_controller_reset(ctl);
            }
        }
    }
    assert_eq!(
        ALLOCATIONS.load(Ordering::SeqCst),
        start,
        "the step allocated"
    );
    // SAFETY: created above, freed once.
    unsafe { quad_controller_free(ctl) };
}
