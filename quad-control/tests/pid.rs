//! Properties of the PID channel.

use approx::assert_relative_eq;
use proptest::prelude::*;
use quad_control::{AntiWindup, DerivativeMode, Limit, Pid, PidConfig, PidError, PidInput};

fn anti_windup() -> impl Strategy<Value = AntiWindup> {
    prop_oneof![
        Just(AntiWindup::Clamp),
        (0.01f32..2.0).prop_map(|t| AntiWindup::BackCalculation { tracking_time_s: t }),
    ]
}

fn mode() -> impl Strategy<Value = DerivativeMode> {
    prop_oneof![
        Just(DerivativeMode::MeasuredRate),
        Just(DerivativeMode::OnMeasurement),
        Just(DerivativeMode::OnError),
    ]
}

fn config() -> impl Strategy<Value = PidConfig> {
    (
        (0.0f32..50.0, 0.0f32..50.0, 0.0f32..5.0, mode(), 0.0f32..0.1),
        (
            -20.0f32..0.0,
            0.1f32..20.0,
            0.5f32..30.0,
            anti_windup(),
            any::<bool>(),
        ),
    )
        .prop_map(
            |((kp, ki, kd, derivative, lp), (lo, span, ilim, aw, wrap))| PidConfig {
                kp,
                ki,
                kd,
                derivative,
                derivative_lowpass_s: lp,
                error_limit: 5.0,
                integral_limit: ilim,
                integral_band: f32::INFINITY,
                output_min: lo,
                output_max: lo + span,
                anti_windup: aw,
                wrap_error: wrap,
            },
        )
}

