//! `evtms sil`: split software-in-the-loop. The model runs as two processes, "drive" and
//! "tms", coupled over UDP through a delay-and-loss shim, and the result is compared with the
//! monolithic model stepped the same way.

use super::conditions::ConditionArgs;
use crate::UsageError;
use crate::output::{ScratchDir, out_dir, write_json};
use anyhow::{Context, Result, bail};
use evtms_core::powertrain::CycleDrive;
use evtms_core::system::Observed;
use evtms_core::tms::coupled::Source;
use evtms_io::csv_sink::CsvSink;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::load_vehicle;
use evtms_rt::pace::Pace;
use evtms_rt::runner::{RtOptions, run_rt};
use evtms_rt::sil::{Shim, ShimOptions, ShimReport, drive_link, run_drive_node, tms_link};
use evtms_solve::MemorySink;
use evtms_study::run::{build, build_with};
use serde::Serialize;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Split software-in-the-loop: drive and TMS as two processes over UDP, against the monolithic model
#[derive(clap::Args)]
pub struct Args {
    /// Layout: a built-in name or a layout TOML file
    #[arg(long, value_name = "NAME|FILE")]
    layout: String,
    /// Driving cycle of the drive process
    #[arg(long, value_name = "NAME|FILE")]
    cycle: String,
    /// One-way latency the shim adds, in simulated time [ms] (a multiple of the step)
    #[arg(long, default_value_t = 0.0, value_name = "MS", allow_negative_numbers = true)]
    latency_ms: f64,
    /// Share of datagrams the shim drops, each direction [%]
    #[arg(long, default_value_t = 0.0, value_name = "P", allow_negative_numbers = true)]
    loss_pct: f64,
    /// Seed of the shim's loss
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Fixed step of both processes and of the exchange [ms]
    #[arg(long, default_value_t = 1.0, value_name = "MS", allow_negative_numbers = true)]
    step_ms: f64,
    /// Simulated time [s] (default: the whole cycle)
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    duration_s: Option<f64>,
    #[command(flatten)]
    conditions: ConditionArgs,
    /// Print the comparison as one JSON object on stdout
    #[arg(long)]
    json: bool,
    /// Write comparison.json, the TMS process's timeseries.csv and the reference's to this directory
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// One node of a split run (started by `evtms sil`; not for direct use)
#[derive(clap::Args)]
pub struct NodeArgs {
    /// `drive` or `tms`
    #[arg(long)]
    role: String,
    /// the shim's address for this node
    #[arg(long)]
    shim: SocketAddr,
    #[arg(long)]
    layout: String,
    #[arg(long)]
    cycle: String,
    #[arg(long)]
    step_ms: f64,
    #[arg(long)]
    duration_s: f64,
    #[command(flatten)]
    conditions: ConditionArgs,
    /// directory for this node's report (and the TMS's time series)
    #[arg(long)]
    out: PathBuf,
}

/// How long a node waits for a silent peer before its safe state (wall clock) [s].
const NODE_TIMEOUT_S: f64 = 5.0;
/// Lockstep retransmission after this silence.
const RETRANSMIT: Duration = Duration::from_millis(2);

#[derive(Serialize)]
struct Comparison {
    layout: String,
    cycle: String,
    step_ms: f64,
    simulated_s: f64,
    latency_ms: f64,
    loss_pct: f64,
    /// largest |split − monolithic| over every component temperature and sample [K]
    temp_diff_max_k: f64,
    /// where it is
    temp_diff_column: String,
    temp_diff_time_s: f64,
    /// pump energy of split and monolithic [kJ]
    pump_energy_split_kj: f64,
    pump_energy_monolithic_kj: f64,
    pump_energy_diff_pct: f64,
    shim: ShimReport,
    drive: serde_json::Value,
    tms: serde_json::Value,
    wall_s: f64,
}

pub fn run(a: Args) -> Result<()> {
    let start = Instant::now();
    let cond = a.conditions.conditions()?;
    if !(a.step_ms.is_finite() && (0.1..=100.0).contains(&a.step_ms)) {
        return Err(UsageError(format!("--step-ms {}: must lie in 0.1…100 ms", a.step_ms)).into());
    }
    if !(a.latency_ms.is_finite() && (0.0..=10_000.0).contains(&a.latency_ms)) {
        return Err(UsageError(format!("--latency-ms {}: must lie in 0…10000 ms", a.latency_ms)).into());
    }
    let steps_latency = a.latency_ms / a.step_ms;
    if (steps_latency - steps_latency.round()).abs() > 1e-9 {
        return Err(UsageError(format!(
            "--latency-ms {}: must be a multiple of --step-ms {}",
            a.latency_ms, a.step_ms
        ))
        .into());
    }
    if !(a.loss_pct.is_finite() && (0.0..=50.0).contains(&a.loss_pct)) {
        return Err(UsageError(format!("--loss-pct {}: must lie in 0…50 %", a.loss_pct)).into());
    }
    let layout = load_layout(&a.layout, a.conditions.components.as_deref())?.layout;
    let vehicle = load_vehicle(a.conditions.vehicle.as_deref())?;
    let cycle = load_cycle(&a.cycle)?;
    let full = cycle.t_end() - cycle.t_start();
    let duration = a.duration_s.unwrap_or(full);
    if !(duration.is_finite() && duration > 0.0 && duration <= full + 1e-9) {
        return Err(UsageError(format!("--duration-s {duration}: must lie in (0, {full}] s (the cycle)")).into());
    }
    let dir = match &a.out {
        Some(d) => out_dir(d)?,
        None => {
            let d = std::env::temp_dir().join(format!("evtms-sil-{}", std::process::id()));
            out_dir(&d)?
        }
    };
    // without --out the node files are scratch: removed however the run ends
    let _scratch = a.out.is_none().then(|| ScratchDir(dir.clone()));
    // the reference: the monolithic model with the same fixed step
    let h = a.step_ms * 1e-3;
    let (mut mono, mut xm) = build(&layout, &vehicle, &cycle, &cond);
    let opts = RtOptions { step: h, duration, pace: Pace::Fast, sample_dt: Some(1.0), ..RtOptions::default() };
    let mut reference = MemorySink::default();
    run_rt(&mut mono, &mut xm, cycle.t_start(), None, None, vehicle.vehicle.wheel_radius_m, &opts, &mut reference)?;
    // the shim and the two processes
    let shim = Shim::bind().context("binding the shim on loopback")?;
    let (drive_addr, tms_addr) = (shim.drive_addr()?, shim.tms_addr()?);
    let stop = Arc::new(AtomicBool::new(false));
    let shim_opts =
        ShimOptions { latency: a.latency_ms * 1e-3, loss: a.loss_pct / 100.0, seed: a.seed, simulated_time: true };
    let stop2 = Arc::clone(&stop);
    let shim_thread = std::thread::spawn(move || shim.run(shim_opts, stop2));
    let exe = std::env::current_exe().context("finding the evtms executable")?;
    let spawn = |role: &str, addr: SocketAddr| -> Result<std::process::Child> {
        let mut c = Command::new(&exe);
        c.arg("sil-node").args([
            "--role",
            role,
            "--shim",
            &addr.to_string(),
            "--layout",
            &a.layout,
            "--cycle",
            &a.cycle,
        ]);
        c.args(["--step-ms", &a.step_ms.to_string(), "--duration-s", &duration.to_string()]);
        c.args(["--out", &dir.join(role).display().to_string()]);
        c.args(a.conditions.to_args());
        c.stdout(Stdio::null()).stderr(Stdio::piped());
        c.spawn().with_context(|| format!("starting the {role} process"))
    };
    let drive = spawn("drive", drive_addr)?;
    let tms = spawn("tms", tms_addr)?;
    let (d_out, t_out) = (drive.wait_with_output()?, tms.wait_with_output()?);
    stop.store(true, Ordering::Relaxed);
    let shim_report = shim_thread.join().map_err(|_| anyhow::anyhow!("the shim thread panicked"))?;
    for (role, o) in [("drive", &d_out), ("tms", &t_out)] {
        if !o.status.success() {
            bail!("the {role} process failed: {}", String::from_utf8_lossy(&o.stderr).trim());
        }
    }
    let read_json = |p: PathBuf| -> Result<serde_json::Value> {
        let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        Ok(serde_json::from_str(&text)?)
    };
    let drive_rep = read_json(dir.join("drive").join("report.json"))?;
    let tms_rep = read_json(dir.join("tms").join("report.json"))?;
    let split = read_csv(&dir.join("tms").join("timeseries.csv"))?;
    let cmp = compare(&reference, &split);
    let c = Comparison {
        layout: layout.name.clone(),
        cycle: cycle.name().to_string(),
        step_ms: a.step_ms,
        simulated_s: duration,
        latency_ms: a.latency_ms,
        loss_pct: a.loss_pct,
        temp_diff_max_k: cmp.0,
        temp_diff_column: cmp.1,
        temp_diff_time_s: cmp.2,
        pump_energy_split_kj: cmp.3,
        pump_energy_monolithic_kj: cmp.4,
        pump_energy_diff_pct: 100.0 * (cmp.3 / cmp.4 - 1.0),
        shim: shim_report,
        drive: drive_rep,
        tms: tms_rep,
        wall_s: start.elapsed().as_secs_f64(),
    };
    write_json(&dir.join("comparison.json"), &c)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        println!(
            "split {} over {} ({} s, step {} ms, latency {} ms, loss {} %): largest temperature difference {:.4} K ({} at {} s), pump energy {:+.3} %",
            c.layout,
            c.cycle,
            c.simulated_s,
            c.step_ms,
            c.latency_ms,
            c.loss_pct,
            c.temp_diff_max_k,
            c.temp_diff_column,
            c.temp_diff_time_s,
            c.pump_energy_diff_pct
        );
        println!(
            "  shim: {} from drive, {} from tms, {} dropped, {} forwarded",
            shim_report.from_drive, shim_report.from_tms, shim_report.dropped, shim_report.forwarded
        );
        for (role, r) in [("drive", &c.drive), ("tms", &c.tms)] {
            let l = &r["link"];
            println!(
                "  {role:5}: sent {}, accepted {}, lost {}, duplicates {}, out of order {}, retransmits {}, timeouts {}",
                l["sent"],
                l["rx"]["accepted"],
                l["rx"]["lost"],
                l["rx"]["duplicates"],
                l["rx"]["out_of_order"],
                l["retransmits"],
                l["timeouts"]
            );
        }
        match &a.out {
            Some(_) => println!("  {:.2} s wall; files in {}", c.wall_s, dir.display()),
            None => println!("  {:.2} s wall", c.wall_s),
        }
    }
    Ok(())
}

