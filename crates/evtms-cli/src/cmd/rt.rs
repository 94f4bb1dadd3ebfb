//! `evtms rt`: the coupled model in real time, with fixed steps, optionally exchanging
//! signals with a peer over UDP (X-in-the-loop).

use super::conditions::ConditionArgs;
use crate::UsageError;
use crate::output::{out_dir, write_json};
use anyhow::Result;
use evtms_core::tms::coupled::Source;
use evtms_core::units::kmh_to_ms;
use evtms_io::csv_sink::CsvSink;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::signals::load_signals;
use evtms_io::vehicle::load_vehicle;
use evtms_rt::link::{Consume, Link};
use evtms_rt::pace::Pace;
use evtms_rt::runner::{RtOptions, RtReport, run_rt};
use evtms_rt::signals::{InputMode, SignalMap};
use evtms_study::run::{build, build_with};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Pacing of `evtms rt`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum PaceArg {
    /// one step per period of wall-clock time
    Realtime,
    /// unpaced, as fast as possible (verification)
    Fast,
}

/// Run the coupled model in real time with fixed steps, optionally linked to a peer over UDP
#[derive(clap::Args)]
pub struct Args {
    /// Layout: a built-in name (A1 A2 B1 B2 B3) or a layout TOML file
    #[arg(long, value_name = "NAME|FILE")]
    layout: String,
    /// Driving cycle for the drive model (without it, the drive inputs come from --signals)
    #[arg(long, value_name = "NAME|FILE")]
    cycle: Option<String>,
    /// Integration step and loop period [ms] (0.1…100)
    #[arg(long, default_value_t = 1.0, value_name = "MS", allow_negative_numbers = true)]
    step_ms: f64,
    /// Simulated time to run [s]
    #[arg(long, default_value_t = 60.0, value_name = "S", allow_negative_numbers = true)]
    duration_s: f64,
    /// Pacing: against the wall clock, or unpaced for verification
    #[arg(long, value_enum, default_value = "realtime")]
    pace: PaceArg,
    /// Local UDP address to bind (with --peer)
    #[arg(long, default_value = "127.0.0.1:0", value_name = "ADDR:PORT")]
    bind: SocketAddr,
    /// The peer's UDP address: datagrams are sent there and accepted only from there
    #[arg(long, value_name = "ADDR:PORT")]
    peer: Option<SocketAddr>,
    /// Signals file (TOML): input and output names, link settings (needs --peer)
    #[arg(long, value_name = "FILE")]
    signals: Option<PathBuf>,
    /// Spin (instead of sleeping) this long before each period boundary [µs]. Default: the
    /// whole period (the core stays busy and its caches warm: half the step time of a loop
    /// that sleeps); with --realtime-priority 300 µs, since a SCHED_FIFO thread that never
    /// sleeps is throttled by the kernel (5 % of every second)
    #[arg(long, value_name = "US")]
    spin_us: Option<f64>,
    /// Ask the OS for real-time scheduling (SCHED_FIFO), locked memory and one core; reported
    /// whether granted
    #[arg(long)]
    realtime_priority: bool,
    /// Steps between Jacobian refreshes (each refresh is spread over as many steps as colours)
    #[arg(long, default_value_t = 500, value_name = "N")]
    jacobian_period: usize,
    #[command(flatten)]
    conditions: ConditionArgs,
    /// Print the report as one JSON object on stdout
    #[arg(long)]
    json: bool,
    /// Write report.json and timeseries.csv (1 Hz) to this directory
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let cond = a.conditions.conditions()?;
    if !(a.step_ms.is_finite() && (0.1..=100.0).contains(&a.step_ms)) {
        return Err(UsageError(format!("--step-ms {}: must lie in 0.1…100 ms", a.step_ms)).into());
    }
    if !(a.duration_s.is_finite() && a.duration_s > 0.0 && a.duration_s <= 86_400.0) {
        return Err(UsageError(format!("--duration-s {}: must lie in (0, 86400] s", a.duration_s)).into());
    }
    let spin_us = a.spin_us.unwrap_or(if a.realtime_priority { 300.0 } else { a.step_ms * 1e3 });
    if !(spin_us.is_finite() && (0.0..=1e6).contains(&spin_us)) {
        return Err(UsageError(format!("--spin-us {spin_us}: must lie in 0…1000000 µs")).into());
    }
    if !(1..=1_000_000).contains(&a.jacobian_period) {
        return Err(UsageError(format!("--jacobian-period {}: must lie in 1…1000000 steps", a.jacobian_period)).into());
    }
    match (&a.peer, &a.signals) {
        (Some(_), None) => {
            return Err(UsageError("--peer needs --signals FILE (what the datagrams carry)".into()).into());
        }
        (None, Some(_)) => return Err(UsageError("--signals needs --peer ADDR:PORT".into()).into()),
        (None, None) if a.cycle.is_none() => {
            return Err(UsageError("give --cycle (the drive model follows it) or --peer and --signals".into()).into());
        }
        _ => {}
    }
    let layout = load_layout(&a.layout, a.conditions.components.as_deref())?.layout;
    let vehicle = load_vehicle(a.conditions.vehicle.as_deref())?;
    let cycle = a.cycle.as_deref().map(load_cycle).transpose()?;
    let signals = a.signals.as_deref().map(load_signals).transpose()?;
    // the model's output columns and pumps, for the names in the signals file
    let (probe, _) = build_with(&layout, None, Source::Held, 0.0, &cond);
    let columns = evtms_core::system::Observed::output_names(&probe);
    let pumps: Vec<String> = probe.tms.net.pumps.iter().map(|p| p.name.clone()).collect();
    let map = match (&signals, &a.signals) {
        (Some(s), Some(path)) => Some(
            SignalMap::resolve(s, &pumps, &columns, cycle.is_some())
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?,
        ),
        _ => None,
    };
    let mode = map.as_ref().map(|m| m.mode).unwrap_or(InputMode::Cycle);
    let (mut model, mut x) = match (mode, &cycle) {
        (InputMode::Cycle, Some(c)) => build(&layout, &vehicle, c, &cond),
        (InputMode::Torque, _) => build_with(&layout, Some(&vehicle), Source::DriveHeld, kmh_to_ms(0.0), &cond),
        _ => build_with(&layout, None, Source::Held, 0.0, &cond),
    };
    let mut link = match (map, a.peer) {
        (Some(m), Some(peer)) => Some(
            Link::new(a.bind, peer, m, Consume::Latest)
                .map_err(|e| UsageError(format!("--bind {}: cannot bind: {e}", a.bind)))?,
        ),
        _ => None,
    };
    let opts = RtOptions {
        step: a.step_ms * 1e-3,
        duration: a.duration_s,
        pace: match a.pace {
            PaceArg::Realtime => Pace::Realtime,
            PaceArg::Fast => Pace::Fast,
        },
        jacobian_period: a.jacobian_period,
        spin: Duration::from_secs_f64(spin_us * 1e-6),
        sample_dt: Some(1.0),
        ..RtOptions::default()
    };
    let dir = a.out.as_deref().map(out_dir).transpose()?;
    if a.realtime_priority {
        let granted = evtms_rt::pace::realtime_priority();
        eprintln!("evtms: real-time priority: {granted}");
    }
    let t0 = cycle.as_ref().map(|c| c.t_start()).unwrap_or(0.0);
    let edrive = Some(vehicle.edrive.clone());
    let r = vehicle.vehicle.wheel_radius_m;
    let report = match &dir {
        Some(d) => {
            let mut csv = CsvSink::create(&d.join("timeseries.csv"), 1)?;
            let rep = run_rt(&mut model, &mut x, t0, link.as_mut(), edrive, r, &opts, &mut csv)?;
            write_json(&d.join("report.json"), &rep)?;
            rep
        }
        None => run_rt(&mut model, &mut x, t0, link.as_mut(), edrive, r, &opts, &mut evtms_solve::NullSink)?,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_human(&a.layout, &report);
    }
    Ok(())
}

