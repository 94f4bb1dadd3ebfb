//! Pacing steps against a monotonic clock, and the statistics of a real-time run.
//!
//! A paced loop runs step k in the period [t0 + k·h, t0 + (k+1)·h): it computes, does its
//! I/O, then waits for the next period boundary, sleeping until a margin before it and
//! spinning for the last stretch (sleep wake-up latency on a general-purpose OS is tens to
//! hundreds of microseconds; the spin absorbs it). A step that finishes after its deadline
//! is an overrun; the loop then continues with the next period boundary still ahead of it
//! (it never tries to catch up by running steps back to back).

use serde::Serialize;
use std::time::{Duration, Instant};

/// How a loop is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Pace {
    /// one step per period of wall-clock time
    Realtime,
    /// as fast as possible (verification)
    Fast,
}

/// Waits for period boundaries.
#[derive(Debug, Clone)]
pub struct Pacer {
    start: Instant,
    period: Duration,
    spin: Duration,
    k: u64,
}

impl Pacer {
    /// A pacer with period `period`, starting now; `spin` is the stretch before each boundary
    /// spent spinning instead of sleeping.
    pub fn new(period: Duration, spin: Duration) -> Self {
        Self { start: Instant::now(), period, spin, k: 0 }
    }
    /// Restarts the periods from now.
    pub fn restart(&mut self) {
        self.start = Instant::now();
        self.k = 0;
    }
    /// The deadline of the current step (end of its period).
    #[inline]
    pub fn deadline(&self) -> Instant {
        self.start + self.period.mul_f64((self.k + 1) as f64)
    }
    /// The start of the current step's period.
    #[inline]
    pub fn period_start(&self) -> Instant {
        self.start + self.period.mul_f64(self.k as f64)
    }
    /// Waits for the end of the current period and moves to the next; if the boundary has
    /// already passed (an overrun), moves on to the first boundary still ahead, skipping the
    /// missed periods. Returns the number of periods skipped.
    pub fn wait(&mut self) -> u64 {
        let deadline = self.deadline();
        let now = Instant::now();
        if now >= deadline {
            let late = now.duration_since(self.start).as_secs_f64() / self.period.as_secs_f64();
            let next = late.floor() as u64;
            let skipped = next - self.k;
            self.k = next;
            return skipped;
        }
        let left = deadline - now;
        if left > self.spin {
            std::thread::sleep(left - self.spin);
        }
        while Instant::now() < deadline {
            std::hint::spin_loop();
        }
        self.k += 1;
        0
    }
}

/// A histogram of durations in fixed bins (no allocation after creation): exact maximum,
/// percentiles to the bin width.
#[derive(Debug, Clone)]
pub struct Histogram {
    bin_ns: u64,
    bins: Vec<u64>,
    count: u64,
    max_ns: u64,
    sum_ns: u128,
}

impl Histogram {
    /// `bins` bins of `bin_ns` nanoseconds each (longer durations go to the last bin; the
    /// maximum is kept exactly).
    pub fn new(bin_ns: u64, bins: usize) -> Self {
        Self { bin_ns: bin_ns.max(1), bins: vec![0; bins.max(1)], count: 0, max_ns: 0, sum_ns: 0 }
    }
    /// Records one duration \[ns\].
    #[inline]
    pub fn record(&mut self, ns: u64) {
        let i = ((ns / self.bin_ns) as usize).min(self.bins.len() - 1);
        self.bins[i] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns += ns as u128;
    }
    /// Durations recorded.
    pub fn count(&self) -> u64 {
        self.count
    }
    /// Largest duration \[ns\].
    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }
    /// Mean duration \[ns\].
    pub fn mean_ns(&self) -> f64 {
        if self.count == 0 { 0.0 } else { self.sum_ns as f64 / self.count as f64 }
    }
    /// The `q`-quantile (0…1), the upper edge of its bin (capped at the maximum) \[ns\].
    pub fn quantile_ns(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let target = (q.clamp(0.0, 1.0) * self.count as f64).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (i, &c) in self.bins.iter().enumerate() {
            seen += c;
            if seen >= target {
                return ((i as u64 + 1) * self.bin_ns).min(self.max_ns);
            }
        }
        self.max_ns
    }
}

/// Statistics of a real-time run, in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimingSummary {
    /// steps timed
    pub steps: u64,
    /// step compute time: median \[µs\]
    pub compute_p50_us: f64,
    /// step compute time: 99th percentile \[µs\]
    pub compute_p99_us: f64,
    /// step compute time: largest \[µs\]
    pub compute_max_us: f64,
    /// step compute time: mean \[µs\]
    pub compute_mean_us: f64,
    /// lateness of step starts against their period boundary: 99th percentile \[µs\]
    pub jitter_p99_us: f64,
    /// lateness of step starts: largest \[µs\]
    pub jitter_max_us: f64,
    /// steps that finished after their deadline
    pub overruns: u64,
    /// longest run of consecutive overruns
    pub overrun_run_max: u64,
}