fn input() -> impl Strategy<Value = PidInput> {
    (
        -3.0f32..3.0,
        -3.0f32..3.0,
        -5.0f32..5.0,
        -5.0f32..5.0,
        0.001f32..0.05,
    )
        .prop_map(
            |(setpoint, measurement, rate, feed_forward, dt_s)| PidInput {
                setpoint,
                measurement,
                rate,
                feed_forward,
                dt_s,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// The integrator never grows in a direction in which the output is limited (by the PID's
    /// own limits, or by what the mixer reported), with either anti-windup strategy.
    #[test]
    fn integrator_never_grows_in_a_saturated_direction(
        c in config(),
        steps in prop::collection::vec((input(), prop::option::of(-30.0f32..30.0)), 1..60),
    ) {
        let mut pid = Pid::new(c).unwrap();
        for (inp, report) in steps {
            let before = pid.integral();
            let limited = pid.limit();
            let u = pid.update(&inp).unwrap();
            let after = pid.integral();
            prop_assert!(u >= c.output_min && u <= c.output_max);
            // Previous output limited, or this one at its own limit from integrating:
            let own_up = u >= c.output_max && after > before;
            let own_down = u <= c.output_min && after < before;
            if limited == Limit::Upper || own_up {
                prop_assert!(after <= before, "grew upward while limited: {before} -> {after}");
            }
            if limited == Limit::Lower || own_down {
                prop_assert!(after >= before, "grew downward while limited: {before} -> {after}");
            }
            if let Some(r) = report {
                // The mixer can only take authority away: achieved between 0 and the output.
                pid.report_achieved(r.clamp(u.min(0.0), u.max(0.0)));
            }
        }
    }

    /// Zero error and zero rate: the output is the feed-forward alone (after the output limits).
    #[test]
    fn zero_error_and_rate_give_the_feed_forward(c in config(), ff in -5.0f32..5.0, m in -3.0f32..3.0) {
        let mut pid = Pid::new(PidConfig { derivative: DerivativeMode::MeasuredRate, ..c }).unwrap();
        let u = pid
            .update(&PidInput { setpoint: m, measurement: m, rate: 0.0, feed_forward: ff, dt_s: 0.01 })
            .unwrap();
        prop_assert_eq!(u, ff.clamp(c.output_min, c.output_max));
    }

    /// Hand-over: the first update after it returns the handed-over output (up to the one
    /// integration step, and within the limits).
    #[test]
    fn handover_does_not_jump(c in config(), inp in input(), target in -10.0f32..10.0, history in input()) {
        let c = PidConfig { integral_limit: f32::INFINITY, ..c };
        let mut pid = Pid::new(c).unwrap();
        pid.update(&history).unwrap();
        pid.handover(target, &inp).unwrap();
        let u = pid.update(&inp).unwrap();
        let mut e = inp.setpoint - inp.measurement;
        if c.wrap_error {
            e = (e + core::f32::consts::PI).rem_euclid(core::f32::consts::TAU) - core::f32::consts::PI;
        }
        let step = (c.ki * e.clamp(-5.0, 5.0) * inp.dt_s).abs();
        let expected = target.clamp(c.output_min, c.output_max);
        // f32 rounding of the sum of terms up to ~300 in size.
        prop_assert!((u - expected).abs() <= step + 1e-3, "{u} vs {expected} (+-{step})");
    }

    /// A NaN or infinite input, or a bad dt, is an error and changes nothing.
    #[test]
    fn bad_input_changes_nothing(c in config(), history in input(), inp in input(), which in 0usize..6) {
        let mut pid = Pid::new(c).unwrap();
        pid.update(&history).unwrap();
        let before = pid;
        let mut bad = inp;
        match which {
            0 => bad.setpoint = f32::NAN,
            1 => bad.measurement = f32::INFINITY,
            2 => bad.rate = f32::NEG_INFINITY,
            3 => bad.feed_forward = f32::NAN,
            4 => bad.dt_s = 0.0,
            _ => bad.dt_s = f32::NAN,
        }
        let err = pid.update(&bad).unwrap_err();
        prop_assert!(matches!(err, PidError::NonFiniteInput | PidError::InvalidDt));
        prop_assert_eq!(pid, before);
    }

    /// Huge finite inputs never make the state or the output non-finite.
    #[test]
    fn huge_finite_inputs_stay_finite(
        c in config(),
        v in prop::array::uniform4(any::<f32>().prop_filter("finite", |x| x.is_finite())),
        dt in prop_oneof![Just(f32::MIN_POSITIVE), Just(1e-30f32), 0.001f32..1e30],
    ) {
        let mut pid = Pid::new(c).unwrap();
        for _ in 0..3 {
            let u = pid
                .update(&PidInput { setpoint: v[0], measurement: v[1], rate: v[2], feed_forward: v[3], dt_s: dt })
                .unwrap();
            prop_assert!(u.is_finite() && pid.integral().is_finite());
        }
    }
}

/// The derivative term from a measured rate damps: with only kd, a positive rate gives a negative
/// output (and the same holds for the derivative on measurement).
#[test]
fn derivative_from_rate_has_the_damping_sign() {
    let c = PidConfig {
        kp: 0.0,
        ki: 0.0,
        kd: 2.0,
        ..PidConfig::default()
    };
    let mut pid = Pid::new(c).unwrap();
    let u = pid
        .update(&PidInput {
            setpoint: 0.0,
            measurement: 0.0,
            rate: 0.5,
            feed_forward: 0.0,
            dt_s: 0.01,
        })
        .unwrap();
    assert_relative_eq!(u, -1.0);

    let mut pid = Pid::new(PidConfig {
        derivative: DerivativeMode::OnMeasurement,
        ..c
    })
    .unwrap();
    let at = |m| PidInput {
        setpoint: 0.0,
        measurement: m,
        rate: 0.0,
        feed_forward: 0.0,
        dt_s: 0.01,
    };
    pid.update(&at(0.0)).unwrap();
    let u = pid.update(&at(0.005)).unwrap(); // rising at 0.5 /s
    assert_relative_eq!(u, -1.0, max_relative = 1e-4);
}

/// On measurement there is no derivative kick on a set-point step; on error there is.
#[test]
fn derivative_on_measurement_does_not_kick() {
    let base = PidConfig {
        kp: 0.0,
        ki: 0.0,
        kd: 1.0,
        ..PidConfig::default()
    };
    let step = |mode| {
        let mut pid = Pid::new(PidConfig {
            derivative: mode,
            ..base
        })
        .unwrap();
        let at = |sp| PidInput {
            setpoint: sp,
            measurement: 0.0,
            rate: 0.0,
            feed_forward: 0.0,
            dt_s: 0.01,
        };
        pid.update(&at(0.0)).unwrap();
        pid.update(&at(1.0)).unwrap()
    };
    assert_relative_eq!(step(DerivativeMode::OnMeasurement), 0.0);
    assert_relative_eq!(step(DerivativeMode::OnError), 100.0, max_relative = 1e-5);
}

/// The low-pass on the derivative: a first-order lag with the configured time constant.
#[test]
fn derivative_low_pass_is_a_first_order_lag() {
    let c = PidConfig {
        kp: 0.0,
        ki: 0.0,
        kd: 1.0,
        derivative_lowpass_s: 0.1,
        ..PidConfig::default()
    };
    let mut pid = Pid::new(c).unwrap();
    let at = |rate| PidInput {
        setpoint: 0.0,
        measurement: 0.0,
        rate,
        feed_forward: 0.0,
        dt_s: 0.001,
    };
    pid.update(&at(0.0)).unwrap();
    let mut u = 0.0;
    for _ in 0..100 {
        u = pid.update(&at(-1.0)).unwrap();
    }
    // After one time constant: 1 - (1/(1 + dt/tau))^100 = 1 - 1.01^-100 = 0.6303.
    assert_relative_eq!(u, 1.0 - 1.01f32.powi(-100), max_relative = 1e-3);
}

/// Angle errors are wrapped: 179 degrees to -179 degrees is a 2 degree error, not 358.
#[test]
fn angle_error_is_wrapped() {
    let mut pid = Pid::new(PidConfig {
        kp: 1.0,
        wrap_error: true,
        ..PidConfig::default()
    })
    .unwrap();
    let u = pid
        .update(&PidInput {
            setpoint: (-179f32).to_radians(),
            measurement: 179f32.to_radians(),
            rate: 0.0,
            feed_forward: 0.0,
            dt_s: 0.01,
        })
        .unwrap();
    assert_relative_eq!(u, 2f32.to_radians(), max_relative = 1e-3);
}

/// Back-calculation bleeds the integrator while the mixer reports saturation.
#[test]
fn back_calculation_unwinds_while_saturated() {
    let c = PidConfig {
        kp: 0.0,
        ki: 1.0,
        anti_windup: AntiWindup::BackCalculation {
            tracking_time_s: 0.1,
        },
        ..PidConfig::default()
    };
    let mut pid = Pid::new(c).unwrap();
    let at = |sp| PidInput {
        setpoint: sp,
        measurement: 0.0,
        rate: 0.0,
        feed_forward: 0.0,
        dt_s: 0.01,
    };
    for _ in 0..100 {
        pid.update(&at(1.0)).unwrap();
    }
    let wound = pid.integral();
    assert_relative_eq!(wound, 1.0, max_relative = 1e-4);
    for _ in 0..50 {
        let u = pid.update(&at(1.0)).unwrap();
        pid.report_achieved(0.5 * u.min(1.0));
    }
    assert!(pid.integral() < 0.8 * wound, "integral {}", pid.integral());
}

#[test]
fn invalid_configs_are_named() {
    let bad = |c: PidConfig| Pid::new(c).unwrap_err();
    assert_eq!(
        bad(PidConfig {
            kp: -1.0,
            ..PidConfig::default()
        }),
        PidError::InvalidConfig { field: "kp" }
    );
    assert_eq!(
        bad(PidConfig {
            output_min: 1.0,
            output_max: 1.0,
            ..PidConfig::default()
        }),
        PidError::InvalidConfig {
            field: "output_max"
        }
    );
    assert_eq!(
        bad(PidConfig {
            error_limit: 0.0,
            ..PidConfig::default()
        }),
        PidError::InvalidConfig {
            field: "error_limit"
        }
    );
}

/// The overflow fallback bounds the terms only when the plain law overflowed: on the general
/// (non-simple) path, a proportional term of 1e38 is returned as it is (the bounded law would
/// cut it to `f32::MAX / 8`), and only a sum that overflows (`f32::MAX` plus a feed-forward of
/// `f32::MAX`) is recomputed with each term bounded to `f32::MAX / 8`: their sum, exactly.
#[test]
fn the_general_law_bounds_its_terms_only_after_an_overflow() {
    let c = PidConfig {
        derivative: DerivativeMode::OnMeasurement,
        kp: 1e38,
        ..PidConfig::default()
    };
    let input = |feed_forward: f32| PidInput {
        setpoint: 1.0,
        measurement: 0.0,
        rate: 0.0,
        feed_forward,
        dt_s: 0.01,
    };
    let mut pid = Pid::new(c).unwrap();
    assert_eq!(pid.update(&input(0.0)), Ok(1e38));
    let mut pid = Pid::new(PidConfig { kp: f32::MAX, ..c }).unwrap();
    let big = f32::MAX / 8.0;
    assert_eq!(pid.update(&input(f32::MAX)), Ok(big + big));
    assert!(pid.integral().is_finite());
}

/// An error beyond `f32::MAX / 8` (finite set point and measurement far apart) is bounded to it
/// before the gain, with or without the wrap: the plain law does not take it as it is (a unit
/// gain would then return the error itself), and the state stays finite.
#[test]
fn an_error_beyond_the_term_bound_is_bounded() {
    let big = f32::MAX / 8.0;
    for wrap_error in [false, true] {
        let c = PidConfig {
            kp: 1.0,
            wrap_error,
            ..PidConfig::default()
        };
        for (setpoint, measurement) in [(1e38, 0.0), (f32::MAX, -f32::MAX), (-1e38, 0.0)] {
            let mut pid = Pid::new(c).unwrap();
            let input = PidInput {
                setpoint,
                measurement,
                rate: 0.0,
                feed_forward: 0.0,
                dt_s: 0.01,
            };
            let u = pid.update(&input).unwrap();
            let want = if wrap_error {
                quad_dynamics::wrap_angle(big.copysign(setpoint))
            } else {
                big.copysign(setpoint)
            };
            assert_eq!(u, want, "{setpoint} - {measurement}, wrap {wrap_error}");
            assert!(pid.integral().is_finite());
        }
    }
}
