//! `evtms rt`: the coupled model in real time, with fixed steps, optionally exchanging
//! signals with a peer over UDP (X-in-the-loop).

use super::conditions::ConditionArgs;
use super::conditions::OutputArgs;
use crate::UsageError;
use crate::output::{OutputSet, write_json};
use anyhow::Result;
use evtms_core::tms::coupled::Source;
use evtms_io::csv_sink::CsvSink;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::load_vehicle;
use evtms_rt::host::{HostBaseline, check_host, host_baseline};
use evtms_rt::link::{Consume, Link, check_addresses, exposure_warning};
use evtms_rt::pace::Pace;
use evtms_rt::runner::{RtOptions, RtReport, StopReason, rt_driver, run_rt};
use evtms_rt::signals::{InputMode, SignalMap};
use evtms_rt::signals_file::load_signals;
use evtms_study::run::build_with;
use evtms_study::run::{Bench, Scenario};
use serde::Serialize;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Longest `--check-host-s` \[s\].
const MAX_CHECK_HOST_S: f64 = 3600.0;
/// Wake-up latency measured before a run, beside the step timing \[s\].
const BASELINE_S: f64 = 1.0;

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
#[command(mut_arg("json", |a| a.help("Print the report as one JSON object on stdout")), mut_arg("out", |a| a.help("Write report.json and timeseries.csv (1 Hz) to this directory")))]
pub struct Args {
    /// Layout: a built-in name (A1 A2 B1 B2 B3) or a layout TOML file
    #[arg(long, value_name = "NAME|FILE", required_unless_present = "check_host")]
    layout: Option<String>,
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
    /// Local UDP address to bind (with --peer; default 127.0.0.1:0, a free loopback port)
    #[arg(long, value_name = "ADDR:PORT")]
    bind: Option<SocketAddr>,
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
    #[command(flatten)]
    output: OutputArgs,
    /// Only report what decides real-time quality on this host (kernel preemption, isolated
    /// cores, CPU governor, steal time, measured wake-up latency of a 1 ms loop); no model run
    #[arg(long)]
    check_host: bool,
    /// Only list the signals a signals file may name for this layout: every input (name, unit,
    /// range, what it sets) from the input schema and every output (name, unit) the model
    /// declares; with --json as one JSON object
    #[arg(long, conflicts_with = "check_host")]
    list_signals: bool,
    /// How long --check-host measures the wake-up latency [s]
    #[arg(long, default_value_t = 10.0, value_name = "S", allow_negative_numbers = true)]
    check_host_s: f64,
    /// Skip the 1 s wake-up latency baseline measured before a run (reported beside the step
    /// timing, to tell a model overrun from a host that cannot keep time)
    #[arg(long)]
    no_host_baseline: bool,
}

/// The report of `evtms rt --json` and `report.json`: the run, and the host baseline measured
/// before it.
#[derive(Serialize)]
struct Summary<'a> {
    #[serde(flatten)]
    run: &'a RtReport,
    /// wake-up latency of this host measured before the run (`None`: skipped)
    host_baseline: Option<&'a HostBaseline>,
}

