//! `evtms sil`: split software-in-the-loop. The model runs as two processes, "drive" and
//! "tms", coupled over UDP through a delay-and-loss shim, and the result is compared with the
//! monolithic model stepped the same way.

use super::conditions::ConditionArgs;
use super::conditions::OutputArgs;
use crate::UsageError;
use crate::output::{OutputSet, ScratchDir, out_dir, write_json};
use anyhow::{Context, Result};
use evtms_core::powertrain::CycleDrive;
use evtms_core::tms::coupled::Source;
use evtms_io::csv_sink::CsvSink;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::load_vehicle;
use evtms_rt::sil_study::{NodeCommand, SilStudy, drive_node, run_study, tms_node};
use evtms_study::run::Scenario;
use std::net::SocketAddr;
use std::path::PathBuf;

/// Split software-in-the-loop: drive and TMS as two processes over UDP, against the monolithic model
#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Print the comparison as one JSON object on stdout")), mut_arg("out", |a| a.help("Write comparison.json, the TMS process's timeseries.csv and the reference's to this directory")))]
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
    #[command(flatten)]
    output: OutputArgs,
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

pub fn run(a: Args) -> Result<()> {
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
    // SIGINT / SIGTERM only ask for a stop: the nodes are stopped and the files being written
    // removed by `interrupted`
    evtms_rt::stop::install();
    // with --out, an output set (temporary folder, lock, refusal of an earlier run's results
    // without --force), put in place whole at the end; without, scratch files removed however
    // the run ends
    let set = a.output.out.as_deref().map(|d| OutputSet::begin(d, a.output.force)).transpose()?;
    let dir = match &set {
        Some(s) => s.path().to_path_buf(),
        None => {
            let d = std::env::temp_dir().join(format!("evtms-sil-{}", std::process::id()));
            out_dir(&d)?
        }
    };
    let _scratch = a.output.out.is_none().then(|| ScratchDir(dir.clone()));
    // a signal ends the run promptly, as before, but stops the nodes and removes what was
    // being written first
    let (watched, with_set) = (dir.clone(), set.is_some());
    std::thread::spawn(move || {
        loop {
            let _ = interrupted(&watched, with_set);
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    });
    // the reference: the monolithic model with the same fixed step; then the two nodes
    let name = cycle.name().to_string();
    let mono_scenario = Scenario::new(layout.clone(), Some(vehicle.clone()), Source::Cycle(cycle.clone()), name, cond)
        .map_err(super::conditions::scenario_error)?;
    let (mono, xm) = mono_scenario.build();
    let study = SilStudy {
        layout: layout.name.clone(),
        cycle: cycle.name().to_string(),
        step_ms: a.step_ms,
        duration_s: duration,
        t_start: cycle.t_start(),
        latency_ms: a.latency_ms,
        loss_pct: a.loss_pct,
        seed: a.seed,
    };
    let mut args: Vec<String> = ["sil-node", "--layout", &a.layout, "--cycle", &a.cycle].map(String::from).to_vec();
    args.extend(["--step-ms".into(), a.step_ms.to_string(), "--duration-s".into(), duration.to_string()]);
    args.extend(a.conditions.to_args());
    let node = NodeCommand { program: std::env::current_exe().context("finding the evtms executable")?, args };
    let c = run_study(&study, mono, xm, &node, &dir);
    interrupted(&dir, set.is_some())?;
    let c = c?;
    let shim_report = c.shim;
    write_json(&dir.join("comparison.json"), &c)?;
    interrupted(&dir, set.is_some())?;
    if let Some(set) = set {
        set.commit("sil")?;
    }
    if a.output.json {
        outln!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        outln!(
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
        outln!(
            "  shim: {} from drive, {} from tms, {} dropped, {} forwarded",
            shim_report.from_drive,
            shim_report.from_tms,
            shim_report.dropped,
            shim_report.forwarded
        );
        for (role, r) in [("drive", &c.drive), ("tms", &c.tms)] {
            let l = &r["link"];
            outln!(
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
        match &a.output.out {
            Some(d) => outln!("  {:.2} s wall; files in {}", c.wall_s, d.display()),
            None => outln!("  {:.2} s wall", c.wall_s),
        }
    }
    Ok(())
}

/// After a SIGINT or SIGTERM: the process ends with 128 + the signal's number; what was being
/// written (`dir`, the output set's temporary folder and lock, or the scratch folder) is
/// removed here, since `std::process::exit` runs no destructors.
fn interrupted(dir: &std::path::Path, with_set: bool) -> Result<()> {
    let Some(sig) = evtms_rt::stop::requested() else { return Ok(()) };
    let name = if sig == libc::SIGINT { "SIGINT" } else { "SIGTERM" };
    // the nodes first (a signal sent to this process alone does not reach them; left
    // running, they would wait for the shim that is gone)
    for pid in child_processes() {
        // SAFETY: a signal to a child process of ours.
        unsafe { libc::kill(pid, libc::SIGTERM) };
    }
    // holding the registry waits for a commit under way: the set is then in place, whole
    let mut temporaries = crate::interrupt::hold();
    let removed = dir.exists();
    for p in temporaries.drain(..) {
        crate::interrupt::remove(&p);
    }
    crate::interrupt::remove(dir);
    if with_set && removed {
        eprintln!("evtms: interrupted ({name}): the outputs being written were removed");
    } else {
        eprintln!("evtms: interrupted ({name})");
    }
    // exit with the registry held: no commit can begin after the removal
    let _held = temporaries;
    std::process::exit(i32::from(evtms_rt::stop::exit_code(sig)));
}

/// The process ids of this process's children (the two nodes), from `/proc`.
fn child_processes() -> Vec<i32> {
    let me = std::process::id().to_string();
    let Ok(dir) = std::fs::read_dir("/proc") else { return Vec::new() };
    dir.flatten()
        .filter_map(|e| {
            let pid: i32 = e.file_name().to_str()?.parse().ok()?;
            let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
            // `pid (comm) state ppid …`: the name may hold spaces and parentheses
            let ppid = stat.rsplit_once(')')?.1.split_whitespace().nth(1)?;
            (ppid == me).then_some(pid)
        })
        .collect()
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
            let drive = CycleDrive::new(vehicle.drive_model(), cycle);
            let rep = drive_node(drive, a.shim, h, a.duration_s)?;
            write_json(&dir.join("report.json"), &rep)?;
        }
        "tms" => {
            let (m, x) = Scenario::new(layout, None, Source::Held, "TMS node", cond)
                .map_err(super::conditions::scenario_error)?
                .build();
            let mut csv = CsvSink::create(&dir.join("timeseries.csv"), 1)?;
            let t0 = cycle.t_start();
            let rep = tms_node(m, x, t0, a.shim, h, a.duration_s, &mut csv)?;
            write_json(&dir.join("report.json"), &rep)?;
        }
        other => return Err(UsageError(format!("--role {other}: `drive` or `tms`")).into()),
    }
    Ok(())
}
