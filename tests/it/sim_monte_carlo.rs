//! Monte Carlo: realistic hover (10 s) and circle (one 20 s lap) flights over many seeds end
//! with no divergence, and 99 % of the circles stay within the thesis' 10 % (the worst is printed).
//!
//! Seeds: 1000 in release builds or when `QUAD_SIM_FULL=1` is set; 100 in debug builds
//! otherwise; `QUAD_SIM_SEEDS=N` sets the count explicitly. The full count:
//!
//! ```text
//! cargo test --release -p quad-sim --test it sim_monte_carlo::
//! ```

use quad_sim::sim::monte_carlo_flights;

fn seed_count() -> u64 {
    if let Some(n) = std::env::var("QUAD_SIM_SEEDS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        return n;
    }
    let full = std::env::var("QUAD_SIM_FULL").is_ok_and(|v| v == "1");
    if full || !cfg!(debug_assertions) {
        1000
    } else {
        100
    }
}

#[test]
fn realistic_hover_and_circle_never_diverge() {
    let n = seed_count();
    // Seeds unrelated to those of the other tests and of the example.
    let seeds: Vec<u64> = (0..n).map(|k| 0x5eed_0000 + k).collect();
    let (hover, circle) = monte_carlo_flights(&seeds, 0);
    assert_eq!(hover.runs as u64, n);
    assert_eq!(circle.runs as u64, n);
    for (seed, d) in hover.diverged.iter().chain(&circle.diverged) {
        eprintln!("seed {seed}: {d}");
    }
    assert!(
        hover.diverged.is_empty(),
        "{} hover runs diverged",
        hover.diverged.len()
    );
    assert!(
        circle.diverged.is_empty(),
        "{} circle runs diverged",
        circle.diverged.len()
    );
    let radial = circle.stats["circle_rms_radial_error_pct"];
    eprintln!(
        "{n} seeds: circle radial error median {:.2} %, 99 % of flights within {:.2} %, worst {:.2} % (seed {}); hover position error median {:.4} m, worst {:.4} m",
        radial.median,
        radial.p99,
        radial.worst,
        radial.worst_seed,
        hover.stats["hover_rms_position_error_m"].median,
        hover.stats["hover_rms_position_error_m"].worst,
    );
    // The thesis' "precise within 10%" (section 5.4) is about one flight: checked as 99 % of
    // the seeded flights. With Table 3.2's measured Kinect noise a few of 1000 seeds go beyond
    // it (docs/experiments.md, "Monte Carlo"); the worst is printed above, not bounded.
    assert!(radial.p99 <= 10.0, "circle: {radial:?}");
    // The camera noise (2.5 cm on x, 2.6 cm on y as Table 3.2 measured it) through the 0.1 s
    // low-pass and the loop leaves the hover a few centimetres off its point
    // (docs/experiments.md); 8 cm, a third of the hull's radius, would be a hover visibly
    // wandering off its point.
    assert!(hover.stats["hover_rms_position_error_m"].worst <= 0.08);
}
