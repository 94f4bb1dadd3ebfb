//! `evtms dcp`: the model as a DCP 1.0 slave (Distributed Co-Simulation Protocol over
//! UDP/IPv4): `serve` runs the slave, `describe` writes its slave description.

use super::conditions::ConditionArgs;
use super::fmu::PartArg;
use crate::UsageError;
use crate::output::write_file_whole;
use anyhow::Result;
use evtms_dcp::description::{DescriptionInfo, uuid_of, uuid_text, write_description};
use evtms_dcp::{ModelSetup, ServeOptions, Server, SlaveModel};
use evtms_fmu::Part;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::load_vehicle;
use std::net::SocketAddrV4;
use std::path::PathBuf;

/// The control address `serve` and `describe` take by default.
const DEFAULT_BIND: &str = "127.0.0.1:8110";

/// The model as a DCP 1.0 slave over UDP/IPv4
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: DcpCommand,
}

#[derive(clap::Subcommand)]
enum DcpCommand {
    /// Run the slave: a DCP master registers, configures, initialises and runs it (SRT or NRT)
    Serve(ServeArgs),
    /// Write the slave description (XML, DCP 1.0) a master reads
    Describe(DescribeArgs),
}

/// What the slave holds.
#[derive(clap::Args)]
struct SlaveArgs {
    /// Layout: a built-in name (A1 A2 B1 B2 B3) or a layout TOML file
    #[arg(long, value_name = "NAME|FILE")]
    layout: String,
    /// The part of the model behind the slave
    #[arg(long, value_enum, default_value = "tms")]
    part: PartArg,
    /// Control address of the slave (UDP/IPv4; the description names it)
    #[arg(long, default_value = DEFAULT_BIND, value_name = "ADDR:PORT")]
    bind: SocketAddrV4,
    /// Largest internal integration step [ms] (a communication step is split into equal steps)
    #[arg(long, default_value_t = 1.0, value_name = "MS", allow_hyphen_values = true)]
    step_ms: f64,
    /// Signals file (TOML, as `evtms rt` takes): offer the master only its `inputs` and
    /// `outputs` (and every parameter); its `[link] timeout_ms` is the safe-state timeout
    #[arg(long, value_name = "FILE")]
    signals: Option<PathBuf>,
    #[command(flatten)]
    conditions: ConditionArgs,
}

