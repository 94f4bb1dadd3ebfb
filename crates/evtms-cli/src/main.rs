//! `evtms`: thermal management of electric vehicles with in-wheel motors.
//!
//! The binary is thin glue: it parses arguments, calls the studies in `evtms-study`, and
//! prints or writes their results. Errors about user input (files, arguments) exit with
//! code 2 and one line naming the file, line or key; other failures exit with code 1.

/// `println!` that returns an error (exit code 1, naming stdout) instead of panicking when
/// stdout is full or broken.
macro_rules! outln {
    () => {
        $crate::output::print_fmt(format_args!("\n"))?
    };
    ($($t:tt)*) => {
        $crate::output::print_fmt(format_args!("{}\n", format_args!($($t)*)))?
    };
}

/// `print!`, checked like [`outln!`].
macro_rules! out {
    ($($t:tt)*) => {
        $crate::output::print_fmt(format_args!($($t)*))?
    };
}

mod cmd;
mod interrupt;
mod output;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Thermal management systems of electric vehicles with in-wheel motors: drive cycles,
/// e-drive losses, coolant hydraulics and thermal networks, in real time if need be.
#[derive(Parser)]
#[command(name = "evtms", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a layout over a cycle: coupled e-drive, coolant hydraulics and thermal network
    Run(cmd::run::Args),
    /// Compare layouts over cycles: the paper's Table 3, comparison plots and a recommendation
    Compare(cmd::compare::Args),
    /// Run the coupled model in real time with fixed steps, optionally linked to a peer over UDP
    Rt(cmd::rt::Args),
    /// Split software-in-the-loop: drive and TMS as two processes over UDP, against the monolithic model
    Sil(cmd::sil::Args),
    /// Parameter sweeps on all cores, sharded for Slurm, merged and plotted
    Sweep(cmd::sweep::Args),
    /// Build a co-simulation FMU (FMI 2.0 or 3.0) of a layout's TMS
    Fmu(cmd::fmu::Args),
    /// The model as a DCP 1.0 slave (Distributed Co-Simulation Protocol, UDP/IPv4)
    #[command(subcommand_required = true)]
    Dcp(cmd::dcp::Args),
    /// One node of `evtms sil` (started by it)
    #[command(hide = true)]
    SilNode(cmd::sil::NodeArgs),
    /// Drive a vehicle over a cycle: speeds, torques, powers and heat powers of the e-drives
    Drive(cmd::drive::Args),
    /// List the built-in driving cycles with their statistics
    Cycles(cmd::cycles::Args),
    /// Plot (and export) the motor, inverter and drive efficiency and heat-power maps
    Maps(cmd::maps::Args),
    /// Solve a layout's coolant network: pump commands, flows, pressure drops, electric power
    Hydraulics(cmd::hydraulics::Args),
    /// List the built-in TMS layouts, or show one's topology (text and SVG)
    Layouts(cmd::layouts::Args),
    /// Fit resistance or pump curve coefficients to measured points (least squares)
    FitCurve(cmd::fit_curve::Args),
}

/// An error in what the user gave us (argument, file): exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

fn main() -> ExitCode {
    // `evtms … | head` must end quietly, not panic on a closed pipe
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    // `evtms rt`, `sil` and `dcp serve` stop gracefully on SIGINT/SIGTERM by themselves; every other
    // command removes what it was writing (see `interrupt`)
    if !matches!(cli.command, Command::Rt(_) | Command::Sil(_) | Command::SilNode(_))
        && !matches!(&cli.command, Command::Dcp(a) if a.serves())
    {
        interrupt::install();
    }
    stdout_panics_are_errors();
    let result = match cli.command {
        Command::Run(a) => cmd::run::run(a),
        Command::Rt(a) => cmd::rt::run(a),
        Command::Sil(a) => cmd::sil::run(a),
        Command::Fmu(a) => cmd::fmu::run(a),
        Command::Dcp(a) => cmd::dcp::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::SilNode(a) => cmd::sil::run_node(a),
        Command::Compare(a) => cmd::compare::run(a),
        Command::Drive(a) => cmd::drive::run(a),
        Command::Cycles(a) => cmd::cycles::run(a),
        Command::Maps(a) => cmd::maps::run(a),
        Command::Hydraulics(a) => cmd::hydraulics::run(a),
        Command::Layouts(a) => cmd::layouts::run(a),
        Command::FitCurve(a) => cmd::fit_curve::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let usage = e.downcast_ref::<evtms_io::InputError>().is_some() || e.downcast_ref::<UsageError>().is_some();
            eprintln!("evtms: error: {}", evtms_io::error::one_line(&output::as_shown(&chain_text(&e))));
            if usage { ExitCode::from(2) } else { ExitCode::from(1) }
        }
    }
}

/// A `println!` left on a full or broken stdout (outside the commands that print through
/// [`outln!`]) ends with one line naming stdout and exit code 1, not a panic.
fn stdout_panics_are_errors() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let p = info.payload();
        let msg = p.downcast_ref::<String>().map(String::as_str).or_else(|| p.downcast_ref::<&str>().copied());
        if let Some(rest) = msg.and_then(|m| m.strip_prefix("failed printing to stdout")) {
            eprintln!("evtms: error: stdout: cannot write{rest}");
            std::process::exit(1);
        }
        default(info)
    }));
}

/// The error and its causes joined by `: `, each said once: a cause whose text the message
/// so far already holds (a solver error wrapped with its own text) is left out.
fn chain_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if text.contains(&c) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&c);
    }
    text
}
