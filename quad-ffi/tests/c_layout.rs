//! The C compiler (`$CC`, else `cc`) lays out every struct of the committed `quad.h` as Rust's
//! `#[repr(C)]` does: sizes, alignments and field offsets, printed by `tests/c/layout.c`.
//! (.ci/ffi.sh also compares the x86_64 layouts with the ARM compiler's, and checks that the C
//! driver loop, linked with `libquad_ffi.a`, prints what the Rust FlightController computes:
//! `examples/replay_navlog.rs`. That needs the static library, which `cargo test` does not
//! build.) Without a C compiler the test says so and passes.

use std::path::{Path, PathBuf};
use std::process::Command;

/// quad-ffi's own folder (a checkout's or the unpacked package's: the test needs nothing else).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The C compiler, if one runs.
fn cc() -> Option<String> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
    let ok = Command::new(&cc)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        Some(cc)
    } else {
        eprintln!("no C compiler ({cc}): C side not tested here");
        None
    }
}

/// Compiles `source` against the header with the strict warning set; returns the binary.
fn compile(cc: &str, source: &Path, std: &str, name: &str) -> PathBuf {
    let out = std::env::temp_dir().join(format!("quad-ffi-test-{}-{name}", std::process::id()));
    let status = Command::new(cc)
        .arg(format!("-std={std}"))
        .args(["-Wall", "-Wextra", "-Wpedantic", "-Werror"])
        .arg("-I")
        .arg(root().join("include"))
        .arg(source)
        .arg("-o")
        .arg(&out)
        .status()
        .expect("run the C compiler");
    assert!(status.success(), "compiling {} failed", source.display());
    out
}

/// The supported standards (quad-ffi/README.md, "C and C++"): the header compiles warning-free
/// under `-Wpedantic` in each. C89 needs a compiler that ships `<stdint.h>` (gcc and clang do).
#[test]
fn header_compiles_in_every_supported_standard() {
    let Some(cc) = cc() else { return };
    for std in ["c89", "c99", "c11", "c++98", "c++11"] {
        let status = Command::new(&cc)
            .args(if std.starts_with("c++") {
                &["-x", "c++"][..]
            } else {
                &[][..]
            })
            .arg(format!("-std={std}"))
            .args([
                "-Wall",
                "-Wextra",
                "-Wpedantic",
                "-Werror",
                "-fsyntax-only",
                "-I",
            ])
            .arg(root().join("include"))
            .arg(root().join("tests/c/standards.c"))
            .status()
            .expect("run the C compiler");
        assert!(status.success(), "quad.h does not compile as {std}");
    }
}