/// Collects step timings (allocation-free after creation).
#[derive(Debug, Clone)]
pub struct StepTimer {
    compute: Histogram,
    jitter: Histogram,
    overruns: u64,
    run: u64,
    run_max: u64,
}

impl Default for StepTimer {
    fn default() -> Self {
        // 0.1 µs bins up to 1 ms of compute, 1 µs bins up to 10 ms of jitter
        Self {
            compute: Histogram::new(100, 10_000),
            jitter: Histogram::new(1000, 10_000),
            overruns: 0,
            run: 0,
            run_max: 0,
        }
    }
}

impl StepTimer {
    /// Records a step that took `compute` and started `lateness` after its period began;
    /// `overrun`: it finished after its deadline.
    #[inline]
    pub fn record(&mut self, compute: Duration, lateness: Duration, overrun: bool) {
        self.compute.record(compute.as_nanos() as u64);
        self.jitter.record(lateness.as_nanos() as u64);
        if overrun {
            self.overruns += 1;
            self.run += 1;
            self.run_max = self.run_max.max(self.run);
        } else {
            self.run = 0;
        }
    }
    /// Records the compute time of an unpaced step.
    #[inline]
    pub fn record_compute(&mut self, compute: Duration) {
        self.compute.record(compute.as_nanos() as u64);
    }
    /// The summary.
    pub fn summary(&self) -> TimingSummary {
        let us = |ns: u64| ns as f64 * 1e-3;
        TimingSummary {
            steps: self.compute.count(),
            compute_p50_us: us(self.compute.quantile_ns(0.5)),
            compute_p99_us: us(self.compute.quantile_ns(0.99)),
            compute_max_us: us(self.compute.max_ns()),
            compute_mean_us: self.compute.mean_ns() * 1e-3,
            jitter_p99_us: us(self.jitter.quantile_ns(0.99)),
            jitter_max_us: us(self.jitter.max_ns()),
            overruns: self.overruns,
            overrun_run_max: self.run_max,
        }
    }
}

/// Asks the OS for what a real-time loop wants: SCHED_FIFO scheduling, memory locked in RAM
/// (no page faults), the thread on one core. Returns what was granted, in words (an
/// unprivileged process gets none of it; the loop runs anyway).
pub fn realtime_priority() -> String {
    #[cfg(target_os = "linux")]
    {
        let mut got = Vec::new();
        // SAFETY: plain syscalls on the calling thread/process with valid arguments.
        unsafe {
            let p = libc::sched_param { sched_priority: 80 };
            if libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) == 0 {
                got.push("SCHED_FIFO 80");
            }
            if libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0 {
                got.push("memory locked");
            }
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            let cpu = (libc::sysconf(libc::_SC_NPROCESSORS_ONLN) - 1).max(0) as usize;
            libc::CPU_SET(cpu, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
                got.push("pinned to the last core");
            }
        }
        if got.is_empty() { "none (not permitted)".into() } else { got.join(", ") }
    }
    #[cfg(not(target_os = "linux"))]
    {
        "none (Linux only)".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_quantiles_bracket_the_samples() {
        let mut h = Histogram::new(100, 1000);
        for i in 1..=1000u64 {
            h.record(i * 10); // 10 ns … 10 µs
        }
        assert_eq!(h.max_ns(), 10_000);
        let p50 = h.quantile_ns(0.5);
        assert!((5000..=5100).contains(&p50), "{p50}");
        let p99 = h.quantile_ns(0.99);
        assert!((9900..=10_000).contains(&p99), "{p99}");
        assert!((h.mean_ns() - 5005.0).abs() < 1e-9);
    }

    #[test]
    fn overrun_runs_are_counted() {
        let mut t = StepTimer::default();
        let d = Duration::from_micros(5);
        for over in [false, true, true, false, true, true, true, false] {
            t.record(d, Duration::ZERO, over);
        }
        let s = t.summary();
        assert_eq!(s.overruns, 5);
        assert_eq!(s.overrun_run_max, 3);
    }

    #[test]
    fn pacer_keeps_the_period_and_skips_missed_ones() {
        let period = Duration::from_millis(2);
        let mut p = Pacer::new(period, Duration::from_micros(300));
        let t0 = Instant::now();
        for _ in 0..5 {
            assert_eq!(p.wait(), 0);
        }
        let el = t0.elapsed();
        assert!(el >= Duration::from_millis(10) - Duration::from_micros(100), "{el:?}");
        // a step that takes three periods skips the missed boundaries
        std::thread::sleep(Duration::from_millis(7));
        assert!(p.wait() >= 2);
        assert!(p.deadline() > Instant::now());
    }
}
