//! `evtms run`: one layout over one cycle, the coupled drive, coolant and thermal model.

use super::conditions::ConditionArgs;
use crate::UsageError;
use crate::output::{OutputSet, write_json};
use anyhow::Result;
use evtms_core::cycle::DriveCycle;
use evtms_core::tms::coupled::InputTable;
use evtms_io::csv_sink::CsvSink;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::limits::MAX_PLOT_SAMPLES;
use evtms_io::plot::{Panel, PlotSink, Series, line_panels};
use evtms_io::tms_inputs::{columns as tms_input_columns, load_tms_inputs};
use evtms_io::vehicle::VehicleConfig;
use evtms_io::vehicle::load_vehicle;
use evtms_solve::sink::{Select, Sink, Tee};
use evtms_study::run::{RunSummary, run as run_coupled, run_table};

/// What drives the run.
enum Input {
    /// the drive model over a cycle
    Cycle(DriveCycle, Box<VehicleConfig>),
    /// a table of TMS inputs (and its name)
    Table(InputTable, String),
}
use std::path::{Path, PathBuf};

/// Run a layout over a cycle: coupled e-drive, coolant hydraulics and thermal network
#[derive(clap::Args)]
pub struct Args {
    /// Layout: a built-in name (A1 A2 B1 B2 B3, see `evtms layouts`) or a layout TOML file
    #[arg(long, value_name = "NAME|FILE")]
    layout: String,
    /// Driving cycle: a built-in name (see `evtms cycles`) or a CSV file `time_s,speed_kmh[,grade_pct]`
    #[arg(long, value_name = "NAME|FILE", required_unless_present = "inputs", conflicts_with = "inputs")]
    cycle: Option<String>,
    /// Instead of a cycle: a table of TMS inputs (CSV `time_s,motor_FL_heat_w,…,inverter_RR_heat_w,
    /// speed_kmh[,ambient_c][,fan_cmd]`, as `--out` writes in tms_inputs.csv); the TMS runs alone
    #[arg(long, value_name = "FILE")]
    inputs: Option<PathBuf>,
    #[command(flatten)]
    conditions: ConditionArgs,
    /// Print the summary as one JSON object on stdout
    #[arg(long)]
    json: bool,
    /// Write timeseries.csv and summary.json (and with --plot the figures) to this directory
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// With --out: plots of the paper's Figure 6 kind (PNG and SVG)
    #[arg(long)]
    plot: bool,
    /// With --out: replace the results of an earlier run in DIR (the whole set)
    #[arg(long)]
    force: bool,
    /// Output sampling rate of the time series [Hz]
    #[arg(long, default_value_t = 1.0, value_name = "HZ", allow_hyphen_values = true)]
    sample_hz: f64,
}

pub fn run(a: Args) -> Result<()> {
    let mut cond = a.conditions.conditions()?;
    if !(a.sample_hz.is_finite() && a.sample_hz > 0.0 && a.sample_hz <= 100.0) {
        return Err(UsageError(format!("--sample-hz {}: must lie in (0, 100] Hz", a.sample_hz)).into());
    }
    if a.plot && a.out.is_none() {
        return Err(UsageError("--plot needs --out DIR for the figures".into()).into());
    }
    cond.sample_hz = a.sample_hz;
    let layout = load_layout(&a.layout, a.conditions.components.as_deref())?.layout;
    let heat = evtms_study::run::heat_input_names(&layout);
    let source = match (&a.cycle, &a.inputs) {
        (Some(c), _) => Input::Cycle(load_cycle(c)?, Box::new(load_vehicle(a.conditions.vehicle.as_deref())?)),
        (None, Some(p)) => Input::Table(load_tms_inputs(p, cond.ambient_c, &heat)?, p.display().to_string()),
        (None, None) => return Err(UsageError("give --cycle NAME|FILE or --inputs FILE".into()).into()),
    };
    let duration_s = match &source {
        Input::Cycle(c, _) => c.t_end() - c.t_start(),
        Input::Table(t, _) => t.time.last().copied().unwrap_or(0.0) - t.time.first().copied().unwrap_or(0.0),
    };
    if a.out.is_some() {
        crate::output::check_rows(duration_s, a.sample_hz)?;
    }
    let set = a.out.as_deref().map(|d| OutputSet::begin(d, a.force)).transpose()?;
    let dir = set.as_ref().map(|s| s.path().to_path_buf());
    let mut mem = PlotSink::new(MAX_PLOT_SAMPLES, |c| PLOTTED.contains(&c));
    let go = |sink: &mut dyn Sink| match &source {
        Input::Cycle(cycle, vehicle) => run_coupled(&layout, vehicle, cycle, &cond, sink),
        Input::Table(table, name) => run_table(&layout, table, name, &cond, sink),
    };
    let mut written = Vec::new();
    let result = match &dir {
        Some(d) => {
            let mut csv = CsvSink::create(&d.join("timeseries.csv"), 1)?;
            written.push("timeseries.csv".to_string());
            // the TMS inputs of a cycle run, as a table for `--inputs` and for the FMU
            let mut inputs_csv = match source {
                Input::Cycle(..) => {
                    written.push("tms_inputs.csv".to_string());
                    Some(CsvSink::create(&d.join("tms_inputs.csv"), 1)?)
                }
                Input::Table(..) => None,
            };
            let mut null = evtms_solve::NullSink;
            let inputs_sink: &mut dyn Sink = match inputs_csv.as_mut() {
                Some(c) => c,
                None => &mut null,
            };
            let mut select = Select::new(tms_input_columns(&heat), inputs_sink);
            let r = if a.plot {
                let mut tee = Tee(&mut csv, &mut mem);
                let mut tee2 = Tee(&mut tee, &mut select);
                go(&mut tee2)?
            } else {
                let mut tee = Tee(&mut csv, &mut select);
                go(&mut tee)?
            };
            csv.end()?;
            if let Some(c) = inputs_csv.as_mut() {
                c.end()?;
            }
            r
        }
        None => go(&mut evtms_solve::NullSink)?,
    };
    let s = &result.summary;
    if let Some(d) = &dir {
        write_json(&d.join("summary.json"), s)?;
        written.push("summary.json".to_string());
        if a.plot {
            written.extend(plot(d, &mem, s)?);
        }
    }
    if let Some(set) = set {
        set.commit("run")?;
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(s)?);
    } else {
        print_human(s)?;
        if let Some(d) = &a.out {
            outln!("wrote {}: {}", d.display(), written.join(", "));
        }
    }
    Ok(())
}

