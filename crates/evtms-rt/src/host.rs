//! What decides real-time quality on this host, measured before a run: the kernel's
//! preemption model, isolated cores, the CPU frequency governor, steal time (the hypervisor
//! running someone else) and the wake-up latency of a sleeping 1 ms loop, as `cyclictest`
//! measures it (sleep to an absolute time on the monotonic clock, then see how late the
//! thread woke). Files that a host does not have are reported as unknown, never an error.

use crate::pace::Histogram;
use serde::Serialize;
use std::path::Path;
use std::time::{Duration, Instant};

/// Longest wake-up measurement \[s\].
pub const MAX_MEASURE_S: f64 = 3600.0;

/// The kernel's preemption model.
#[derive(Debug, Clone, Serialize, PartialEq, Eq)]
pub struct Kernel {
    /// `uname -r`
    pub release: String,
    /// `uname -v` (the build string names the preemption model)
    pub version: String,
    /// PREEMPT_RT: `/sys/kernel/realtime` is 1 or the build string says PREEMPT_RT
    pub preempt_rt: bool,
    /// the preemption model in words: "PREEMPT_RT", "PREEMPT_DYNAMIC", "PREEMPT", "none"
    pub preemption: String,
}

/// Wake-up latency of a periodic sleep \[µs\].
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct WakeupLatency {
    /// measurement time \[s\]
    pub duration_s: f64,
    /// period of the loop \[µs\]
    pub period_us: f64,
    /// wake-ups measured
    pub samples: u64,
    /// median lateness \[µs\]
    pub p50_us: f64,
    /// 99th percentile \[µs\]
    pub p99_us: f64,
    /// largest \[µs\]
    pub max_us: f64,
    /// CPU time stolen by the hypervisor during the measurement, over all cores \[ms\]
    pub steal_ms: Option<f64>,
    /// the same as a share of the CPU time that passed on all cores \[%\]
    pub steal_pct: Option<f64>,
}

/// The host report of `evtms rt --check-host`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct HostReport {
    /// online cores
    pub cpus: usize,
    /// kernel and preemption model
    pub kernel: Kernel,
    /// `/sys/devices/system/cpu/isolated` (empty: none; `None`: not readable)
    pub isolated_cpus: Option<String>,
    /// `/sys/devices/system/cpu/nohz_full` (empty or "(null)": none)
    pub nohz_full: Option<String>,
    /// `isolcpus=`, `nohz_full=`, `rcu_nocbs=`, `threadirqs`, `preempt=` on the kernel command line
    pub cmdline_rt: Vec<String>,
    /// distinct CPU frequency governors of the cores (empty: no cpufreq, as in most VMs)
    pub governors: Vec<String>,
    /// measured wake-up latency
    pub wakeup: WakeupLatency,
    /// what limits real time here, in words
    pub verdict: Vec<String>,
}

fn read_trim(p: impl AsRef<Path>) -> Option<String> {
    std::fs::read_to_string(p).ok().map(|s| s.trim().to_string())
}

/// The kernel: `uname` and `/sys/kernel/realtime`.
pub fn kernel() -> Kernel {
    let (release, version) = uname();
    let rt_file = read_trim("/sys/kernel/realtime").is_some_and(|s| s == "1");
    let preempt_rt = rt_file || version.contains("PREEMPT_RT");
    let preemption = if preempt_rt {
        "PREEMPT_RT"
    } else if version.contains("PREEMPT_DYNAMIC") {
        "PREEMPT_DYNAMIC"
    } else if version.contains("PREEMPT") {
        "PREEMPT"
    } else {
        "none"
    };
    Kernel { release, version, preempt_rt, preemption: preemption.into() }
}

fn uname() -> (String, String) {
    #[cfg(unix)]
    {
        // SAFETY: utsname is plain bytes; uname fills it with NUL-terminated strings.
        let mut u: libc::utsname = unsafe { std::mem::zeroed() };
        if unsafe { libc::uname(&mut u) } == 0 {
            let s = |f: &[libc::c_char]| {
                let bytes: Vec<u8> = f.iter().take_while(|&&c| c != 0).map(|&c| c as u8).collect();
                String::from_utf8_lossy(&bytes).into_owned()
            };
            return (s(&u.release), s(&u.version));
        }
    }
    (String::new(), String::new())
}

fn governors() -> Vec<String> {
    let mut g: Vec<String> = std::fs::read_dir("/sys/devices/system/cpu")
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().strip_prefix("cpu").is_some_and(|n| n.parse::<u32>().is_ok()))
        .filter_map(|e| read_trim(e.path().join("cpufreq/scaling_governor")))
        .collect();
    g.sort();
    g.dedup();
    g
}

