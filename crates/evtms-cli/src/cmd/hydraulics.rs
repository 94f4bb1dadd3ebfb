//! `evtms hydraulics`: a layout's steady operating point under flow control (and its start-up
//! transient).

use super::conditions::OutputArgs;
use crate::UsageError;
use crate::output::{OutputSet, write_json};
use anyhow::Result;
use evtms_core::units::c_to_k;
use evtms_io::csv_sink::CsvSink;
use evtms_io::layouts::load_layout;
use evtms_io::plot::{Panel, Series, line_panels};
use evtms_solve::run::{RunOptions, run_offline};
use evtms_solve::sink::{MemorySink, Sink, Tee};
use evtms_study::hydraulics::{CMD0, HydraulicSystem, HydraulicsSummary, operating_point, transient_options};
use std::path::PathBuf;

/// Solve a layout's coolant network: pump commands, flows, pressure drops, electric power
#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Print the operating point as one JSON object")), mut_arg("out", |a| a.help("Directory for summary.json and, with --transient-s, transient.csv and transient.png/.svg")))]
pub struct Args {
    /// Layout: a built-in name (A1 A2 B1 B2 B3, see `evtms layouts`) or a layout TOML file
    #[arg(long, value_name = "NAME|FILE")]
    layout: String,
    /// Component library TOML (default: the layout's, else the built-in one)
    #[arg(long, value_name = "FILE")]
    components: Option<PathBuf>,
    /// Coolant temperature everywhere [°C]
    #[arg(long, default_value_t = 45.0, value_name = "C", allow_hyphen_values = true)]
    coolant_temp_c: f64,
    #[command(flatten)]
    output: OutputArgs,
    /// Also simulate the start-up transient from rest for this long [s] (needs --out)
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    transient_s: Option<f64>,
}

pub fn run(a: Args) -> Result<()> {
    if !(-40.0..=130.0).contains(&a.coolant_temp_c) {
        return Err(UsageError(format!("--coolant-temp-c {}: must lie in -40…130 °C", a.coolant_temp_c)).into());
    }
    if let Some(s) = a.transient_s {
        if !(s.is_finite() && s > 0.0 && s <= 3600.0) {
            return Err(UsageError(format!("--transient-s {s}: must lie in (0, 3600] s")).into());
        }
        if a.output.out.is_none() {
            return Err(UsageError("--transient-s needs --out DIR for the time series".into()).into());
        }
    }
    let loaded = load_layout(&a.layout, a.components.as_deref())?;
    let layout = &loaded.layout;
    let temp = c_to_k(a.coolant_temp_c);
    let (summary, _) = operating_point(layout, temp)?;
    if let Some(d) = &a.output.out {
        let set = OutputSet::begin(d, a.output.force)?;
        write_json(&set.path().join("summary.json"), &summary)?;
        if let Some(s) = a.transient_s {
            transient(set.path(), layout, temp, s)?;
        }
        set.commit("hydraulics")?;
    }
    if a.output.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_human(&summary)?;
    }
    Ok(())
}

fn print_human(s: &HydraulicsSummary) -> Result<()> {
    outln!("layout {} at {:.1} °C: {}", s.layout, s.coolant_temp_c, if s.feasible { "feasible" } else { "INFEASIBLE" });
    outln!("  pump                     cmd   flow (l/min)   Δp (kPa)   η      P_el (W)");
    for p in &s.pumps {
        outln!(
            "  {:<22} {:5.3} {:10.2} {:11.2}   {:5.3} {:9.2}{}",
            p.name,
            p.cmd,
            p.flow_lpm,
            p.dp_kpa,
            p.efficiency,
            p.electric_power_w,
            if p.saturated { "  (at its limit)" } else { "" }
        );
    }
    outln!("  total electric power {:.2} W, hydraulic {:.2} W", s.total_pump_power_w, s.total_hydraulic_power_w);
    outln!("  component                flow (l/min)   Δp (kPa)");
    for c in s.components.iter().filter(|c| c.kind != "pipe" && c.kind != "pump") {
        outln!("  {:<22} {:10.2} {:11.2}", c.name, c.flow_lpm, c.dp_kpa);
    }
    for b in s.branches.iter().filter(|b| !b.ok) {
        outln!("  short: {} gets {:.2} l/min, needs {:.2}", b.name, b.flow_lpm, b.min_flow_lpm);
    }
    Ok(())
}

fn transient(dir: &std::path::Path, layout: &evtms_core::circuit::Layout, temp: f64, seconds: f64) -> Result<()> {
    let mut sys = HydraulicSystem { net: layout.network(), temp_k: temp };
    let mut x = sys.net.initial_state(CMD0);
    let mut csv = CsvSink::create(&dir.join("transient.csv"), 1)?;
    let mut mem = MemorySink::default();
    let opts =
        RunOptions { t0: 0.0, t_end: seconds, sample_dt: Some((seconds / 2000.0).max(1e-3)), ros: transient_options() };
    {
        let mut tee = Tee(&mut csv, &mut mem);
        run_offline(&mut sys, &mut x, &opts, &mut tee, |_| {})?;
    }
    csv.end()?;
    let t = mem.series("time_s").unwrap_or_default();
    let group = |prefix: &str, suffix: &str| -> Vec<Series> {
        mem.columns
            .iter()
            .enumerate()
            .filter(|(_, c)| c.starts_with(prefix) && c.ends_with(suffix))
            .map(|(i, c)| Series {
                name: c.trim_start_matches(prefix).trim_end_matches(suffix).to_string(),
                x: t.clone(),
                y: mem.rows.iter().map(|r| r[i]).collect(),
            })
            .collect()
    };
    let panels = [
        Panel { y_label: "flow (l/min)".into(), series: group("flow_", "_lpm") },
        Panel { y_label: "pressure (kPa)".into(), series: group("pressure_", "_kpa") },
        Panel { y_label: "pump command (-)".into(), series: group("cmd_", "") },
    ];
    line_panels(&dir.join("transient"), &format!("{}: start-up transient", layout.name), "time (s)", &panels)?;
    Ok(())
}
