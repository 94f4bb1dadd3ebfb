//! `evtms compare`: every layout over every cycle, the paper's Table 3 and the best layout.

use super::conditions::ConditionArgs;
use super::conditions::OutputArgs;
use crate::UsageError;
use crate::output::{OutputSet, write_json, write_text};
use anyhow::Result;
use evtms_core::cycle::DriveCycle;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::{builtin_layout_names, load_layout};
use evtms_io::plot::{Panel, Series, bars, line_panels};
use evtms_io::vehicle::load_vehicle;
use evtms_study::compare::{CompareRun, Recommendation, compare, recommend, table3_csv, table3_markdown};
use evtms_study::run::RunSummary;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Compare layouts over cycles: the paper's Table 3, comparison plots and a recommendation
#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Print every run's summary and the recommendation as one JSON object on stdout")), mut_arg("out", |a| a.help("Write table3.md, table3.csv, runs/*.json, recommendation.json and plots to this directory")))]
pub struct Args {
    /// Layouts, comma-separated: built-in names or layout TOML files
    #[arg(long, value_delimiter = ',', default_value = "A1,A2,B1,B2,B3", value_name = "LIST")]
    layouts: Vec<String>,
    /// Driving cycles, comma-separated: built-in names or CSV files
    #[arg(long, value_delimiter = ',', default_value = "wltc,artemis", value_name = "LIST")]
    cycles: Vec<String>,
    #[command(flatten)]
    conditions: ConditionArgs,
    #[command(flatten)]
    output: OutputArgs,
}

#[derive(Serialize)]
struct CompareJson<'a> {
    ambient_c: f64,
    runs: Vec<&'a RunSummary>,
    recommendation: &'a Recommendation,
    wall_time_s: f64,
}

