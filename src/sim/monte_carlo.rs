//! Monte Carlo over seeds on all cores (`std::thread::scope`), with median, 99th percentile and
//! worst metrics.

use core::sync::atomic::{AtomicUsize, Ordering};
use std::collections::BTreeMap;

use serde::Serialize;

use super::divergence::Divergence;
use super::metrics::{median_and_worst, no_worse_than_fraction};

/// Named metric values of one run (name, value, larger-is-worse).
pub type RunMetrics = Vec<(&'static str, f64, bool)>;

/// Median, 99th percentile and worst of one metric over the runs that completed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MetricStats {
    /// Median.
    pub median: f64,
    /// The value at least 99 % of the runs are no worse than (nearest rank: of 1000 runs, the
    /// 990th best), what "a flight stays within" is checked against.
    pub p99: f64,
    /// Worst (largest, or smallest for a larger-is-better metric).
    pub worst: f64,
    /// Seed of the worst run.
    pub worst_seed: u64,
}

/// The result of a Monte Carlo batch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarlo {
    /// Number of runs.
    pub runs: usize,
    /// The runs that diverged, with their seed and report.
    pub diverged: Vec<(u64, Divergence)>,
    /// Median, 99th percentile and worst per metric over the completed runs.
    pub stats: BTreeMap<&'static str, MetricStats>,
}

/// Run `run(seed)` for every seed on `threads` worker threads (0: all available cores) and
/// gather median, 99th percentile and worst of each metric.
///
/// Work is handed out one seed at a time from a shared counter, so a slow run does not stall
/// a thread's whole share; results do not depend on the thread count (each run depends only on
/// its seed).
///
/// # Example
/// ```
/// use quad_sim::sim::{monte_carlo, Divergence};
/// let mc = monte_carlo(&[1, 2, 3, 4, 5], 2, |seed| -> Result<_, Divergence> {
///     Ok(vec![("error", seed as f64, true)])
/// });
/// assert_eq!(mc.runs, 5);
/// assert!(mc.diverged.is_empty());
/// let s = mc.stats["error"];
/// assert_eq!((s.median, s.worst, s.worst_seed), (3.0, 5.0, 5));
/// ```
pub fn monte_carlo<F>(seeds: &[u64], threads: usize, run: F) -> MonteCarlo
where
    F: Fn(u64) -> Result<RunMetrics, Divergence> + Sync,
{
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, usize::from)
    } else {
        threads
    }
    .clamp(1, seeds.len().max(1));
    let next = AtomicUsize::new(0);
    let mut results: Vec<(usize, Result<RunMetrics, Divergence>)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut out = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&seed) = seeds.get(i) else { break };
                        out.push((i, run(seed)));
                    }
                    out
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| match w.join() {
                Ok(v) => v,
                Err(panic) => std::panic::resume_unwind(panic),
            })
            .collect()
    });
    results.sort_by_key(|(i, _)| *i);
    let mut diverged = Vec::new();
    // Per metric: larger-is-worse, and (value, seed) of every completed run.
    type Values = (bool, Vec<(f64, u64)>);
    let mut values: BTreeMap<&'static str, Values> = BTreeMap::new();
    for (i, r) in results {
        let seed = seeds[i];
        match r {
            Ok(metrics) => {
                for (name, v, larger_is_worse) in metrics {
                    values
                        .entry(name)
                        .or_insert((larger_is_worse, Vec::new()))
                        .1
                        .push((v, seed));
                }
            }
            Err(d) => diverged.push((seed, d)),
        }
    }
    let stats = values
        .into_iter()
        .filter_map(|(name, (larger, vs))| {
            let plain: Vec<f64> = vs.iter().map(|(v, _)| *v).collect();
            let (median, worst) = median_and_worst(&plain, larger)?;
            let p99 = no_worse_than_fraction(&plain, larger, 0.99)?;
            let worst_seed = vs.iter().find(|(v, _)| *v == worst).map_or(0, |(_, s)| *s);
            Some((
                name,
                MetricStats {
                    median,
                    p99,
                    worst,
                    worst_seed,
                },
            ))
        })
        .collect();
    MonteCarlo {
        runs: seeds.len(),
        diverged,
        stats,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::divergence::DivergenceReason;

    fn fake(seed: u64) -> Result<RunMetrics, Divergence> {
        if seed % 7 == 3 {
            return Err(Divergence {
                time_s: seed as f64,
                state: "roll_rad",
                value: 2.0,
                limit: 1.4,
                reason: DivergenceReason::LimitExceeded,
                detail: String::new(),
            });
        }
        Ok(vec![
            ("err", (seed % 11) as f64, true),
            ("margin", (seed % 5) as f64, false),
        ])
    }

    #[test]
    fn thread_count_does_not_change_the_result() {
        let seeds: Vec<u64> = (0..200).collect();
        let one = monte_carlo(&seeds, 1, fake);
        let two = monte_carlo(&seeds, 2, fake);
        let many = monte_carlo(&seeds, 7, fake);
        assert_eq!(one, two);
        assert_eq!(one, many);
        // Seeds 3, 10, 17, ...: 29 of 200 diverge, reported in seed order.
        assert_eq!(one.diverged.len(), 29);
        assert_eq!(one.diverged[1].0, 10);
        assert_eq!(one.stats["err"].worst, 10.0);
        assert_eq!(one.stats["margin"].worst, 0.0);
    }
}
