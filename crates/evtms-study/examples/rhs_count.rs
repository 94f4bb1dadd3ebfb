//! A fixed amount of work for instruction counts (`valgrind --tool=callgrind`), which CPU
//! steal does not disturb, unlike the criterion timings of `benches/coupled.rs`:
//! `rhs_count rhs` builds B3 and evaluates its right-hand side 10 000 times at t = 100 s;
//! `rhs_count states` counts its states by kind;
//! `rhs_count wltc [N]` runs B3 over WLTC once (or N times; `RHS_COUNT_STATS=1` adds the
//! integrator's counters on stderr); `rhs_count ambient N` N times at
//! ambients 45, 44, … °C; `rhs_count table HZ [WINDOW_S]` runs B3's
//! TMS alone on the coupled run's TMS inputs tabulated at HZ (what sharing the drive between
//! the runs of a sweep would run) and prints its cost and its difference from the coupled run;
//! with WINDOW_S, every input averaged over windows of that length (one row at each window's
//! centre, linearly interpolated between them): how far the TMS's step count falls, and its
//! results move, when the drive heat's variation within a window is not resolved.

use evtms_core::system::OdeSystem;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::VehicleConfig;
use evtms_solve::NullSink;
use evtms_study::run::{RunConditions, build, run};
use std::hint::black_box;

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "rhs".into());
    let vehicle = VehicleConfig::builtin();
    let cond = RunConditions::default();
    let wltc = load_cycle("wltc").expect("built-in cycle");
    let b3 = load_layout("B3", None).expect("built-in layout").layout;
    match what.as_str() {
        "rhs" => {
            let (m, x) = build(&b3, &vehicle, &wltc, &cond);
            let mut dx = vec![0.0; x.len()];
            let mut s = 0.0;
            for _ in 0..10_000 {
                m.rhs(100.0, black_box(&x), &mut dx);
                s += black_box(dx[0]);
            }
            println!("rhs: sum of dx[0] = {s:e}");
        }
        "states" => {
            // `rhs_count states`: B3's states by kind, and the pattern's size
            let (m, _) = build(&b3, &vehicle, &wltc, &cond);
            let mut kinds = std::collections::BTreeMap::<String, usize>::new();
            for s in m.states() {
                *kinds.entry(format!("{:?}", s.kind)).or_default() += 1;
            }
            let nnz = m.pattern().nnz();
            println!("states: {} ({kinds:?}), pattern {nnz} entries", m.len());
            if std::env::args().nth(2).as_deref() == Some("names") {
                for s in m.states() {
                    println!("{} {:?}", s.name, s.kind);
                }
            }
        }
        "wltc" => {
            // `rhs_count wltc N`: N runs (the difference of N and 1 runs is the cost of a run
            // after the one-time work: tables sampled once per process, caches)
            let n: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(1);
            for _ in 0..n {
                let r = run(&b3, &vehicle, &wltc, &cond, &mut NullSink).expect("run");
                let s = &r.summary.solver;
                println!(
                    "wltc: motor max {:.6} °C; {} input intervals, {} steps, {} rejected, {} samples",
                    r.summary.motor_temp_max_c, r.report.intervals, s.steps, s.rejected, r.report.samples
                );
                if std::env::var_os("RHS_COUNT_STATS").is_some() {
                    eprintln!("{:?}", r.report.stats);
                }
            }
        }
        "ambient" => {
            // `rhs_count ambient N`: N runs at ambients 45, 44, … °C (what a sweep over the
            // ambient pays per run: the surface tables are sampled per ambient, the coolant side
            // once)
            let n: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(1);
            for k in 0..n {
                let c = RunConditions { ambient_c: 45.0 - k as f64, ..cond };
                let r = run(&b3, &vehicle, &wltc, &c, &mut NullSink).expect("run");
                let s = &r.summary.solver;
                println!(
                    "ambient {:.0} °C: motor max {:.6} °C; {} steps, {} rejected",
                    c.ambient_c, r.summary.motor_temp_max_c, s.steps, s.rejected
                );
            }
        }
        "table" => {
            let hz: f64 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
            let heat = evtms_io::tms_inputs::paper_heat_inputs();
            let mut mem = evtms_solve::sink::MemorySink::default();
            {
                let c = RunConditions { sample_hz: hz, ..cond };
                let mut sel = evtms_solve::sink::Select::new(evtms_io::tms_inputs::columns(&heat), &mut mem);
                run(&b3, &vehicle, &wltc, &c, &mut sel).expect("coupled run");
            }
            let t = std::time::Instant::now();
            let reference = run(&b3, &vehicle, &wltc, &cond, &mut NullSink).expect("coupled run").summary;
            let dt_ref = t.elapsed().as_secs_f64();
            let window_s: Option<f64> = std::env::args().nth(3).and_then(|s| s.parse().ok());
            let rows = match window_s {
                Some(w) => window_means(&mem.rows, (w * hz).round().max(1.0) as usize),
                None => mem.rows.clone(),
            };
            let mut text = mem.columns.join(",") + "\n";
            for r in &rows {
                text += &(r.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",") + "\n");
            }
            let table = evtms_io::tms_inputs::parse_tms_inputs("wltc", &text, cond.ambient_c, &heat).expect("table");
            let t = std::time::Instant::now();
            let r = evtms_study::run::run_table(&b3, &table, "wltc", &cond, &mut NullSink).expect("table run").summary;
            let dt = t.elapsed().as_secs_f64();
            println!(
                "table at {hz} Hz (window {window_s:?} s): {} rows, {} steps (coupled {}), {:.1} ms (coupled {:.1} ms); motor max {:.4} vs {:.4} °C, \
                 inverter max {:.4} vs {:.4} °C, drive heat {:.2} vs {:.2} kJ, pump {:.3} vs {:.3} kJ",
                table.time.len(),
                r.solver.steps,
                reference.solver.steps,
                dt * 1e3,
                dt_ref * 1e3,
                r.motor_temp_max_c,
                reference.motor_temp_max_c,
                r.inverter_temp_max_c,
                reference.inverter_temp_max_c,
                r.drive_heat_energy_kj,
                reference.drive_heat_energy_kj,
                r.pump_energy_kj,
                reference.pump_energy_kj
            );
        }
        other => {
            eprintln!("rhs_count: `{other}` is not `rhs`, `states`, `wltc`, `ambient` or `table`");
            std::process::exit(2);
        }
    }
}

/// The rows (time in column 0) averaged over windows of `w` rows, each mean at its window's
/// centre, with the first and the last row's times kept so that the table spans the run.
fn window_means(rows: &[Vec<f64>], w: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for chunk in rows.chunks(w) {
        let mut m = vec![0.0; chunk[0].len()];
        for r in chunk {
            for (a, v) in m.iter_mut().zip(r) {
                *a += v / chunk.len() as f64;
            }
        }
        out.push(m);
    }
    if let (Some(first), Some(last)) = (rows.first(), rows.last()) {
        if out[0][0] > first[0] {
            let mut head = out[0].clone();
            head[0] = first[0];
            out.insert(0, head);
        }
        if out[out.len() - 1][0] < last[0] {
            let mut tail = out[out.len() - 1].clone();
            tail[0] = last[0];
            out.push(tail);
        }
    }
    out
}