#[test]
fn c_struct_layouts_equal_rust() {
    use core::mem::{align_of, offset_of, size_of};
    use quad_ffi::*;
    let Some(cc) = cc() else { return };
    let exe = compile(&cc, &root().join("tests/c/layout.c"), "c11", "layout");
    let output = Command::new(&exe).output().expect("run layout");
    let _ = std::fs::remove_file(&exe);
    assert!(output.status.success());
    let c = String::from_utf8(output.stdout).expect("UTF-8");
    let size = |s: usize, a: usize| format!("{s} {a}");
    let expected: Vec<(&str, String)> = vec![
        (
            "quad_pid_gains",
            size(size_of::<QuadPidGains>(), align_of::<QuadPidGains>()),
        ),
        (
            "quad_pid_gains.kd",
            offset_of!(QuadPidGains, kd).to_string(),
        ),
        (
            "quad_config",
            size(size_of::<QuadConfig>(), align_of::<QuadConfig>()),
        ),
        (
            "quad_config.position_filter",
            offset_of!(QuadConfig, position_filter).to_string(),
        ),
        (
            "quad_config.height_gains",
            offset_of!(QuadConfig, height_gains).to_string(),
        ),
        (
            "quad_config.y_gains",
            offset_of!(QuadConfig, y_gains).to_string(),
        ),
        (
            "quad_config.nominal_dt_s",
            offset_of!(QuadConfig, nominal_dt_s).to_string(),
        ),
        (
            "quad_config.failsafe_after_rejected",
            offset_of!(QuadConfig, failsafe_after_rejected).to_string(),
        ),
        (
            "quad_config.fix_timeout_s",
            offset_of!(QuadConfig, fix_timeout_s).to_string(),
        ),
        (
            "quad_config.height_reacquire_readings",
            offset_of!(QuadConfig, height_reacquire_readings).to_string(),
        ),
        (
            "quad_config.motor_fault_cutoff_m",
            offset_of!(QuadConfig, motor_fault_cutoff_m).to_string(),
        ),
        (
            "quad_sample",
            size(size_of::<QuadSample>(), align_of::<QuadSample>()),
        ),
        ("quad_sample.ax_g", offset_of!(QuadSample, ax_g).to_string()),
        ("quad_sample.h_cm", offset_of!(QuadSample, h_cm).to_string()),
        (
            "quad_sample.h_meas",
            offset_of!(QuadSample, h_meas).to_string(),
        ),
        (
            "quad_sample_si",
            size(size_of::<QuadSampleSi>(), align_of::<QuadSampleSi>()),
        ),
        (
            "quad_sample_si.ax_m_s2",
            offset_of!(QuadSampleSi, ax_m_s2).to_string(),
        ),
        (
            "quad_sample_si.h_meas",
            offset_of!(QuadSampleSi, h_meas).to_string(),
        ),
        (
            "quad_setpoint",
            size(size_of::<QuadSetpoint>(), align_of::<QuadSetpoint>()),
        ),
        (
            "quad_setpoint.height_cm",
            offset_of!(QuadSetpoint, height_cm).to_string(),
        ),
        (
            "quad_setpoint.position_hold",
            offset_of!(QuadSetpoint, position_hold).to_string(),
        ),
        (
            "quad_setpoint.y_target_m",
            offset_of!(QuadSetpoint, y_target_m).to_string(),
        ),
        (
            "quad_setpoint_si",
            size(size_of::<QuadSetpointSi>(), align_of::<QuadSetpointSi>()),
        ),
        (
            "quad_setpoint_si.y_target_m",
            offset_of!(QuadSetpointSi, y_target_m).to_string(),
        ),
        (
            "quad_position_fix",
            size(size_of::<QuadPositionFix>(), align_of::<QuadPositionFix>()),
        ),
        (
            "quad_position_fix.y_m",
            offset_of!(QuadPositionFix, y_m).to_string(),
        ),
        (
            "quad_trajectory_sample",
            size(
                size_of::<QuadTrajectorySample>(),
                align_of::<QuadTrajectorySample>(),
            ),
        ),
        (
            "quad_trajectory_sample.vx_m_s",
            offset_of!(QuadTrajectorySample, vx_m_s).to_string(),
        ),
        (
            "quad_trajectory_sample.ay_m_s2",
            offset_of!(QuadTrajectorySample, ay_m_s2).to_string(),
        ),
        (
            "quad_estimate",
            size(size_of::<QuadEstimate>(), align_of::<QuadEstimate>()),
        ),
        (
            "quad_estimate.body_rate_rad_s",
            offset_of!(QuadEstimate, body_rate_rad_s).to_string(),
        ),
        (
            "quad_estimate.height_m",
            offset_of!(QuadEstimate, height_m).to_string(),
        ),
        (
            "quad_estimate.fix_age_s",
            offset_of!(QuadEstimate, fix_age_s).to_string(),
        ),
        (
            "quad_reference",
            size(size_of::<QuadReference>(), align_of::<QuadReference>()),
        ),
        (
            "quad_reference.yaw_rad",
            offset_of!(QuadReference, yaw_rad).to_string(),
        ),
        (
            "quad_reference.height_m",
            offset_of!(QuadReference, height_m).to_string(),
        ),
        (
            "quad_output",
            size(size_of::<QuadOutput>(), align_of::<QuadOutput>()),
        ),
        ("quad_output.pwm", offset_of!(QuadOutput, pwm).to_string()),
        (
            "quad_output.motor_speed_rad_s",
            offset_of!(QuadOutput, motor_speed_rad_s).to_string(),
        ),
        ("quad_output.mode", offset_of!(QuadOutput, mode).to_string()),
        (
            "quad_output.rejected_in_row",
            offset_of!(QuadOutput, rejected_in_row).to_string(),
        ),
        (
            "quad_output.estimate",
            offset_of!(QuadOutput, estimate).to_string(),
        ),
        (
            "quad_output.reference",
            offset_of!(QuadOutput, reference).to_string(),
        ),
        (
            "quad_output.faults",
            offset_of!(QuadOutput, faults).to_string(),
        ),
        (
            "quad_status",
            size(size_of::<QuadStatus>(), align_of::<QuadStatus>()),
        ),
        (
            "quad_mode",
            size(size_of::<QuadMode>(), align_of::<QuadMode>()),
        ),
    ];
    let lines: Vec<&str> = c.lines().collect();
    assert_eq!(lines.len(), expected.len());
    for (line, (name, value)) in lines.iter().zip(&expected) {
        assert_eq!(*line, format!("{name} {value}"), "C and Rust disagree");
    }
}
