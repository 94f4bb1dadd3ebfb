//! `evtms fit-curve`: least-squares coefficients of a resistance or pump curve from
//! measured points, printed as a snippet of the component library.

use crate::UsageError;
use anyhow::Result;
use evtms_io::points::read_columns;
use evtms_study::fit::{fit_pump, fit_resistance};
use std::path::PathBuf;

/// Fit k_p1, k_p2 (resistance) or k1..k3 (pump) to measured points by least squares
#[derive(clap::Args)]
pub struct Args {
    /// Which curve: `resistance` (CSV columns flow_lpm,dp_kpa) or `pump` (cmd,flow_lpm,dp_kpa)
    #[arg(value_enum)]
    kind: Kind,
    /// CSV file of measured points
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Print the fit as JSON
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Kind {
    /// Δp = kp1 Q|Q| + kp2 Q
    Resistance,
    /// Δp = k1 Cmd² − k2 Cmd Q − k3 Q²
    Pump,
}

pub fn run(a: Args) -> Result<()> {
    let origin = a.file.display().to_string();
    let text = evtms_io::limits::read_csv_file(&a.file)?;
    match a.kind {
        Kind::Resistance => {
            let c = read_columns(&origin, &text, &["flow_lpm", "dp_kpa"])?;
            if c[0].len() < 3 {
                return Err(UsageError(format!(
                    "{origin}: {} point(s); a resistance fit needs at least 3",
                    c[0].len()
                ))
                .into());
            }
            let f = fit_resistance(&c[0], &c[1]).map_err(|e| UsageError(format!("{origin}: {e}")))?;
            if a.json {
                outln!("{}", serde_json::to_string_pretty(&f)?);
            } else {
                outln!(
                    "# fitted to {} points of {origin}: rms {:.3} kPa, max {:.3} kPa, R² {:.5}",
                    f.points,
                    f.rms_kpa,
                    f.max_error_kpa,
                    f.r2
                );
                outln!("kp1_kpa_per_lpm2 = {:.6e}\nkp2_kpa_per_lpm = {:.6e}", f.kp1_kpa_per_lpm2, f.kp2_kpa_per_lpm);
            }
            if f.kp1_kpa_per_lpm2 < 0.0 || f.kp2_kpa_per_lpm < 0.0 {
                eprintln!(
                    "evtms: warning: {origin}: a coefficient is negative; a component library accepts only kp1, kp2 ≥ 0"
                );
            }
        }
        Kind::Pump => {
            let c = read_columns(&origin, &text, &["cmd", "flow_lpm", "dp_kpa"])?;
            if c[0].len() < 4 {
                return Err(
                    UsageError(format!("{origin}: {} point(s); a pump fit needs at least 4", c[0].len())).into()
                );
            }
            if let Some(bad) = c[0].iter().find(|v| !(0.0..=1.0).contains(*v)) {
                return Err(UsageError(format!("{origin}: cmd {bad} is outside 0…1")).into());
            }
            let f = fit_pump(&c[0], &c[1], &c[2])
                .map_err(|e| UsageError(format!("{origin}: {e} (use several commands and flows)")))?;
            if a.json {
                outln!("{}", serde_json::to_string_pretty(&f)?);
            } else {
                outln!(
                    "# fitted to {} points of {origin}: rms {:.3} kPa, max {:.3} kPa, R² {:.5}",
                    f.points,
                    f.rms_kpa,
                    f.max_error_kpa,
                    f.r2
                );
                outln!(
                    "k1_kpa = {:.6e}\nk2_kpa_per_lpm = {:.6e}\nk3_kpa_per_lpm2 = {:.6e}",
                    f.k1_kpa,
                    f.k2_kpa_per_lpm,
                    f.k3_kpa_per_lpm2
                );
            }
            if f.k1_kpa <= 0.0 || f.k2_kpa_per_lpm < 0.0 || f.k3_kpa_per_lpm2 < 0.0 {
                eprintln!(
                    "evtms: warning: {origin}: a coefficient is out of range; a component library needs k1 > 0, k2, k3 ≥ 0"
                );
            }
        }
    }
    Ok(())
}