pub fn run(a: Args) -> Result<()> {
    let start = Instant::now();
    let cond = a.conditions.conditions()?;
    let layouts = load_all(&a.layouts, "layouts", |s| Ok(load_layout(s, a.conditions.components.as_deref())?.layout))?;
    let cycles = load_all(&a.cycles, "cycles", |s| Ok(load_cycle(s)?))?;
    check_unique(layouts.iter().map(|l| l.name.as_str()), "--layouts")?;
    check_unique(cycles.iter().map(|c| c.name()), "--cycles")?;
    let vehicle = load_vehicle(a.conditions.vehicle.as_deref())?;
    let set = a.output.out.as_deref().map(|d| OutputSet::begin(d, a.output.force)).transpose()?;
    let n = layouts.len() * cycles.len();
    let bar = ProgressBar::new(n as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs {elapsed_precise} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let runs = compare(&layouts, &cycles, &vehicle, &cond, |s| {
        bar.set_message(format!("{} {}", s.layout, s.cycle));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let rec = recommend(&runs);
    let table = table3_markdown(&runs, cond.ambient_c);
    let mut written = Vec::new();
    if let Some(set) = set {
        written = write_outputs(set.path(), &runs, &rec, &table, &cycles)?;
        set.commit("compare")?;
    }
    if a.output.json {
        let j = CompareJson {
            ambient_c: cond.ambient_c,
            runs: runs.iter().map(|r| &r.summary).collect(),
            recommendation: &rec,
            wall_time_s: start.elapsed().as_secs_f64(),
        };
        outln!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        out!("{table}");
        outln!();
        outln!("{}", rec.text);
        let cpu: f64 = runs.iter().map(|r| r.summary.wall_time_s).sum();
        outln!(
            "{n} runs in {:.2} s wall ({:.2} s of simulation work on {} threads)",
            start.elapsed().as_secs_f64(),
            cpu,
            rayon::current_num_threads()
        );
        if let Some(d) = &a.output.out {
            outln!("wrote {}: {}", d.display(), written.join(", "));
        }
    }
    Ok(())
}

fn load_all<T>(specs: &[String], what: &str, load: impl Fn(&str) -> Result<T>) -> Result<Vec<T>> {
    let specs: Vec<&str> = specs.iter().map(|s| s.trim()).filter(|s| !s.is_empty()).collect();
    if specs.is_empty() {
        let known = if what == "layouts" { builtin_layout_names().join(" ") } else { "see `evtms cycles`".into() };
        return Err(UsageError(format!("--{what}: give at least one ({known})")).into());
    }
    specs.into_iter().map(load).collect()
}

fn check_unique<'a>(names: impl Iterator<Item = &'a str>, arg: &str) -> Result<(), UsageError> {
    let mut seen: Vec<&str> = Vec::new();
    for n in names {
        if seen.contains(&n) {
            return Err(UsageError(format!("{arg}: {n} is given twice")));
        }
        seen.push(n);
    }
    Ok(())
}

fn file_stem(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

fn write_outputs(
    d: &Path,
    runs: &[CompareRun],
    rec: &Recommendation,
    table: &str,
    cycles: &[DriveCycle],
) -> Result<Vec<String>> {
    let mut written = Vec::new();
    write_text(&d.join("table3.md"), &format!("{table}\n{}\n", rec.text))?;
    write_text(&d.join("table3.csv"), &table3_csv(runs))?;
    write_json(&d.join("recommendation.json"), rec)?;
    written.extend(["table3.md", "table3.csv", "recommendation.json"].map(String::from));
    let rd = d.join("runs");
    std::fs::create_dir_all(&rd).map_err(|e| UsageError(format!("{}: cannot create directory: {e}", rd.display())))?;
    for r in runs {
        let s = &r.summary;
        write_json(&rd.join(format!("{}_{}.json", file_stem(&s.layout), file_stem(&s.cycle))), s)?;
    }
    written.push(format!("runs/*.json ({})", runs.len()));
    // plots: one temperature chart per cycle (rendered in parallel), pump power bars
    let names: Vec<String> = cycles.iter().map(|c| c.name().to_string()).collect();
    let results: Vec<Result<String>> = names
        .into_par_iter()
        .map(|cycle| {
            let of: Vec<&CompareRun> = runs.iter().filter(|r| r.summary.cycle == cycle).collect();
            let ser = |r: &CompareRun, y: &Vec<f64>| Series {
                name: r.summary.layout.clone(),
                x: r.traces.time_s.clone(),
                y: y.clone(),
            };
            let panels = [
                Panel {
                    y_label: "warmest motor (°C)".into(),
                    series: of.iter().map(|r| ser(r, &r.traces.motor_body_max_c)).collect(),
                },
                Panel {
                    y_label: "warmest inverter (°C)".into(),
                    series: of.iter().map(|r| ser(r, &r.traces.inverter_body_max_c)).collect(),
                },
            ];
            let stem = format!("temperatures_{}", file_stem(&cycle));
            line_panels(
                &d.join(&stem),
                &format!("warmest components over {cycle}, every layout"),
                "time (s)",
                &panels,
            )?;
            Ok(format!("{stem}.png/.svg"))
        })
        .collect();
    for r in results {
        written.push(r?);
    }
    let layouts: Vec<String> = {
        let mut v: Vec<String> = Vec::new();
        for r in runs {
            if !v.contains(&r.summary.layout) {
                v.push(r.summary.layout.clone());
            }
        }
        v
    };
    let series: Vec<(String, Vec<f64>)> = cycles
        .iter()
        .map(|c| {
            let y = layouts
                .iter()
                .map(|l| {
                    runs.iter()
                        .find(|r| &r.summary.layout == l && r.summary.cycle == c.name())
                        .map_or(f64::NAN, |r| r.summary.pump_power_mean_w)
                })
                .collect();
            (c.name().to_string(), y)
        })
        .collect();
    bars(&d.join("pump_power"), "mean electric power of the pumps", "pump power (W)", &layouts, &series)?;
    written.push("pump_power.png/.svg".into());
    Ok(written)
}
