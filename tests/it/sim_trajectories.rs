//! Issue 18 in the simulator: the feed-forward and geometric controllers against the cascade
//! on the square, the figure eight and the thesis circle (perfect mode), and the two cascades
//! through the FlightController on the square and the circle (realistic mode).

use quad_sim::sim::{Outcome, trajectory_tracking};

/// Every run flies to its end, and every claim holds: the feed-forward and geometric runs
/// track within 5 cm RMS and at most half the cascade's error on the square and the figure
/// eight in perfect mode; in realistic mode the feed-forward cascade at most half the
/// cascade's error on the square and within 10 cm on the circle.
#[test]
fn feed_forward_and_geometric_track_within_the_claims() {
    let out = trajectory_tracking().expect("scenarios set up");
    for run in &out.runs {
        assert!(
            matches!(run.outcome, Outcome::Completed),
            "{}: {:?}",
            run.scenario.name,
            run.outcome
        );
    }
    for row in &out.rows {
        println!(
            "{} {} {:?} {:?}",
            row.experiment, row.metric, row.value, row.claim
        );
    }
    let failed: Vec<_> = out
        .rows
        .iter()
        .filter(|r| r.passes() == Some(false))
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
    // The comparison means something: the cascade itself lags by more than the bound.
    let cascaded = out
        .rows
        .iter()
        .find(|r| r.experiment == "trajectory_square_cascaded")
        .and_then(|r| r.value)
        .expect("the cascade's row");
    assert!(cascaded > 0.05, "cascade on the square: {cascaded} m");
}
