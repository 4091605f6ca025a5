//! Issue 17 in the simulator: the model-based estimators beside realistic flights with drag.

use quad_sim::sim::model_estimators;

/// Two seeds of the experiment the thesis example runs with a hundred: every claim holds (the
/// drag filter's velocity without fixes, the wind with fixes, the torque-model Kalman
/// attitude against the chapter 4 gyro-and-accelerometer filters).
#[test]
fn model_based_estimators_meet_their_claims() {
    let out = model_estimators(2, 1).expect("scenarios set up");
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
