//! `evtms cycles`: the built-in cycles and their statistics.

use anyhow::Result;
use evtms_io::cycles::{BUILTIN_CYCLES, builtin_cycle, load_cycle};
use serde::Serialize;

/// List the built-in driving cycles (or describe a cycle file)
#[derive(clap::Args)]
pub struct Args {
    /// Describe this cycle (built-in name or CSV file) instead of listing the built-ins
    #[arg(long, value_name = "NAME|FILE")]
    cycle: Option<String>,
    /// Print JSON instead of a table
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Row {
    name: String,
    description: String,
    duration_s: f64,
    distance_km: f64,
    v_max_kmh: f64,
    v_mean_kmh: f64,
    accel_max_m_per_s2: f64,
    decel_max_m_per_s2: f64,
}

pub fn run(a: Args) -> Result<()> {
    let list: Vec<(String, String, evtms_core::cycle::DriveCycle)> = match &a.cycle {
        Some(spec) => vec![(spec.clone(), "user cycle".into(), load_cycle(spec)?)],
        None => BUILTIN_CYCLES
            .iter()
            .map(|c| (c.name.to_string(), c.description.to_string(), builtin_cycle(c.name).expect("built-in")))
            .collect(),
    };
    let rows: Vec<Row> = list
        .into_iter()
        .map(|(name, description, c)| {
            let s = c.stats();
            Row {
                name,
                description,
                duration_s: s.duration_s,
                distance_km: s.distance_m * 1e-3,
                v_max_kmh: s.v_max * 3.6,
                v_mean_kmh: s.v_mean * 3.6,
                accel_max_m_per_s2: s.accel_max,
                decel_max_m_per_s2: s.decel_max,
            }
        })
        .collect();
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    outln!(
        "| cycle | duration (s) | distance (km) | v_max (km/h) | v_mean (km/h) | max accel (m/s²) | max decel (m/s²) | description |"
    );
    outln!("|---|---:|---:|---:|---:|---:|---:|---|");
    for r in rows {
        outln!(
            "| {} | {:.0} | {:.3} | {:.1} | {:.2} | {:.3} | {:.3} | {} |",
            r.name,
            r.duration_s,
            r.distance_km,
            r.v_max_kmh,
            r.v_mean_kmh,
            r.accel_max_m_per_s2,
            r.decel_max_m_per_s2,
            r.description
        );
    }
    Ok(())
}