fn print_human(layout: &str, r: &RtReport) {
    let t = &r.timing;
    println!(
        "layout {layout}, inputs: {}, {} states: {:.1} s simulated in {:.2} s wall (pace {}), step {} ms",
        match r.mode {
            InputMode::Cycle => "drive model over the cycle",
            InputMode::Heat => "heat powers and speed from the peer",
            InputMode::Bench => "bench torques and speeds from the peer",
            InputMode::Torque => "motor torques from the peer",
        },
        r.states,
        r.simulated_s,
        r.wall_s,
        if matches!(r.pace, Pace::Realtime) { "real time" } else { "fast" },
        r.step_ms
    );
    println!(
        "  step compute     p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (mean {:.1} µs); with I/O max {:.1} µs",
        t.compute_p50_us, t.compute_p99_us, t.compute_max_us, t.compute_mean_us, r.loop_timing.compute_max_us
    );
    if matches!(r.pace, Pace::Realtime) {
        println!(
            "  period jitter    p99 {:.1} µs, max {:.1} µs; overruns {} (longest run {})",
            t.jitter_p99_us, t.jitter_max_us, t.overruns, t.overrun_run_max
        );
    }
    println!("  steps            {} ({} failed), {} Jacobian refreshes", r.steps, r.failed_steps, r.jacobians);
    if let Some(l) = &r.link {
        println!(
            "  link             sent {}, received {} (accepted {}), dropped: malformed {}, wrong sender {}, wrong peer {}, duplicates {}, out of order {}, lost {}; timeouts {}, {:.2} s in safe state",
            l.sent,
            l.rx.received,
            l.rx.accepted,
            l.rx.malformed + l.rx.oversized + l.rx.wrong_version + l.rx.wrong_count,
            l.rx.wrong_sender,
            l.wrong_peer,
            l.rx.duplicates,
            l.rx.out_of_order,
            l.rx.lost,
            l.timeouts,
            l.safe_state_s
        );
    }
    println!(
        "  at the end       warmest motor {:.2} °C, warmest inverter {:.2} °C, pumps {:.1} W",
        r.motor_body_max_c, r.inverter_body_max_c, r.pump_power_w
    );
}
