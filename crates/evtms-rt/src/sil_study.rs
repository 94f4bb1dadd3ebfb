//! The split software-in-the-loop study (`evtms sil`): the monolithic reference, the shim,
//! the two node processes (spawned from a command the caller gives), and the comparison of
//! the TMS node's series with the reference.
//!
//! The caller builds the models (this crate does not read layouts or vehicles) and says how
//! to start a node; everything else happens here.

use crate::pace::Pace;
use crate::runner::{RtOptions, RtReport, rt_driver, run_rt};
use crate::sil::{DriveNodeReport, Shim, ShimOptions, ShimReport, drive_link, linger, run_drive_node, tms_link};
use evtms_core::powertrain::CycleDrive;
use evtms_core::system::Observed;
use evtms_core::tms::coupled::CoupledModel;
use evtms_solve::{MemorySink, Sink};
use serde::Serialize;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a node waits for a silent peer before its safe state (wall clock) \[s\].
pub const NODE_TIMEOUT_S: f64 = 5.0;
/// Lockstep retransmission after this silence.
pub const RETRANSMIT: Duration = Duration::from_millis(2);

/// Why the study failed.
#[derive(Debug, thiserror::Error)]
pub enum SilStudyError {
    /// A file or socket operation failed.
    #[error("{what}: {source}")]
    Io {
        /// what was being done
        what: String,
        /// the error
        source: std::io::Error,
    },
    /// A node process ended with a failure.
    #[error("the {role} process failed: {stderr}")]
    Node {
        /// `drive` or `tms`
        role: &'static str,
        /// what it printed on stderr
        stderr: String,
    },
    /// A node's report is not what a node writes.
    #[error("{path}: {message}")]
    Report {
        /// the report file
        path: String,
        /// the problem
        message: String,
    },
    /// The monolithic reference or a node model could not be stepped.
    #[error(transparent)]
    Run(#[from] evtms_solve::run::RunError),
    /// The drive model could not be stepped.
    #[error(transparent)]
    Solve(#[from] evtms_solve::SolveError),
    /// The shim thread ended abnormally.
    #[error("the shim thread panicked")]
    Shim,
}

fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> SilStudyError {
    let what = what.into();
    move |source| SilStudyError::Io { what, source }
}

/// Settings of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct SilStudy {
    /// layout name (for the report)
    pub layout: String,
    /// cycle name (for the report)
    pub cycle: String,
    /// fixed step of both nodes and the reference \[ms\]
    pub step_ms: f64,
    /// simulated time \[s\]
    pub duration_s: f64,
    /// start time of the cycle \[s\]
    pub t_start: f64,
    /// one-way latency the shim adds, in simulated time \[ms\]
    pub latency_ms: f64,
    /// share of datagrams the shim drops, each direction \[%\]
    pub loss_pct: f64,
    /// seed of the shim's loss
    pub seed: u64,
}

/// How to start a node: a program and the arguments both nodes share; the study adds
/// `--role drive|tms --shim ADDR --out DIR`.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeCommand {
    /// the program (the `evtms` executable)
    pub program: PathBuf,
    /// the shared arguments (subcommand, layout, cycle, step, duration, conditions)
    pub args: Vec<String>,
}

/// The comparison of the split run with the monolithic one (`evtms sil --json`).
#[derive(Debug, Clone, Serialize)]
pub struct SilComparison {
    /// layout
    pub layout: String,
    /// cycle
    pub cycle: String,
    /// step \[ms\]
    pub step_ms: f64,
    /// simulated time \[s\]
    pub simulated_s: f64,
    /// one-way latency \[ms\]
    pub latency_ms: f64,
    /// loss \[%\]
    pub loss_pct: f64,
    /// largest |split − monolithic| over every component temperature and sample \[K\]
    pub temp_diff_max_k: f64,
    /// the column where it is
    pub temp_diff_column: String,
    /// the time where it is \[s\]
    pub temp_diff_time_s: f64,
    /// pump energy of the split run \[kJ\]
    pub pump_energy_split_kj: f64,
    /// pump energy of the monolithic run \[kJ\]
    pub pump_energy_monolithic_kj: f64,
    /// split against monolithic pump energy \[%\]
    pub pump_energy_diff_pct: f64,
    /// shim counters
    pub shim: ShimReport,
    /// the drive node's report
    pub drive: serde_json::Value,
    /// the TMS node's report
    pub tms: serde_json::Value,
    /// wall-clock time of the study \[s\]
    pub wall_s: f64,
}

