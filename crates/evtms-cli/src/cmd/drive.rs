//! `evtms drive`: a vehicle over a driving cycle.

use super::conditions::OutputArgs;
use crate::UsageError;
use crate::output::{OutputSet, write_json};
use anyhow::Result;
use evtms_io::csv_sink::CsvSink;
use evtms_io::cycles::load_cycle;
use evtms_io::limits::MAX_PLOT_SAMPLES;
use evtms_io::plot::{Panel, PlotSink, Series, line_panels};
use evtms_io::vehicle::load_vehicle;
use evtms_solve::sink::{Sink, Tee};
use evtms_study::drive::{DriveOptions, DriveSummary, run_drive};
use std::path::PathBuf;

/// Drive a vehicle over a cycle: speeds, torques, powers and heat powers of the e-drives
#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Print the summary as one JSON object on stdout")), mut_arg("out", |a| a.help("Write timeseries.csv, summary.json and plots (PNG, SVG) to this directory")))]
pub struct Args {
    /// Driving cycle: a built-in name (see `evtms cycles`) or a CSV file `time_s,speed_kmh[,grade_pct]`
    #[arg(long, value_name = "NAME|FILE")]
    cycle: String,
    /// Vehicle TOML file (default: the built-in Table 2 car)
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    #[command(flatten)]
    output: OutputArgs,
    /// Output sampling rate of the time series [Hz]
    #[arg(long, default_value_t = 10.0, value_name = "HZ", allow_hyphen_values = true)]
    sample_hz: f64,
}

pub fn run(a: Args) -> Result<()> {
    if !(a.sample_hz.is_finite() && a.sample_hz > 0.0 && a.sample_hz <= 1000.0) {
        return Err(UsageError(format!("--sample-hz {}: must be in (0, 1000]", a.sample_hz)).into());
    }
    let cycle = load_cycle(&a.cycle)?;
    let vehicle = load_vehicle(a.vehicle.as_deref())?;
    let opts = DriveOptions { sample_hz: a.sample_hz, ..DriveOptions::default() };
    let duration_s = cycle.t_end() - cycle.t_start();
    if a.output.out.is_some() {
        crate::output::check_rows(duration_s, a.sample_hz)?;
    }
    let set = a.output.out.as_deref().map(|d| OutputSet::begin(d, a.output.force)).transpose()?;
    let dir = set.as_ref().map(|s| s.path().to_path_buf());
    let mut mem = PlotSink::new(MAX_PLOT_SAMPLES, |c| {
        ["time_s", "speed_ref_kmh", "speed_kmh", "wheel_power_kw"].contains(&c)
            || c.starts_with("motor_heat_")
            || c.starts_with("inverter_heat_")
    });
    let result = match &dir {
        Some(d) => {
            let mut csv = CsvSink::create(&d.join("timeseries.csv"), 1)?;
            let r = {
                let mut tee = Tee(&mut csv, &mut mem);
                run_drive(&vehicle, &cycle, &opts, &mut tee)?
            };
            csv.end()?;
            r
        }
        None => run_drive(&vehicle, &cycle, &opts, &mut evtms_solve::NullSink)?,
    };
    let s = &result.summary;
    if let Some(d) = &dir {
        write_json(&d.join("summary.json"), s)?;
        plot(d, &mem, s)?;
    }
    if let Some(set) = set {
        set.commit("drive")?;
    }
    if a.output.json {
        outln!("{}", serde_json::to_string_pretty(s)?);
    } else {
        print_human(s)?;
        if let Some(d) = &a.output.out {
            outln!("wrote {}/timeseries.csv, summary.json, drive.png, drive.svg", d.display());
        }
    }
    Ok(())
}

fn print_human(s: &DriveSummary) -> Result<()> {
    outln!("cycle {} ({}), vehicle {}", s.cycle, fmt_s(s.duration_s), s.vehicle);
    outln!("  distance           {:9.3} km   (cycle {:.3} km)", s.distance_km, s.cycle_distance_km);
    outln!("  v_max              {:9.1} km/h", s.v_max_kmh);
    outln!(
        "  speed error        {:9.3} km/h max, {:.3} km/h rms, torque-limited {:.1} s",
        s.speed_error_max_kmh,
        s.speed_error_rms_kmh,
        s.torque_limited_s
    );
    outln!(
        "  wheel energy       {:9.3} kWh traction, {:.3} kWh braking",
        s.wheel_traction_energy_kwh,
        s.wheel_braking_energy_kwh
    );
    outln!("  battery energy     {:9.3} kWh  ({:.1} Wh/km)", s.battery_energy_kwh, s.battery_wh_per_km);
    outln!("  max wheel power    {:9.1} kW", s.max_wheel_power_kw);
    let sum = |a: &[f64; 4]| a.iter().sum::<f64>();
    outln!(
        "  heat energy        {:9.1} kJ motors, {:.1} kJ inverters (per wheel FL/FR/RL/RR: {})",
        sum(&s.motor_heat_energy_kj),
        sum(&s.inverter_heat_energy_kj),
        s.motor_heat_energy_kj.iter().map(|v| format!("{v:.0}")).collect::<Vec<_>>().join("/")
    );
    outln!(
        "  max heat power     {:9.0} W motor, {:.0} W inverter",
        s.motor_heat_power_max_w,
        s.inverter_heat_power_max_w
    );
    outln!(
        "  solver             {} steps ({} rejected), {:.2} ms wall",
        s.solver.steps,
        s.solver.rejected,
        s.wall_time_s * 1e3
    );
    Ok(())
}

fn fmt_s(s: f64) -> String {
    format!("{s:.0} s")
}

fn plot(dir: &std::path::Path, mem: &PlotSink, s: &DriveSummary) -> Result<()> {
    let col = |n: &str| mem.series(n).unwrap_or_default();
    let t = col("time_s");
    let sum_cols = |prefix: &str| -> Vec<f64> {
        let cols: Vec<usize> =
            mem.columns.iter().enumerate().filter(|(_, c)| c.starts_with(prefix)).map(|(i, _)| i).collect();
        mem.rows.iter().map(|r| cols.iter().map(|&i| r[i]).sum::<f64>() * 1e-3).collect()
    };
    let ser = |name: &str, y: Vec<f64>| Series { name: name.into(), x: t.clone(), y };
    let panels = [
        Panel {
            y_label: "speed (km/h)".into(),
            series: vec![ser("cycle", col("speed_ref_kmh")), ser("vehicle", col("speed_kmh"))],
        },
        Panel { y_label: "wheel power (kW)".into(), series: vec![ser("wheel power", col("wheel_power_kw"))] },
        Panel {
            y_label: "heat power (kW)".into(),
            series: vec![ser("motors (4)", sum_cols("motor_heat_")), ser("inverters (4)", sum_cols("inverter_heat_"))],
        },
    ];
    line_panels(&dir.join("drive"), &format!("evtms drive: {}", s.cycle), "time (s)", &panels)?;
    Ok(())
}