fn cmdline_rt() -> Vec<String> {
    let keys = ["isolcpus=", "nohz_full=", "rcu_nocbs=", "threadirqs", "preempt=", "irqaffinity="];
    read_trim("/proc/cmdline")
        .unwrap_or_default()
        .split_whitespace()
        .filter(|w| keys.iter().any(|k| w.starts_with(k)))
        .map(String::from)
        .collect()
}

/// Steal time and total time of all cores from `/proc/stat` \[clock ticks\].
fn steal_ticks() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/stat").ok()?;
    let line = text.lines().find(|l| l.starts_with("cpu "))?;
    let v: Vec<u64> = line.split_whitespace().skip(1).filter_map(|x| x.parse().ok()).collect();
    // user nice system idle iowait irq softirq steal [guest guest_nice, already in user]
    let total: u64 = v.iter().take(8).sum();
    Some((*v.get(7)?, total))
}

fn ticks_per_s() -> f64 {
    #[cfg(unix)]
    {
        // SAFETY: sysconf has no preconditions.
        let t = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
        if t > 0 {
            return t as f64;
        }
    }
    100.0
}

/// Sleeps to absolute times `period` apart on the monotonic clock for `duration`, recording
/// how late each wake-up is, with steal time from `/proc/stat` over the same span.
pub fn measure_wakeup(duration: Duration, period: Duration) -> WakeupLatency {
    let duration = duration.min(Duration::from_secs_f64(MAX_MEASURE_S));
    let period = period.max(Duration::from_micros(10));
    // 1 µs bins up to 100 ms; the maximum is exact
    let mut hist = Histogram::new(1000, 100_000);
    // the kernel's default timer slack (50 µs) would be measured otherwise; cyclictest runs
    // under SCHED_FIFO, where there is no slack
    let slack = TimerSlack::minimal();
    let steal0 = steal_ticks();
    let start = Instant::now();
    let mut target = start + period;
    while target <= start + duration {
        sleep_until(target);
        let late = Instant::now().saturating_duration_since(target);
        hist.record(late.as_nanos().min(u128::from(u64::MAX)) as u64);
        target += period;
        // a wake-up later than a whole period: start the next one from now (as cyclictest)
        let now = Instant::now();
        if target < now {
            target = now + period;
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    drop(slack);
    let steal = match (steal0, steal_ticks()) {
        (Some((s0, t0)), Some((s1, t1))) => {
            let hz = ticks_per_s();
            let ms = s1.saturating_sub(s0) as f64 / hz * 1e3;
            let total = t1.saturating_sub(t0) as f64;
            Some((ms, if total > 0.0 { 100.0 * s1.saturating_sub(s0) as f64 / total } else { 0.0 }))
        }
        _ => None,
    };
    let us = |ns: u64| ns as f64 * 1e-3;
    WakeupLatency {
        duration_s: elapsed,
        period_us: period.as_secs_f64() * 1e6,
        samples: hist.count(),
        p50_us: us(hist.quantile_ns(0.5)),
        p99_us: us(hist.quantile_ns(0.99)),
        max_us: us(hist.max_ns()),
        steal_ms: steal.map(|s| s.0),
        steal_pct: steal.map(|s| s.1),
    }
}

/// The calling thread's timer slack set to 1 ns while this lives, then restored.
struct TimerSlack(Option<libc::c_ulong>);

impl TimerSlack {
    fn minimal() -> Self {
        #[cfg(target_os = "linux")]
        {
            // SAFETY: prctl timer-slack calls on the calling thread with plain integer arguments.
            unsafe {
                let old = libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0);
                if old > 0 && libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) == 0 {
                    return Self(Some(old as libc::c_ulong));
                }
            }
        }
        Self(None)
    }
}

impl Drop for TimerSlack {
    fn drop(&mut self) {
        #[cfg(target_os = "linux")]
        if let Some(old) = self.0 {
            // SAFETY: as above, restoring the value read before.
            unsafe {
                libc::prctl(libc::PR_SET_TIMERSLACK, old, 0, 0, 0);
            }
        }
    }
}

fn sleep_until(target: Instant) {
    #[cfg(target_os = "linux")]
    {
        let now = Instant::now();
        if target <= now {
            return;
        }
        // CLOCK_MONOTONIC is the clock of Instant on Linux: an absolute sleep to that time
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: a valid timespec out-pointer.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        let left = target - now;
        let mut ns = ts.tv_nsec as i128 + left.subsec_nanos() as i128;
        let mut sec = ts.tv_sec as i128 + left.as_secs() as i128;
        sec += ns / 1_000_000_000;
        ns %= 1_000_000_000;
        let abs = libc::timespec { tv_sec: sec as libc::time_t, tv_nsec: ns as libc::c_long };
        // SAFETY: a valid timespec; EINTR just ends the sleep early (the lateness is then 0).
        unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &abs, std::ptr::null_mut()) };
    }
    #[cfg(not(target_os = "linux"))]
    {
        std::thread::sleep(target.saturating_duration_since(Instant::now()));
    }
}

