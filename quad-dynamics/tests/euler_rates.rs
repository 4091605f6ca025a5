//! The f32 Euler-rate map (`RollPitchTrig`) against the nalgebra path (`EulerAngles`), its gimbal
//! guard, and the f32 angle wrap.

use approx::assert_relative_eq;
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quad_dynamics::{EulerAngles, RollPitchTrig, RotationError, wrap_angle};

/// Fixed seed (reproducible CI), no regression files written into the tree.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_2012),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// The expression the flight step inlined before this map existed (quad-control's flight.rs):
/// the oracle for bit-for-bit equality, so moving the step onto `RollPitchTrig` changes nothing.
fn inlined_step(t: RollPitchTrig, [p, q, r]: [f32; 3]) -> [f32; 3] {
    let (sphi, cphi, sth, cth) = (t.sin_roll, t.cos_roll, t.sin_pitch, t.cos_pitch);
    if cth.abs() > 0.1 {
        let tth = sth / cth;
        [
            p + sphi * tth * q + cphi * tth * r,
            cphi * q - sphi * r,
            (sphi * q + cphi * r) / cth,
        ]
    } else {
        [p, q, r]
    }
}

fn rate() -> impl Strategy<Value = f32> {
    -20.0f32..20.0
}

proptest! {
    #![proptest_config(config(2000))]

    /// Outside the guard band the f32 map is equation 2.8 as the nalgebra path evaluates it in
    /// f64 at the same angles. Tolerance: each f32 product and quotient rounds by half an ulp
    /// (6e-8 relative) and the sines, cosines and the tangent carry a few ulp, amplified at most
    /// by 1/|cos(pitch)|; 2e-6 of the rate magnitude over |cos(pitch)| bounds that with margin.
    #[test]
    fn matches_nalgebra_path(roll in -3.2f32..3.2, pitch in -1.47f32..1.47,
                             p in rate(), q in rate(), r in rate()) {
        let t = RollPitchTrig::from_angles(roll, pitch);
        prop_assume!(t.cos_pitch.abs() > RollPitchTrig::MIN_COS_PITCH);
        let got = t.euler_rates([p, q, r]).unwrap();
        let want = EulerAngles::new(f64::from(roll), f64::from(pitch), 0.0)
            .euler_rates(&Vector3::new(f64::from(p), f64::from(q), f64::from(r)))
            .unwrap();
        let tol = 2e-6 * f64::from(p.abs() + q.abs() + r.abs()) / f64::from(t.cos_pitch.abs());
        for i in 0..3 {
            prop_assert!((f64::from(got[i]) - want[i]).abs() <= tol + 1e-30,
                "axis {i}: {} vs {} (tol {tol})", got[i], want[i]);
        }
        // And the f32 nalgebra path, as loosely (its row sums run in another order).
        let want32 = EulerAngles::new(roll, pitch, 0.0).euler_rates(&Vector3::new(p, q, r)).unwrap();
        for i in 0..3 {
            prop_assert!(f64::from((got[i] - want32[i]).abs()) <= 2.0 * tol + 1e-30);
        }
    }

    /// Bit for bit the expression the flight step inlined, at every angle (the fallback included).
    #[test]
    fn fallback_is_the_inlined_step_bit_for_bit(roll in -7.0f32..7.0, pitch in -7.0f32..7.0,
                                               p in rate(), q in rate(), r in rate()) {
        let t = RollPitchTrig::from_angles(roll, pitch);
        let got = t.euler_rates_or_body([p, q, r]);
        let want = inlined_step(t, [p, q, r]);
        prop_assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits));
    }

    /// The checked path is the guarded one bit for bit for the values its contract names: any
    /// finite angles (so sines and cosines in [-1, 1]) and finite body rates, up to far beyond
    /// any gyro's range.
    #[test]
    fn checked_path_is_the_guarded_one_bit_for_bit(roll in -7.0f32..7.0, pitch in -7.0f32..7.0,
                                                   w in proptest::array::uniform3(-1e30f32..1e30)) {
        let t = RollPitchTrig::from_angles(roll, pitch);
        let got = t.euler_rates_or_body_checked(w);
        let want = t.euler_rates_or_body(w);
        prop_assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits));
    }

    /// Never a panic and never a non-finite rate from finite input, over all finite bit
    /// patterns (sines and cosines far outside [-1, 1] included).
    #[test]
    fn finite_in_finite_out(bits in proptest::array::uniform7(any::<u32>())) {
        let v = bits.map(f32::from_bits);
        let t = RollPitchTrig { sin_roll: v[0], cos_roll: v[1], sin_pitch: v[2], cos_pitch: v[3] };
        let w = [v[4], v[5], v[6]];
        let all_finite = v.iter().all(|x| x.is_finite());
        match t.euler_rates(w) {
            Ok(rates) => prop_assert!(rates.iter().all(|x| x.is_finite())),
            Err(RotationError::NonFinite) => prop_assert!(!all_finite),
            Err(RotationError::GimbalLock) => prop_assert!(t.cos_pitch.abs() <= 0.1),
            Err(e) => prop_assert_eq!(e, RotationError::Overflow),
        }
        if all_finite {
            prop_assert!(t.euler_rates_or_body(w).iter().all(|x| x.is_finite()));
        }
    }

    /// The f32 wrap is the exact remainder (C's `fmod`, Rust's `%`) folded once, the algorithm
    /// of quad-control's former `wrap_pi`, bit for bit: in the range the flight step wraps
    /// (|x| < 2 pi: a wrapped angle plus a small step, or the difference of two) ...
    #[test]
    fn f32_wrap_is_the_exact_remainder(x in -core::f32::consts::TAU..core::f32::consts::TAU) {
        prop_assert_eq!(wrap_angle(x).to_bits(), wrap_by_rem(x).to_bits());
    }

    /// ... and over every finite f32 ...
    #[test]
    fn f32_wrap_is_the_exact_remainder_anywhere(bits in any::<u32>()) {
        let x = f32::from_bits(bits);
        prop_assume!(x.is_finite());
        prop_assert_eq!(wrap_angle(x).to_bits(), wrap_by_rem(x).to_bits());
    }

    /// ... and the same for f64.
    #[test]
    fn f64_wrap_is_the_exact_remainder_anywhere(bits in any::<u64>()) {
        use core::f64::consts::{PI, TAU};
        let x = f64::from_bits(bits);
        prop_assume!(x.is_finite());
        let want = if x > -PI && x <= PI {
            x
        } else {
            let mut r = x % TAU;
            if r > PI { r -= TAU } else if r <= -PI { r += TAU }
            r
        };
        prop_assert_eq!(wrap_angle(x).to_bits(), want.to_bits());
    }
}

