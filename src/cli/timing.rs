//! `--bench-repeat`: times an in-memory computation N times with the wall clock, for the
//! benchmark scripts (`scripts/bench/*.py`) that compare us with numpy and OpenCV in one run.
//! The CLI is the only place that reads the wall clock; the library never does.

use anyhow::{Result, bail};
use serde::Serialize;
use std::time::Instant;

/// Wall time of the repeated runs, in milliseconds (`timing_ms` in the JSON outputs).
#[derive(Debug, Serialize)]
pub struct Timing {
    /// Median run time (mean of the two middle runs for an even count).
    pub median: f64,
    /// Fastest run.
    pub min: f64,
    /// Number of runs.
    pub repeats: usize,
}

/// Runs `f` `repeats` times (at least once) and returns its last result with the timing.
pub fn time_repeats<T>(repeats: usize, mut f: impl FnMut() -> Result<T>) -> Result<(T, Timing)> {
    if repeats == 0 {
        bail!("--bench-repeat must be >= 1");
    }
    let mut times_ms = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let start = Instant::now();
        let value = std::hint::black_box(f()?);
        times_ms.push(start.elapsed().as_secs_f64() * 1e3);
        last = Some(value);
    }
    let Some(last) = last else {
        bail!("no timing runs");
    };
    times_ms.sort_by(f64::total_cmp);
    let mid = times_ms.len() / 2;
    let median = if times_ms.len() % 2 == 1 {
        times_ms[mid]
    } else {
        0.5 * (times_ms[mid - 1] + times_ms[mid])
    };
    let timing = Timing {
        median,
        min: times_ms[0],
        repeats,
    };
    Ok((last, timing))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_runs_and_orders_min_below_median() {
        let mut calls = 0;
        let (last, timing) = time_repeats(4, || {
            calls += 1;
            Ok(calls)
        })
        .expect("timing");
        assert_eq!((last, calls, timing.repeats), (4, 4, 4));
        assert!(timing.min <= timing.median);
    }

    #[test]
    fn zero_repeats_and_failures_are_errors() {
        assert!(time_repeats(0, || Ok(())).is_err());
        assert!(time_repeats(3, || -> Result<()> { bail!("boom") }).is_err());
    }
}
