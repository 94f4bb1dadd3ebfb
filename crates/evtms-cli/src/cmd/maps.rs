//! `evtms maps`: efficiency and heat-power maps of the motor, the inverter and the drive.

use crate::output::{OutputSet, write_text};
use anyhow::Result;
use evtms_core::units::rpm_to_rads;
use evtms_io::maps::map_to_csv;
use evtms_io::plot::{HeatMap, Series, heat_map};
use evtms_io::vehicle::load_vehicle;
use std::path::PathBuf;

/// Plot (and export) the motor, inverter and drive efficiency and heat-power maps
#[derive(clap::Args)]
pub struct Args {
    /// Directory for the plots (PNG and SVG) and the maps as CSV
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Vehicle TOML file (default: the built-in car)
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Replace the results of an earlier run in DIR (the whole set)
    #[arg(long)]
    force: bool,
}

pub fn run(a: Args) -> Result<()> {
    let cfg = load_vehicle(a.vehicle.as_deref())?;
    let set = OutputSet::begin(&a.out, a.force)?;
    let dir = set.path().to_path_buf();
    let ed = &cfg.edrive;
    let env = &ed.envelope;
    let n_max = env.max_speed_rpm;
    let t_max = env.peak_torque_nm.max(env.regen_torque_nm);
    // the envelope outline, motoring (+) and generating (−)
    let ns: Vec<f64> = (0..=200).map(|k| n_max * k as f64 / 200.0).collect();
    let top: Vec<f64> = ns.iter().map(|&n| env.max_motoring(rpm_to_rads(n))).collect();
    let bottom: Vec<f64> = ns.iter().map(|&n| -env.max_generating(rpm_to_rads(n), f64::INFINITY)).collect();
    let overlay = vec![
        Series { name: "envelope".into(), x: ns.clone(), y: top },
        Series { name: String::new(), x: ns.clone(), y: bottom },
    ];
    let inside = |n: f64, t: f64| {
        let w = rpm_to_rads(n);
        if t >= 0.0 { t <= env.max_motoring(w) } else { -t <= env.max_generating(w, f64::INFINITY) }
    };
    let eta = |which: u8| {
        move |n: f64, t: f64| -> Option<f64> {
            if !inside(n, t) {
                return None;
            }
            let w = rpm_to_rads(n);
            let p = ed.power(t, w);
            if p.mech == 0.0 {
                return None;
            }
            Some(match which {
                0 => p.motor_eta,
                1 => p.inverter_eta,
                _ => p.motor_eta * p.inverter_eta,
            })
        }
    };
    let heat = |which: u8| {
        move |n: f64, t: f64| -> Option<f64> {
            if !inside(n, t) {
                return None;
            }
            let p = ed.power(t, rpm_to_rads(n));
            Some(
                match which {
                    0 => p.motor_heat,
                    1 => p.inverter_heat,
                    _ => p.motor_heat + p.inverter_heat,
                } * 1e-3,
            )
        }
    };
    let mut written = Vec::new();
    let names = ["motor", "inverter", "drive"];
    let heat_max = (0..3u8)
        .map(|k| {
            let f = heat(k);
            let mut m: f64 = 0.0;
            for i in 0..=60 {
                for j in 0..=60 {
                    if let Some(v) = f(n_max * i as f64 / 60.0, -t_max + 2.0 * t_max * j as f64 / 60.0) {
                        m = m.max(v);
                    }
                }
            }
            m
        })
        .collect::<Vec<_>>();
    let speed_torque_map =
        |title: &str, z_label: &str, z: (f64, f64), f: &dyn Fn(f64, f64) -> Option<f64>, stem: String| {
            let m = HeatMap {
                title,
                x_label: "motor speed (rpm)",
                y_label: "torque (N·m)",
                z_label,
                x: (0.0, n_max),
                y: (-t_max, t_max),
                z,
                cells: (120, 120),
                f,
                overlay: overlay.clone(),
            };
            heat_map(&dir.join(stem), &m)
        };
    for (k, name) in names.iter().enumerate() {
        let title = format!("{name} efficiency (motoring above, generating below zero torque)");
        written.extend(speed_torque_map(
            &title,
            "efficiency (-)",
            (0.6, 1.0),
            &eta(k as u8),
            format!("{name}_efficiency"),
        )?);
        let title = format!("{name} heat power");
        let z = (0.0, heat_max[k].max(1e-3));
        written.extend(speed_torque_map(&title, "heat power (kW)", z, &heat(k as u8), format!("{name}_heat_power"))?);
    }
    write_text(&dir.join("motor_map.csv"), &map_to_csv(&ed.motor))?;
    write_text(&dir.join("inverter_map.csv"), &map_to_csv(&ed.inverter))?;
    // peak figures, for the record
    let mut best = (0.0, 0.0, 0.0);
    for i in 1..=120 {
        for j in 1..=120 {
            let n = n_max * i as f64 / 120.0;
            let t = t_max * j as f64 / 120.0;
            if let Some(e) = eta(2)(n, t)
                && e > best.0
            {
                best = (e, n, t);
            }
        }
    }
    outln!(
        "drive efficiency peaks at {:.3} ({:.0} rpm, {:.0} N·m); motor map {} × {} points",
        best.0,
        best.1,
        best.2,
        ed.motor.motoring().x().len(),
        ed.motor.motoring().y().len()
    );
    set.commit("maps")?;
    outln!("wrote {} plots, motor_map.csv and inverter_map.csv to {}", written.len(), a.out.display());
    Ok(())
}