/// The CSV time series of a node.
fn read_csv(path: &Path) -> Result<MemorySink> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let columns: Vec<String> = lines.next().unwrap_or_default().split(',').map(String::from).collect();
    let mut rows = Vec::new();
    for l in lines {
        rows.push(l.split(',').map(|v| v.parse::<f64>().unwrap_or(f64::NAN)).collect());
    }
    Ok(MemorySink { columns, rows })
}

/// Largest temperature difference (value, column, time) and the pump energies (split,
/// monolithic) from the 1 Hz pump power.
fn compare(reference: &MemorySink, split: &MemorySink) -> (f64, String, f64, f64, f64) {
    let mut worst = (0.0, String::new(), f64::NAN);
    let t_ref = reference.col("time_s").unwrap_or(0);
    let t_split = split.col("time_s").unwrap_or(0);
    for (ci, name) in split.columns.iter().enumerate() {
        if !name.ends_with("_c") || name == "ambient_c" {
            continue;
        }
        let Some(cr) = reference.col(name) else { continue };
        for (rs, rr) in split.rows.iter().zip(&reference.rows) {
            if (rs[t_split] - rr[t_ref]).abs() > 1e-6 {
                continue;
            }
            let d = (rs[ci] - rr[cr]).abs();
            if d > worst.0 || d.is_nan() {
                worst = (d, name.clone(), rs[t_split]);
            }
        }
    }
    let energy = |m: &MemorySink| -> f64 {
        let (Some(t), Some(p)) = (m.col("time_s"), m.col("pump_power_w")) else { return f64::NAN };
        m.rows.windows(2).map(|w| 0.5 * (w[0][p] + w[1][p]) * (w[1][t] - w[0][t])).sum::<f64>() * 1e-3
    };
    (worst.0, worst.1, worst.2, energy(split), energy(reference))
}

