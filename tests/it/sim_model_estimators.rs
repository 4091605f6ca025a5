//! Issue 17 in the simulator: the model-based estimators beside realistic flights with drag.

use quad_sim::sim::model_estimators;

/// Eight seeds of the experiment the thesis example runs with a hundred (the last-over-first
/// ratio is pooled over the flights, and two flights' pool varies by more than the claim's
/// margin): every claim holds (the
/// drag filter's velocity without fixes in still air and in wind, the wind with fixes and the
/// ground velocity through an outage, the torque-model Kalman attitude against the chapter 4
/// gyro-and-accelerometer filters, and at rest).
#[test]
fn model_based_estimators_meet_their_claims() {
    let out = model_estimators(8, 1).expect("scenarios set up");
    for row in &out.rows {
        println!(
            "{} {} {:?} {:?}",
            row.experiment,
            row.metric,
            row.value,
            row.claim.map(|c| c.bound)
        );
    }
    let failed: Vec<_> = out
        .rows
        .iter()
        .filter(|r| r.passes() == Some(false))
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
}
