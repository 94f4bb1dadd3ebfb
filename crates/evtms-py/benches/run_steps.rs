//! The Rust yardstick of `evtms.Model.run_steps`: B3's TMS (part `tms`) stepped by the one
//! fixed-step driver over 600 000 steps of 1 ms, the inputs set from a table before every
//! step and three outputs recorded after it, the loop `run_steps` runs. Compare with
//! `bench/bench_python.py` (the same table through Python).

use criterion::{Criterion, criterion_group, criterion_main};
use evtms_core::system::Observed;
use evtms_core::tms::coupled::Source;
use evtms_io::layouts::load_layout;
use evtms_model::{FixedDriver, RunConditions, Scenario};
use evtms_solve::FixedOptions;
use std::hint::black_box;

/// Rows of the table (one step each).
const ROWS: usize = 600_000;
/// Outputs recorded per row.
const RECORDED: [&str; 3] = ["time_s", "pump_power_w", "motor_body_max_c"];

/// The input table of `bench/bench_python.py`: every heat input 500 + 400 sin(2π t / 60 s)
/// W, the speed 60 + 30 sin(2π t / 120 s) km/h.
fn table(names: &[String]) -> Vec<(String, Vec<f64>)> {
    let t = |r: usize| r as f64 * 1e-3;
    let tau = std::f64::consts::TAU;
    names
        .iter()
        .map(|n| {
            let c = if n == "speed_kmh" {
                (0..ROWS).map(|r| 60.0 + 30.0 * (tau * t(r) / 120.0).sin()).collect()
            } else {
                (0..ROWS).map(|r| 500.0 + 400.0 * (tau * t(r) / 60.0).sin()).collect()
            };
            (n.clone(), c)
        })
        .collect()
}

fn driver() -> FixedDriver {
    let layout = load_layout("B3", None).expect("built-in layout").layout;
    let s = Scenario::new(layout, None, Source::Held, "bench", RunConditions::default()).expect("scenario");
    let (model, x) = s.build();
    let specs = s.inputs(&model.tms);
    let opts = FixedOptions { step: 1e-3, with_ft: false, ..FixedOptions::default() };
    FixedDriver::new(model, x, 0.0, opts, specs).expect("driver")
}

fn run_steps(c: &mut Criterion) {
    let d0 = driver();
    let heat: Vec<String> =
        d0.inputs().iter().map(|s| s.name.clone()).filter(|n| n.ends_with("_heat_w") || n == "speed_kmh").collect();
    let table = table(&heat);
    let cols: Vec<(usize, &Vec<f64>)> = table.iter().map(|(n, c)| (d0.input_index(n).expect("input"), c)).collect();
    let names = d0.model.output_names();
    let keep: Vec<usize> = RECORDED.iter().map(|r| names.iter().position(|n| n == r).expect("output")).collect();
    let mut g = c.benchmark_group("run_steps");
    g.sample_size(10);
    g.bench_function("B3_tms_600000_steps_1ms", |b| {
        b.iter(|| {
            let mut d = d0.clone();
            let h = d.step_size();
            let mut rec: Vec<Vec<f64>> = keep.iter().map(|_| Vec::with_capacity(ROWS)).collect();
            for r in 0..ROWS {
                for (i, c) in &cols {
                    d.try_set_input(*i, c[r]);
                }
                d.apply_inputs();
                d.invalidate_outputs();
                d.set_time(r as f64 * h);
                black_box(d.step_by(h));
                d.set_time((r + 1) as f64 * h);
                let out = d.outputs();
                for (v, &k) in rec.iter_mut().zip(&keep) {
                    v.push(out[k]);
                }
            }
            black_box(rec)
        })
    });
    g.finish();
}

criterion_group!(benches, run_steps);
criterion_main!(benches);