#[derive(clap::Args)]
struct ServeArgs {
    #[command(flatten)]
    slave: SlaveArgs,
    /// Time without input data after which the safe state applies (every pump at its full
    /// command) [s]: wall time in SRT, simulated time in NRT (default 0.5, or the signals
    /// file's timeout_ms)
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    input_timeout_s: Option<f64>,
    /// End after the first master deregisters (default: serve masters until SIGINT/SIGTERM)
    #[arg(long)]
    once: bool,
    /// Print the summary (counters, timing) as one JSON object on stdout
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct DescribeArgs {
    #[command(flatten)]
    slave: SlaveArgs,
    /// Output file (slave description, .dcpx)
    #[arg(short = 'o', long = "output", value_name = "FILE.dcpx")]
    output: PathBuf,
}

impl Args {
    /// Whether this is `serve`, which stops gracefully on SIGINT/SIGTERM by itself.
    pub fn serves(&self) -> bool {
        matches!(self.command, DcpCommand::Serve(_))
    }
}

pub fn run(a: Args) -> Result<()> {
    match a.command {
        DcpCommand::Serve(s) => serve(s),
        DcpCommand::Describe(d) => describe(d),
    }
}

/// The model, its UUID, its name and the signals file's timeout \[s\].
fn slave(a: &SlaveArgs) -> Result<(SlaveModel, [u8; 16], String, Option<f64>)> {
    if !(a.step_ms.is_finite() && (0.1..=100.0).contains(&a.step_ms)) {
        return Err(UsageError(format!("--step-ms {}: must lie in 0.1…100 ms", a.step_ms)).into());
    }
    let cond = a.conditions.conditions()?;
    let loaded = load_layout(&a.layout, a.conditions.components.as_deref())?;
    let part = match a.part {
        PartArg::Tms => Part::Tms,
        PartArg::Full => Part::Full,
    };
    let vehicle = match part {
        Part::Tms => None,
        Part::Full => Some(load_vehicle(a.conditions.vehicle.as_deref())?),
    };
    let setup = ModelSetup { layout: loaded.layout, vehicle, part, conditions: cond, step_s: a.step_ms * 1e-3 };
    let mut model = SlaveModel::new(setup)?;
    let mut signals_text = String::new();
    let mut timeout = None;
    if let Some(path) = &a.signals {
        let s = evtms_rt::signals_file::load_signals(path).map_err(|e| UsageError(e.to_string()))?;
        if s.link.key.is_some() {
            return Err(UsageError(format!(
                "{}: key_file: DCP has no authentication, a key cannot apply (run the rig inside a VPN: docs/dcp.md)",
                path.display()
            ))
            .into());
        }
        model.restrict(&s.inputs, &s.outputs).map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
        signals_text = format!("{:?} {:?}", s.inputs, s.outputs);
        timeout = Some(s.link.timeout);
    }
    // the same slave gets the same UUID: layout, part, conditions, step, signals, evtms version
    let cond_text = a.conditions.to_args().join(" ");
    let step = a.step_ms.to_string();
    let uuid = uuid_of(&[&loaded.text, part.name(), &cond_text, &step, &signals_text, env!("CARGO_PKG_VERSION")]);
    let name = format!("evtms_{}_{}", a.layout.replace(|c: char| !c.is_ascii_alphanumeric(), "_"), part.name());
    Ok((model, uuid, name, timeout))
}

fn describe(a: DescribeArgs) -> Result<()> {
    let (model, uuid, name, _) = slave(&a.slave)?;
    let text = write_description(
        &model,
        &DescriptionInfo {
            name: &name,
            uuid,
            control: a.slave.bind,
            description: "evtms thermal management model of an electric vehicle (DCP 1.0 slave)",
        },
    );
    write_file_whole(&a.output, text.as_bytes())?;
    eprintln!(
        "evtms: wrote {} (slave {name}, uuid {}, control {}, {} variables)",
        a.output.display(),
        uuid_text(&uuid),
        a.slave.bind,
        model.roles().len()
    );
    Ok(())
}

fn serve(a: ServeArgs) -> Result<()> {
    if let Some(t) = a.input_timeout_s
        && !(t.is_finite() && t > 0.0 && t <= 3600.0)
    {
        return Err(UsageError(format!("--input-timeout-s {t}: must lie in (0, 3600] s")).into());
    }
    let (model, uuid, name, timeout) = slave(&a.slave)?;
    let input_timeout_s = match (timeout, a.input_timeout_s) {
        (Some(t), None) => t,
        (_, Some(t)) => t,
        (None, None) => evtms_dcp::server::INPUT_TIMEOUT_S,
    };
    let opts = ServeOptions { input_timeout_s, once: a.once };
    let bind = a.slave.bind;
    let mut server =
        Server::bind(bind, model, uuid, opts).map_err(|e| UsageError(format!("--bind {bind}: cannot bind: {e}")))?;
    let bound = server.local_addr();
    eprintln!("evtms: DCP slave {name} (uuid {}) bound to {bound} (UDP/IPv4)", uuid_text(&uuid));
    if !bound.ip().is_loopback() {
        eprintln!(
            "evtms: warning: {bound} is reachable from other hosts and DCP has no authentication: anyone who can send to this port can register as master, configure and drive the model; bind a loopback address or run the rig inside a VPN (docs/dcp.md)"
        );
    }
    evtms_rt::stop::install();
    let summary = server.serve(&|| evtms_rt::stop::requested().is_some())?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let p = &summary.protocol;
        outln!(
            "DCP slave {name}: {} session(s), last in {}, final state {}; {:.3} s simulated, {} STC_do_step, {} failed steps",
            summary.sessions,
            if summary.op_mode.is_empty() { "-" } else { &summary.op_mode },
            summary.final_state,
            summary.simulated_s,
            summary.do_steps,
            summary.failed_steps
        );
        outln!(
            "  PDUs             received {}, malformed {}, nacked {} (wrong sequence {}), wrong sender {}, wrong receiver {}",
            p.received,
            p.malformed,
            p.nacks,
            p.wrong_sequence,
            p.wrong_sender,
            p.wrong_receiver
        );
        outln!(
            "  data PDUs        accepted {}, lost {}, duplicates {}, out of order {}, refused {}, sent {}",
            p.data_accepted,
            p.data_lost,
            p.data_duplicates,
            p.data_out_of_order,
            p.data_refused + p.data_out_of_scope,
            summary.data_sent
        );
        if let Some(s) = &summary.srt {
            outln!(
                "  SRT              {} steps of {} ms, missed {}, lateness p99 {:.0} µs max {:.0} µs, compute p99 {:.0} µs max {:.0} µs",
                s.steps,
                s.period_s * 1e3,
                s.missed_steps,
                s.lateness.p99_us,
                s.lateness.max_us,
                s.compute.p99_us,
                s.compute.max_us
            );
        }
        outln!(
            "  safe state       entered {} times, {:.3} s simulated; {} input values refused",
            summary.safe_state_entries,
            summary.safe_state_s,
            summary.rejected_inputs.values().sum::<u64>()
        );
    }
    if let Some(sig) = evtms_rt::stop::requested() {
        std::process::exit(i32::from(evtms_rt::stop::exit_code(sig)));
    }
    Ok(())
}
