//! Estimators that cannot be poisoned (issue 13): a finite but absurd input is refused at the
//! filter's edge and touches no state; the pairs update both axes or neither.

use quad_estimators::*;

const DT: f32 = 1.0 / 30.0;

fn low_pass() -> PositionPair {
    PositionPair::LowPass([LowPassPositionFilter::new(0.1, 0.3).unwrap(); 2])
}
fn complementary() -> PositionPair {
    PositionPair::Complementary(
        [PositionComplementaryFilter::new(PositionComplementaryConfig::default()).unwrap(); 2],
    )
}
fn kalman() -> PositionPair {
    PositionPair::Kalman([PositionKalman::new(PositionKalmanConfig::default()).unwrap(); 2])
}

/// Defect 1 of issue 13: a camera fix of 3.4e38 m was accepted, the estimate became about
/// 1e38, and every later fix was refused (the Kalman filter recovered only by a reset). Now
/// the fix is refused as out of range by every position filter, nothing changes, and the next
/// ordinary fix is filtered as if the absurd one had never come.
#[test]
fn an_absurd_camera_fix_is_refused_and_touches_nothing() {
    for make in [low_pass, complementary, kalman] {
        let mut f = make();
        let mut twin = make();
        for k in 0..30 {
            let z = [2.0 + 0.01 * k as f32, 3.0];
            f.update(z, [0.1, 0.0], DT).unwrap();
            twin.update(z, [0.1, 0.0], DT).unwrap();
        }
        for bad in [3.4e38, -3.4e38, MAX_POSITION_FIX_M * 1.001, f32::MAX] {
            let before = f;
            assert_eq!(
                f.update([bad, 3.0], [0.1, 0.0], DT),
                Err(EstimatorError::MeasurementOutOfRange),
                "{f:?}"
            );
            assert_eq!(
                f.update([2.3, bad], [0.1, 0.0], DT),
                Err(EstimatorError::MeasurementOutOfRange)
            );
            assert_eq!(f, before);
        }
        // An absurd acceleration is refused as well (the low-pass uses none).
        let before = f;
        if !matches!(f, PositionPair::LowPass(_)) {
            assert_eq!(
                f.update([2.3, 3.0], [3.4e38, 0.0], DT),
                Err(EstimatorError::InputOutOfRange)
            );
            assert_eq!(f, before);
        }
        // The next fixes: exactly as for the twin that never saw the absurd ones.
        for k in 30..60 {
            let z = [2.0 + 0.01 * k as f32, 3.0];
            assert_eq!(
                f.update(z, [0.1, 0.0], DT).unwrap(),
                twin.update(z, [0.1, 0.0], DT).unwrap()
            );
        }
        // The largest plausible fix is accepted.
        assert!(
            f.update([MAX_POSITION_FIX_M, -MAX_POSITION_FIX_M], [0.0; 2], DT)
                .is_ok()
        );
    }
}

/// The single-axis filters refuse it at their own edge too.
#[test]
fn each_position_filter_refuses_an_absurd_fix() {
    let mut lp = LowPassPositionFilter::new(0.1, 0.3).unwrap();
    let mut c = PositionComplementaryFilter::new(PositionComplementaryConfig::default()).unwrap();
    let mut k = PositionKalman::new(PositionKalmanConfig::default()).unwrap();
    let (lp0, c0, k0) = (lp, c, k);
    let oor = Err(EstimatorError::MeasurementOutOfRange);
    assert_eq!(lp.update(3.4e38, DT), oor);
    assert_eq!(c.update(3.4e38, 0.0, DT), oor);
    assert_eq!(k.update(3.4e38, 0.0, DT), oor);
    assert_eq!(k.correct(3.4e38), oor);
    assert_eq!(k.predict(-3.4e38, DT), Err(EstimatorError::InputOutOfRange));
    assert_eq!((lp, c, k), (lp0, c0, k0));
}

/// A pair refused on its second axis leaves the first as it was (no undo copy: the next states
/// are values, stored only when both are good), for every attitude filter kind.
#[test]
fn attitude_pair_is_all_or_nothing() {
    let dt = 0.005;
    let pairs = [
        AttitudePair::HighPass([HighPassGyroIntegrator::with_sample_period(2.0, dt).unwrap(); 2]),
        AttitudePair::Complementary([ComplementaryFilter::with_sample_period(0.5, dt).unwrap(); 2]),
        AttitudePair::Kalman([AngleBiasKalman::new(AngleBiasKalmanConfig::default()).unwrap(); 2]),
        AttitudePair::ArDrone([ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap(); 2]),
    ];
    for mut p in pairs {
        for k in 0..50 {
            p.update([0.1, -0.05], [0.05, -0.1, 0.99], dt).unwrap();
            let _ = k;
        }
        let before = p;
        for bad in [[0.2, f32::NAN], [f32::INFINITY, 0.1]] {
            assert_eq!(
                p.update(bad, [0.0, 0.0, 1.0], dt),
                Err(EstimatorError::NonFiniteInput)
            );
            assert_eq!(p, before);
        }
        assert_eq!(
            p.update([0.1, 0.1], [0.0, 0.0, 1.0], -1.0),
            Err(EstimatorError::InvalidTimeStep)
        );
        assert_eq!(p, before);
        // And an accepted sample moves both axes, each as its own filter would.
        let angles = p.update([0.1, -0.2], [0.0, 0.0, 1.0], dt).unwrap();
        assert_eq!(angles, p.angles_rad());
        assert_ne!(p, before);
    }
}

/// The pair gives the per-axis filters' results bit for bit (what the flight step computed
/// with its own dispatch before).
#[test]
fn attitude_pair_equals_its_axes() {
    let dt = 0.005;
    let f = ComplementaryFilter::with_sample_period(0.5, dt).unwrap();
    let mut pair = AttitudePair::Complementary([f; 2]);
    let (mut roll, mut pitch) = (f, f);
    for k in 0..200 {
        let rates = [0.01 * k as f32, -0.02];
        let accel = [0.1 * (k as f32 * 0.1).sin(), -0.05, 0.98];
        let t = AccelTilt::from_accel(accel[0], accel[1], accel[2]).unwrap();
        let want = [
            roll.update(rates[0], t.roll_rad, dt).unwrap(),
            pitch.update(rates[1], t.pitch_rad, dt).unwrap(),
        ];
        let got = pair.update(rates, accel, dt).unwrap();
        assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits));
    }
    pair.reset_angles();
    assert_eq!(pair, AttitudePair::Complementary([f; 2]));
}