/// The short host baseline measured before a run: preemption model and wake-up latency.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct HostBaseline {
    /// PREEMPT_RT kernel
    pub preempt_rt: bool,
    /// preemption model in words
    pub preemption: String,
    /// wake-up latency of a 1 ms loop
    pub wakeup: WakeupLatency,
}

/// Measures the baseline for `duration`.
pub fn host_baseline(duration: Duration) -> HostBaseline {
    let k = kernel();
    HostBaseline {
        preempt_rt: k.preempt_rt,
        preemption: k.preemption,
        wakeup: measure_wakeup(duration, Duration::from_millis(1)),
    }
}

/// Checks the host, measuring the wake-up latency of a 1 ms loop for `duration`.
pub fn check_host(duration: Duration) -> HostReport {
    let kernel = kernel();
    let isolated_cpus = read_trim("/sys/devices/system/cpu/isolated");
    let nohz_full = read_trim("/sys/devices/system/cpu/nohz_full");
    let cmdline_rt = cmdline_rt();
    let governors = governors();
    let wakeup = measure_wakeup(duration, Duration::from_millis(1));
    let cpus = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let mut verdict = Vec::new();
    if !kernel.preempt_rt {
        verdict.push(format!("kernel is not PREEMPT_RT ({}): wake-ups can wait for kernel code", kernel.preemption));
    }
    let none = |s: &Option<String>| s.as_deref().is_none_or(|v| v.is_empty() || v == "(null)");
    if none(&isolated_cpus) && none(&nohz_full) {
        verdict.push("no isolated cores (isolcpus, nohz_full): the loop shares its core with everything else".into());
    }
    if governors.iter().any(|g| g != "performance") {
        verdict
            .push(format!("CPU frequency governor {}: set `performance` for steady step times", governors.join(", ")));
    }
    if let Some(pct) = wakeup.steal_pct
        && pct > 0.5
    {
        verdict.push(format!("{pct:.1} % of CPU time stolen by the hypervisor: a virtual machine with overcommit"));
    }
    if wakeup.max_us > 1000.0 {
        verdict.push(format!(
            "worst wake-up {:.0} µs: longer than a 1 ms period, so this host itself misses periods whatever the model costs",
            wakeup.max_us
        ));
    }
    HostReport { cpus, kernel, isolated_cpus, nohz_full, cmdline_rt, governors, wakeup, verdict }
}

impl HostReport {
    /// The report as lines of text.
    pub fn to_text(&self) -> String {
        let w = &self.wakeup;
        let opt = |s: &Option<String>| match s.as_deref() {
            None => "unknown (no such file in this kernel)".to_string(),
            Some("") | Some("(null)") => "none".to_string(),
            Some(v) => v.to_string(),
        };
        let mut t = format!(
            "host: {} cores, kernel {} ({})\n  preemption       {}{}\n  isolated cores   {}; nohz_full {}{}\n  governor         {}\n",
            self.cpus,
            self.kernel.release,
            self.kernel.version,
            self.kernel.preemption,
            if self.kernel.preempt_rt { " (real-time kernel)" } else { "" },
            opt(&self.isolated_cpus),
            opt(&self.nohz_full),
            if self.cmdline_rt.is_empty() { String::new() } else { format!("; cmdline {}", self.cmdline_rt.join(" ")) },
            if self.governors.is_empty() { "unknown (no cpufreq)".to_string() } else { self.governors.join(", ") },
        );
        t += &format!(
            "  wake-up latency  p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs ({} wake-ups of a {:.0} µs loop in {:.1} s)\n",
            w.p50_us, w.p99_us, w.max_us, w.samples, w.period_us, w.duration_s
        );
        t += &match (w.steal_ms, w.steal_pct) {
            (Some(ms), Some(p)) => {
                format!("  steal time       {ms:.0} ms over the measurement ({p:.2} % of CPU time)\n")
            }
            _ => "  steal time       unknown (no /proc/stat)\n".to_string(),
        };
        if self.verdict.is_empty() {
            t += "  verdict          nothing found that limits real time\n";
        }
        for v in &self.verdict {
            t += &format!("  limits           {v}\n");
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_measurement_counts_its_wakeups_and_orders_its_quantiles() {
        let w = measure_wakeup(Duration::from_millis(100), Duration::from_millis(1));
        assert!(w.samples >= 10 && w.samples <= 100, "{}", w.samples);
        assert!(w.p50_us <= w.p99_us && w.p99_us <= w.max_us);
        assert!(w.duration_s >= 0.09);
    }

    #[test]
    fn the_report_reads_whatever_the_host_has() {
        let r = check_host(Duration::from_millis(20));
        let text = r.to_text();
        for k in ["preemption", "isolated cores", "governor", "wake-up latency", "steal time"] {
            assert!(text.contains(k), "{k} in {text}");
        }
        assert!(!r.kernel.preemption.is_empty());
    }
}
