//! The step as the driver calls it: `quad_controller_step` (the C ABI, NULL checks, unit
//! conversion, panic boundary) in a steady hover, and `quad_controller_step_si`.
//!
//! `cargo bench -p quad-ffi --bench step`; with `QUAD_WRITE_RESULTS=1` the mean times go to
//! docs/results.md (section `ffi-step`) through benches/results.py.
#![allow(unsafe_code, reason = "the bench calls the C ABI")]

use core::hint::black_box;
use core::ptr::null;
use std::process::{Command, Stdio};

use criterion::{Criterion, criterion_group};
use quad_ffi::*;

/// A controller taken off and settled in a hover at 0.8 m.
fn hovering() -> *mut QuadController {
    let mut ctl = core::ptr::null_mut();
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { quad_controller_new(&QuadConfig::thesis(), &mut ctl) },
        QuadStatus::Ok
    );
    let sp = QuadSetpoint {
        height_cm: 80.0,
        ..QuadSetpoint::default()
    };
    let mut out = QuadOutput::default();
    for i in 0..600 {
        let s = sample(i);
        // SAFETY: live controller, valid pointers.
        let status = unsafe { quad_controller_step(ctl, &s, &sp, null(), &mut out) };
        assert!(status.is_applied());
    }
    ctl
}

fn sample(i: u32) -> QuadSample {
    QuadSample {
        dt_s: 0.005,
        az_g: 1.0,
        gx_rad_s: if i.is_multiple_of(2) { 0.001 } else { -0.001 },
        h_cm: if i < 300 {
            30.0 + 0.15 * i as f32
        } else {
            75.0
        },
        h_meas: i32::from(i.is_multiple_of(8)),
        ..QuadSample::default()
    }
}

fn bench(c: &mut Criterion) {
    let ctl = hovering();
    let sp = QuadSetpoint {
        height_cm: 80.0,
        ..QuadSetpoint::default()
    };
    let mut out = QuadOutput::default();
    let mut i = 600u32;
    c.bench_function("quad_controller_step", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let s = sample(i.max(300));
            // SAFETY: live controller, valid pointers.
            unsafe { quad_controller_step(black_box(ctl), &s, &sp, null(), &mut out) }
        });
    });
    let sp_si = QuadSetpointSi {
        height_m: 0.8,
        ..QuadSetpointSi::default()
    };
    c.bench_function("quad_controller_step_si", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let s = QuadSampleSi {
                dt_s: 0.005,
                az_m_s2: QUAD_G_M_S2,
                h_m: 0.75,
                h_meas: i32::from(i.is_multiple_of(8)),
                ..QuadSampleSi::default()
            };
            // SAFETY: live controller, valid pointers.
            unsafe { quad_controller_step_si(black_box(ctl), &s, &sp_si, null(), &mut out) }
        });
    });
    // SAFETY: live controller, freed once.
    unsafe { quad_controller_free(ctl) };
}

criterion_group!(benches, bench);

/// Criterion's mean estimate of a benchmark, in ns, from its `estimates.json`.
fn mean_ns(name: &str) -> Option<f64> {
    let dir = std::env::var("CARGO_TARGET_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../target").to_owned());
    let text =
        std::fs::read_to_string(format!("{dir}/criterion/{name}/new/estimates.json")).ok()?;
    let mean = &text[text.find("\"mean\"")?..];
    let at = mean.find("\"point_estimate\":")? + "\"point_estimate\":".len();
    let rest = &mean[at..];
    rest[..rest.find([',', '}'])?].trim().parse().ok()
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if std::env::var_os("QUAD_WRITE_RESULTS").is_some_and(|v| v == "1") {
        let mut body = String::from("| function | mean time per call |\n|---|---|\n");
        for name in ["quad_controller_step", "quad_controller_step_si"] {
            if let Some(ns) = mean_ns(name) {
                body.push_str(&format!(
                    "| `{name}` (hover, desktop build) | {ns:.1} ns |\n"
                ));
            }
        }
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../benches/results.py");
        let child = Command::new("python3")
            .args([
                script,
                "ffi-step",
                "QUAD_WRITE_RESULTS=1 cargo bench -p quad-ffi --bench step",
            ])
            .stdin(Stdio::piped())
            .spawn();
        if let Ok(mut child) = child {
            if let Some(stdin) = child.stdin.as_mut() {
                use std::io::Write;
                let _ = stdin.write_all(body.as_bytes());
            }
            let _ = child.wait();
        }
    }
}