fn print_human(s: &RunSummary) -> Result<()> {
    outln!(
        "layout {} over {} at {:.1} °C ambient: {}",
        s.layout,
        s.cycle,
        s.ambient_c,
        if s.feasible { "feasible" } else { "INFEASIBLE (minimum flows not reached)" }
    );
    outln!(
        "  pumps          {:8.1} W mean, {:.1} kJ, efficiency {:.1}…{:.1} %",
        s.pump_power_mean_w,
        s.pump_energy_kj,
        100.0 * s.pump_efficiency_min,
        100.0 * s.pump_efficiency_max
    );
    outln!("  flow min       {:8.2} l/min motor, {:.2} l/min inverter", s.flow_min_lpm.motor, s.flow_min_lpm.inverter);
    outln!("  warmest motor  {:8.2} °C body, {:.2} °C coolant inlet", s.motor_temp_max_c, s.motor_inlet_temp_max_c);
    outln!(
        "  warmest inv.   {:8.2} °C body, {:.2} °C coolant inlet",
        s.inverter_temp_max_c,
        s.inverter_inlet_temp_max_c
    );
    outln!(
        "  derating       {:8.1} s above the inlet limit, smallest margin {:.2} K",
        s.time_above_derating_s,
        s.derating_margin_min_k
    );
    outln!(
        "  heat           {:8.1} kJ from the drives, {:.1} kJ rejected by the radiator, {:.1} kJ to ambient, \
         {:.1} kJ stored (balance error {:.3} %)",
        s.drive_heat_energy_kj,
        s.radiator_heat_energy_kj,
        s.ambient_loss_kj,
        s.stored_heat_kj,
        s.energy_balance_error_pct
    );
    let h = &s.htc_max_w_per_k;
    outln!(
        "  UA max         {:8.0} W/K radiator coolant–core, {:.0} W/K core–air, {:.0} W/K motor, {:.1} W/K inverter",
        h.radiator_fluid_body,
        h.radiator_body_air,
        h.motor_body_fluid,
        h.inverter_body_fluid
    );
    outln!(
        "  solver         {} steps ({} rejected), {} Jacobians, {:.1} ms wall, {:.0}× real time",
        s.solver.steps,
        s.solver.rejected,
        s.solver.jacobians,
        s.wall_time_s * 1e3,
        s.realtime_factor
    );
    Ok(())
}

/// The paper's Figure 6 for one run: wheel power, drive heat against radiator heat rejection,
/// warmest motor and inverter temperatures; and the coolant side (pump power, flows).
/// The columns the figures of `--plot` show.
const PLOTTED: [&str; 11] = [
    "time_s",
    "wheel_power_kw",
    "drive_heat_kw",
    "radiator_heat_kw",
    "motor_body_max_c",
    "motor_inlet_max_c",
    "inverter_body_max_c",
    "inverter_inlet_max_c",
    "pump_power_w",
    "motor_flow_min_lpm",
    "inverter_flow_min_lpm",
];

fn plot(dir: &Path, mem: &PlotSink, s: &RunSummary) -> Result<Vec<String>> {
    let col = |n: &str| mem.series(n).unwrap_or_default();
    let t = col("time_s");
    let ser = |name: &str, y: Vec<f64>| Series { name: name.into(), x: t.clone(), y };
    let panels = [
        Panel { y_label: "wheel power (kW)".into(), series: vec![ser("4 in-wheel motors", col("wheel_power_kw"))] },
        Panel {
            y_label: "heat power (kW)".into(),
            series: vec![ser("motors + inverters", col("drive_heat_kw")), ser("radiator", col("radiator_heat_kw"))],
        },
        Panel {
            y_label: "motor (°C)".into(),
            series: vec![
                ser("warmest motor body", col("motor_body_max_c")),
                ser("coolant inlet", col("motor_inlet_max_c")),
            ],
        },
        Panel {
            y_label: "inverter (°C)".into(),
            series: vec![
                ser("warmest inverter body", col("inverter_body_max_c")),
                ser("coolant inlet", col("inverter_inlet_max_c")),
            ],
        },
    ];
    let title = format!("evtms run: {} over {} at {:.0} °C", s.layout, s.cycle, s.ambient_c);
    line_panels(&dir.join("figure6"), &title, "time (s)", &panels)?;
    let coolant = [
        Panel { y_label: "pump power (W)".into(), series: vec![ser("all pumps", col("pump_power_w"))] },
        Panel {
            y_label: "flow (l/min)".into(),
            series: vec![
                ser("smallest motor", col("motor_flow_min_lpm")),
                ser("smallest inverter", col("inverter_flow_min_lpm")),
            ],
        },
    ];
    line_panels(&dir.join("coolant"), &title, "time (s)", &coolant)?;
    Ok(["figure6.png", "figure6.svg", "coolant.png", "coolant.svg"].map(String::from).to_vec())
}