/// `--list-signals`: the inputs and outputs of the layout's model, from their one declaration.
fn list_signals(a: &Args, layout_arg: &str, cond: &evtms_study::run::RunConditions) -> Result<()> {
    let layout = load_layout(layout_arg, a.conditions.components.as_deref())?.layout;
    let (probe, _) =
        Scenario::new(layout, None, Source::Held, "signals", *cond).map_err(super::conditions::scenario_error)?.build();
    let inputs = evtms_core::schema::all_inputs(&probe.tms, cond.ambient_c);
    let outputs = evtms_core::system::Observed::outputs(&probe);
    if a.output.json {
        let v = serde_json::json!({
            "inputs": inputs.iter().map(|i| serde_json::json!({
                "name": i.name, "unit": i.unit, "min": i.lo, "max": i.hi, "start": i.start, "description": i.description,
            })).collect::<Vec<_>>(),
            "outputs": outputs.iter().map(|o| serde_json::json!({"name": o.name, "unit": o.unit})).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    outln!("inputs of {layout_arg} (a value outside its range, or not finite, is rejected and counted):");
    outln!("| name | unit | min | max | sets |");
    outln!("|---|---|---|---|---|");
    for i in &inputs {
        outln!(
            "| `{}` | {} | {} | {} | {} |",
            i.name,
            i.unit,
            evtms_io::error::num(i.lo),
            evtms_io::error::num(i.hi),
            i.description
        );
    }
    outln!();
    outln!("outputs of {layout_arg} (with a drive model, `evtms rt --cycle`, the same columns):");
    outln!("| name | unit |");
    outln!("|---|---|");
    for o in &outputs {
        outln!("| `{}` | {} |", o.name, o.unit);
    }
    Ok(())
}

fn check_host_only(a: &Args) -> Result<()> {
    if !(a.check_host_s.is_finite() && a.check_host_s > 0.0 && a.check_host_s <= MAX_CHECK_HOST_S) {
        return Err(
            UsageError(format!("--check-host-s {}: must lie in (0, {MAX_CHECK_HOST_S}] s", a.check_host_s)).into()
        );
    }
    let r = check_host(Duration::from_secs_f64(a.check_host_s));
    if a.output.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        out!("{}", r.to_text());
    }
    Ok(())
}

pub fn run(a: Args) -> Result<()> {
    if a.check_host {
        return check_host_only(&a);
    }
    let layout_arg = a.layout.clone().unwrap_or_default();
    let cond = a.conditions.conditions()?;
    if a.list_signals {
        return list_signals(&a, &layout_arg, &cond);
    }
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
    match (&a.bind, &a.peer) {
        (Some(b), None) => {
            return Err(UsageError(format!("--bind {b} needs --peer ADDR:PORT (where the datagrams go)")).into());
        }
        (b, Some(p)) => {
            check_addresses(b.unwrap_or(default_bind(p)), *p).map_err(UsageError)?;
        }
        _ => {}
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
    let signals = a.signals.as_deref().map(load_signals).transpose().map_err(|e| UsageError(e.to_string()))?;
    let layout = load_layout(&layout_arg, a.conditions.components.as_deref())?.layout;
    let vehicle = load_vehicle(a.conditions.vehicle.as_deref())?;
    let cycle = a.cycle.as_deref().map(load_cycle).transpose()?;
    // the model's output columns and pumps, for the names in the signals file
    let (probe, _) = build_with(&layout, None, Source::Held, 0.0, &cond);
    let columns = evtms_core::system::Observed::output_names(&probe);
    let available = evtms_core::schema::all_inputs(&probe.tms, cond.ambient_c);
    let map = match (&signals, &a.signals) {
        (Some(s), Some(path)) => Some(
            SignalMap::resolve(s, &available, &columns, cycle.is_some())
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?,
        ),
        _ => None,
    };
    let mode = map.as_ref().map(|m| m.mode).unwrap_or(InputMode::Cycle);
    let (source, name) = match (mode, &cycle) {
        (InputMode::Cycle, Some(c)) => (Source::Cycle(c.clone()), c.name().to_string()),
        (InputMode::Torque, _) => (Source::DriveHeld, "torque inputs".to_string()),
        _ => (Source::Held, "TMS inputs".to_string()),
    };
    let scenario = Scenario::new(layout.clone(), Some(vehicle.clone()), source, name, cond)
        .map_err(super::conditions::scenario_error)?;
    let (model, x) = scenario.build();
    // SIGINT / SIGTERM from here on end the loop at the end of a period (or before it begins);
    // what was measured is written whole
    evtms_rt::stop::install();
    // the output set (temporary folder, lock, refusal of an earlier run's results without
    // --force) before anything is measured
    let set = a.output.out.as_deref().map(|d| OutputSet::begin(d, a.output.force)).transpose()?;
    // the host baseline before the link is bound: the peer's datagrams do not pile up meanwhile
    let baseline = (!a.no_host_baseline).then(|| host_baseline(Duration::from_secs_f64(BASELINE_S)));
    let mut link = match (map, a.peer) {
        (Some(m), Some(peer)) => {
            let bind = a.bind.unwrap_or(default_bind(&peer));
            let l = Link::new(bind, peer, m, Consume::Latest)
                .map_err(|e| UsageError(format!("--bind {bind}: cannot bind: {e}")))?;
            let bound = l.local_addr().unwrap_or(bind);
            eprintln!(
                "evtms: link bound to {bound}, peer {peer}, {}",
                if l.keyed() { "datagrams authenticated (HMAC-SHA256)" } else { "no key" }
            );
            if let Some(w) = exposure_warning(bound, l.keyed()) {
                eprintln!("evtms: {w}");
            }
            Some(l)
        }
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
        stop_on_signal: true,
        ..RtOptions::default()
    };
    if a.realtime_priority {
        let granted = evtms_rt::pace::realtime_priority();
        eprintln!("evtms: real-time priority: {granted}");
    }
    let t0 = cycle.as_ref().map(|c| c.t_start()).unwrap_or(0.0);
    let bench = Bench { edrive: vehicle.edrive.clone(), wheel_radius: vehicle.vehicle.wheel_radius_m };
    let mut driver = rt_driver(model, x, t0, &opts, link.as_ref().map(|l| &l.map), Some(bench))?;
    let report = match set {
        Some(set) => {
            let csv_path = set.path().join("timeseries.csv");
            let mut csv = CsvSink::create(&csv_path, 1)
                .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", csv_path.display()))?;
            let rep = run_rt(&mut driver, link.as_mut(), &opts, &mut csv)?;
            write_json(&set.path().join("report.json"), &Summary { run: &rep, host_baseline: baseline.as_ref() })?;
            // what was measured is put in place whatever ended the run (the end, a signal,
            // failed steps): the report says which
            set.commit("rt")?;
            rep
        }
        None => run_rt(&mut driver, link.as_mut(), &opts, &mut evtms_solve::NullSink)?,
    };
    let dir = a.output.out.as_deref();
    if a.output.json {
        outln!("{}", serde_json::to_string_pretty(&Summary { run: &report, host_baseline: baseline.as_ref() })?);
    } else {
        print_human(&layout_arg, &report, baseline.as_ref())?;
    }
    match report.stop_reason {
        StopReason::Completed => Ok(()),
        StopReason::Signal => {
            let sig = report.signal.unwrap_or(libc::SIGINT);
            eprintln!(
                "evtms: stopped by signal {sig} after {} steps ({:.3} s simulated){}",
                report.steps,
                report.simulated_s,
                dir.as_ref().map(|d| format!("; what was measured is in {}", d.display())).unwrap_or_default()
            );
            std::process::exit(i32::from(evtms_rt::stop::exit_code(sig)));
        }
        StopReason::FailedSteps => Err(anyhow::anyhow!(
            "the model failed {} consecutive steps at t = {:.3} s ({} failed in all): the run was stopped{}",
            report.failed_run_max,
            t0 + report.simulated_s,
            report.failed_steps,
            dir.as_ref().map(|d| format!("; what was measured is in {}", d.display())).unwrap_or_default()
        )),
    }
}

/// The loopback address of the peer's family, any free port.
fn default_bind(peer: &SocketAddr) -> SocketAddr {
    if peer.is_ipv4() { "127.0.0.1:0".parse().expect("address") } else { "[::1]:0".parse().expect("address") }
}

fn print_human(layout: &str, r: &RtReport, baseline: Option<&HostBaseline>) -> Result<()> {
    let t = &r.timing;
    outln!(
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
    outln!(
        "  step compute     p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (mean {:.1} µs); with I/O max {:.1} µs",
        t.compute_p50_us,
        t.compute_p99_us,
        t.compute_max_us,
        t.compute_mean_us,
        r.loop_timing.compute_max_us
    );
    if matches!(r.pace, Pace::Realtime) {
        outln!(
            "  period jitter    p99 {:.1} µs, max {:.1} µs; overruns {} (longest run {})",
            t.jitter_p99_us,
            t.jitter_max_us,
            t.overruns,
            t.overrun_run_max
        );
    }
    if let Some(b) = baseline {
        let w = &b.wakeup;
        outln!(
            "  host baseline    wake-up latency p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs over {:.1} s ({}{})",
            w.p50_us,
            w.p99_us,
            w.max_us,
            w.duration_s,
            b.preemption,
            w.steal_pct.map(|p| format!(", steal {p:.2} %")).unwrap_or_default()
        );
    }
    outln!("  steps            {} ({} failed), {} Jacobian refreshes", r.steps, r.failed_steps, r.jacobians);
    if let Some(l) = &r.link {
        outln!(
            "  link             sent {}, received {} (accepted {}), dropped: malformed {}, wrong sender {}, wrong peer {}, failed authentication {}, wrong session {}, duplicates {}, out of order {}, too far ahead {}, lost {}; {} input values refused; timeouts {}, {:.2} s in safe state",
            l.sent,
            l.rx.received,
            l.rx.accepted,
            l.rx.malformed + l.rx.oversized + l.rx.wrong_version + l.rx.wrong_count,
            l.rx.wrong_sender,
            l.wrong_peer,
            l.rx.auth_failed,
            l.rx.wrong_session,
            l.rx.duplicates,
            l.rx.out_of_order,
            l.rx.too_far_ahead,
            l.rx.lost,
            l.rejected_values,
            l.timeouts,
            l.safe_state_s
        );
    }
    outln!(
        "  at the end       warmest motor {:.2} °C, warmest inverter {:.2} °C, pumps {:.1} W",
        r.motor_body_max_c,
        r.inverter_body_max_c,
        r.pump_power_w
    );
    Ok(())
}
