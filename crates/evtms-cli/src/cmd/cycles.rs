//! `evtms cycles`: the built-in cycles and their statistics.

use anyhow::Result;
use evtms_study::cycles::cycle_rows;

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

pub fn run(a: Args) -> Result<()> {
    let rows = cycle_rows(a.cycle.as_deref())?;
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