/// quad-control's former `wrap_pi`, with `%` for its integer `fmod` (which a test there showed
/// equal to `%` bit for bit).
fn wrap_by_rem(x: f32) -> f32 {
    use core::f32::consts::{PI, TAU};
    if x > -PI && x <= PI {
        return x;
    }
    let mut r = x % TAU;
    if r > PI {
        r -= TAU;
    } else if r <= -PI {
        r += TAU;
    }
    r
}

#[test]
fn guard_band_edges() {
    // Exactly at the threshold: refused (the band is closed); just outside: evaluated.
    let at = RollPitchTrig {
        cos_pitch: 0.1,
        sin_pitch: 0.995,
        ..RollPitchTrig::LEVEL
    };
    assert_eq!(
        at.euler_rates([1.0, 1.0, 1.0]),
        Err(RotationError::GimbalLock)
    );
    let out = RollPitchTrig {
        cos_pitch: 0.100_001,
        ..at
    };
    let [roll_dot, _, yaw_dot] = out.euler_rates([0.0, 0.0, 1.0]).unwrap();
    assert_relative_eq!(roll_dot, 0.995 / 0.100_001, max_relative = 1e-6);
    assert_relative_eq!(yaw_dot, 1.0 / 0.100_001, max_relative = 1e-6);
    // Pitch exactly 90 degrees either way, and the fallback there.
    for pitch in [core::f32::consts::FRAC_PI_2, -core::f32::consts::FRAC_PI_2] {
        let t = RollPitchTrig::from_angles(0.4, pitch);
        assert_eq!(
            t.euler_rates([0.1, 0.2, 0.3]),
            Err(RotationError::GimbalLock)
        );
        assert_eq!(t.euler_rates_or_body([0.1, 0.2, 0.3]), [0.1, 0.2, 0.3]);
    }
}

#[test]
fn refusals() {
    let t = RollPitchTrig::LEVEL;
    assert_eq!(
        t.euler_rates([f32::NAN, 0.0, 0.0]),
        Err(RotationError::NonFinite)
    );
    let bad = RollPitchTrig {
        sin_roll: f32::INFINITY,
        ..t
    };
    assert_eq!(bad.euler_rates([0.0; 3]), Err(RotationError::NonFinite));
    // Finite but overflowing: tan(pitch) near 10 times a rate near f32::MAX.
    let steep = RollPitchTrig::from_angles(0.0, 1.4);
    assert_eq!(
        steep.euler_rates([0.0, 0.0, f32::MAX]),
        Err(RotationError::Overflow)
    );
    assert_eq!(
        steep.euler_rates_or_body([0.0, 0.0, f32::MAX]),
        [0.0, 0.0, f32::MAX]
    );
}