/// Runs the study: the monolithic reference `mono` (from state `x`), the shim, both nodes
/// (their files under `dir/drive` and `dir/tms`), and the comparison.
pub fn run_study(
    study: &SilStudy,
    mono: CoupledModel,
    x: Vec<f64>,
    node: &NodeCommand,
    dir: &Path,
) -> Result<SilComparison, SilStudyError> {
    let start = Instant::now();
    let h = study.step_ms * 1e-3;
    let opts = RtOptions {
        step: h,
        duration: study.duration_s,
        pace: Pace::Fast,
        sample_dt: Some(1.0),
        ..RtOptions::default()
    };
    let mut reference = MemorySink::default();
    let mut d = rt_driver(mono, x, study.t_start, &opts, None, None)?;
    run_rt(&mut d, None, &opts, &mut reference)?;
    let shim = Shim::bind().map_err(io("binding the shim on loopback"))?;
    let drive_addr = shim.drive_addr().map_err(io("the shim's address"))?;
    let tms_addr = shim.tms_addr().map_err(io("the shim's address"))?;
    let stop = Arc::new(AtomicBool::new(false));
    let shim_opts = ShimOptions {
        latency: study.latency_ms * 1e-3,
        loss: study.loss_pct / 100.0,
        seed: study.seed,
        simulated_time: true,
    };
    let stop2 = Arc::clone(&stop);
    let shim_thread = std::thread::spawn(move || shim.run(shim_opts, stop2));
    let spawn = |role: &'static str, addr: SocketAddr| {
        let mut c = Command::new(&node.program);
        c.args(&node.args);
        c.args(["--role", role, "--shim", &addr.to_string()]);
        c.arg("--out").arg(dir.join(role));
        c.stdout(Stdio::null()).stderr(Stdio::piped());
        c.spawn().map_err(io(format!("starting the {role} process")))
    };
    let outputs = spawn("drive", drive_addr).and_then(|d| {
        let t = spawn("tms", tms_addr);
        let d_out = d.wait_with_output().map_err(io("waiting for the drive process"));
        let t_out = t.and_then(|t| t.wait_with_output().map_err(io("waiting for the tms process")));
        Ok((d_out?, t_out?))
    });
    stop.store(true, Ordering::Relaxed);
    let shim_report = shim_thread.join().map_err(|_| SilStudyError::Shim)?;
    let (d_out, t_out) = outputs?;
    for (role, o) in [("drive", &d_out), ("tms", &t_out)] {
        if !o.status.success() {
            return Err(SilStudyError::Node { role, stderr: String::from_utf8_lossy(&o.stderr).trim().to_string() });
        }
    }
    let drive = read_json(&dir.join("drive").join("report.json"))?;
    let tms = read_json(&dir.join("tms").join("report.json"))?;
    let split = read_csv(&dir.join("tms").join("timeseries.csv"))?;
    let cmp = compare(&reference, &split);
    Ok(SilComparison {
        layout: study.layout.clone(),
        cycle: study.cycle.clone(),
        step_ms: study.step_ms,
        simulated_s: study.duration_s,
        latency_ms: study.latency_ms,
        loss_pct: study.loss_pct,
        temp_diff_max_k: cmp.temp_diff_max_k,
        temp_diff_column: cmp.column,
        temp_diff_time_s: cmp.time_s,
        pump_energy_split_kj: cmp.pump_energy_split_kj,
        pump_energy_monolithic_kj: cmp.pump_energy_monolithic_kj,
        pump_energy_diff_pct: 100.0 * (cmp.pump_energy_split_kj / cmp.pump_energy_monolithic_kj - 1.0),
        shim: shim_report,
        drive,
        tms,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Runs the drive node: the vehicle over its cycle, linked to the shim at `shim`.
pub fn drive_node(
    drive: CycleDrive,
    shim: SocketAddr,
    step: f64,
    duration: f64,
) -> Result<DriveNodeReport, SilStudyError> {
    let columns = drive.output_names();
    let mut link = drive_link(shim, NODE_TIMEOUT_S, &columns).map_err(io("the drive node's link"))?;
    Ok(run_drive_node(drive, &mut link, step, duration, RETRANSMIT)?)
}

/// Runs the TMS node: `model` from state `x` at `t0`, lockstep with the drive node through
/// the shim at `shim`, its 1 Hz rows into `sink`.
pub fn tms_node(
    model: CoupledModel,
    x: Vec<f64>,
    t0: f64,
    shim: SocketAddr,
    step: f64,
    duration: f64,
    sink: &mut dyn Sink,
) -> Result<RtReport, SilStudyError> {
    let columns = model.output_names();
    let inputs = evtms_core::schema::tms_inputs(&model.tms, evtms_core::units::k_to_c(model.ambient));
    let mut link = tms_link(shim, NODE_TIMEOUT_S, &inputs, &columns).map_err(io("the tms node's link"))?;
    let opts = RtOptions {
        step,
        duration,
        pace: Pace::Fast,
        sample_dt: Some(1.0),
        lockstep: Some(0.0),
        retransmit: RETRANSMIT,
        ..RtOptions::default()
    };
    let mut d = rt_driver(model, x, t0, &opts, Some(&link.map), None)?;
    let rep = run_rt(&mut d, Some(&mut link), &opts, sink)?;
    linger(&mut link, Duration::from_millis(50));
    Ok(rep)
}

fn read_json(path: &Path) -> Result<serde_json::Value, SilStudyError> {
    let text = std::fs::read_to_string(path).map_err(io(format!("reading {}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| SilStudyError::Report { path: path.display().to_string(), message: e.to_string() })
}

/// The CSV time series of a node (written by the caller's sink: a header, then numbers).
pub fn read_csv(path: &Path) -> Result<MemorySink, SilStudyError> {
    let text = std::fs::read_to_string(path).map_err(io(format!("reading {}", path.display())))?;
    Ok(parse_csv(&text))
}

fn parse_csv(text: &str) -> MemorySink {
    let mut lines = text.lines();
    let columns: Vec<String> = lines.next().unwrap_or_default().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap_or(f64::NAN)).collect()).collect();
    MemorySink { columns, rows }
}

/// What [`compare`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// largest temperature difference \[K\]
    pub temp_diff_max_k: f64,
    /// its column
    pub column: String,
    /// its time \[s\]
    pub time_s: f64,
    /// pump energy of the split series \[kJ\]
    pub pump_energy_split_kj: f64,
    /// pump energy of the reference \[kJ\]
    pub pump_energy_monolithic_kj: f64,
}

/// Largest temperature difference (every `*_c` column but the ambient, at the samples of
/// equal time) and the pump energies (trapezoids of the 1 Hz pump power).
pub fn compare(reference: &MemorySink, split: &MemorySink) -> Difference {
    let mut worst = (0.0, String::new(), f64::NAN);
    let t_ref = reference.col("time_s").unwrap_or(0);
    let t_split = split.col("time_s").unwrap_or(0);
    for (ci, name) in split.columns.iter().enumerate() {
        if !name.ends_with("_c") || name == "ambient_c" {
            continue;
        }
        let Some(cr) = reference.col(name) else { continue };
        for (rs, rr) in split.rows.iter().zip(&reference.rows) {
            let (Some(ts), Some(tr), Some(vs), Some(vr)) = (rs.get(t_split), rr.get(t_ref), rs.get(ci), rr.get(cr))
            else {
                continue;
            };
            if (ts - tr).abs() > 1e-6 {
                continue;
            }
            let d = (vs - vr).abs();
            if d > worst.0 || d.is_nan() {
                worst = (d, name.clone(), *ts);
            }
        }
    }
    let energy = |m: &MemorySink| -> f64 {
        let (Some(t), Some(p)) = (m.col("time_s"), m.col("pump_power_w")) else { return f64::NAN };
        let at = |r: &[f64], i: usize| r.get(i).copied().unwrap_or(f64::NAN);
        m.rows.windows(2).map(|w| 0.5 * (at(&w[0], p) + at(&w[1], p)) * (at(&w[1], t) - at(&w[0], t))).sum::<f64>()
            * 1e-3
    };
    Difference {
        temp_diff_max_k: worst.0,
        column: worst.1,
        time_s: worst.2,
        pump_energy_split_kj: energy(split),
        pump_energy_monolithic_kj: energy(reference),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_comparison_finds_the_largest_difference_and_integrates_the_pump_power() {
        let reference =
            parse_csv("time_s,motor_FL_body_c,ambient_c,pump_power_w\n0,20,25,100\n1,21,25,100\n2,22,25,300\n");
        let split =
            parse_csv("time_s,motor_FL_body_c,ambient_c,pump_power_w\n0,20,99,100\n1,21.5,99,100\n2,22.1,99,300\n");
        let d = compare(&reference, &split);
        assert!((d.temp_diff_max_k - 0.5).abs() < 1e-12, "{d:?}");
        assert_eq!((d.column.as_str(), d.time_s), ("motor_FL_body_c", 1.0));
        // 100 W for 1 s, then a ramp 100 → 300 W over 1 s: 0.1 + 0.2 kJ
        assert!((d.pump_energy_monolithic_kj - 0.3).abs() < 1e-12);
        assert_eq!(d.pump_energy_split_kj, d.pump_energy_monolithic_kj);
    }

    #[test]
    fn short_or_ragged_rows_are_skipped_not_a_panic() {
        let reference = parse_csv("time_s,x_c\n0,1\n1\n");
        let split = parse_csv("time_s,x_c\n0\n1,2,3\n");
        let d = compare(&reference, &split);
        assert_eq!(d.temp_diff_max_k, 0.0);
    }
}