/// Runs one node (the `evtms sil-node` subcommand).
pub fn run_node(a: NodeArgs) -> Result<()> {
    let cond = a.conditions.conditions()?;
    let layout = load_layout(&a.layout, a.conditions.components.as_deref())?.layout;
    let vehicle = load_vehicle(a.conditions.vehicle.as_deref())?;
    let cycle = load_cycle(&a.cycle)?;
    let dir = out_dir(&a.out)?;
    let h = a.step_ms * 1e-3;
    match a.role.as_str() {
        "drive" => {
            let mut drive = CycleDrive::new(vehicle.drive_model(), cycle);
            let columns = drive.output_names();
            let mut link = drive_link(a.shim, NODE_TIMEOUT_S, &columns)?;
            let rep = run_drive_node(&mut drive, &mut link, h, a.duration_s, RETRANSMIT)?;
            write_json(&dir.join("report.json"), &rep)?;
        }
        "tms" => {
            let (mut m, mut x) = build_with(&layout, None, Source::Held, 0.0, &cond);
            let columns = m.output_names();
            let pumps: Vec<String> = m.tms.net.pumps.iter().map(|p| p.name.clone()).collect();
            let mut link = tms_link(a.shim, NODE_TIMEOUT_S, &pumps, &columns)?;
            let opts = RtOptions {
                step: h,
                duration: a.duration_s,
                pace: Pace::Fast,
                sample_dt: Some(1.0),
                lockstep: Some(0.0),
                retransmit: RETRANSMIT,
                ..RtOptions::default()
            };
            let mut csv = CsvSink::create(&dir.join("timeseries.csv"), 1)?;
            let rep = run_rt(&mut m, &mut x, cycle.t_start(), Some(&mut link), None, 0.0, &opts, &mut csv)?;
            evtms_rt::sil::linger(&mut link, Duration::from_millis(50));
            write_json(&dir.join("report.json"), &rep)?;
        }
        other => return Err(UsageError(format!("--role {other}: `drive` or `tms`")).into()),
    }
    Ok(())
}
