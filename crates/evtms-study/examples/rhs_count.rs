//! A fixed amount of work for instruction counts (`valgrind --tool=callgrind`), which CPU
//! steal does not disturb, unlike the criterion timings of `benches/coupled.rs`:
//! `rhs_count rhs` builds B3 and evaluates its right-hand side 10 000 times at t = 100 s;
//! `rhs_count wltc [N]` runs B3 over WLTC once (or N times).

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
        "wltc" => {
            // `rhs_count wltc N`: N runs (the difference of N and 1 runs is the cost of a run
            // after the one-time work: tables sampled once per process, caches)
            let n: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(1);
            for _ in 0..n {
                let r = run(&b3, &vehicle, &wltc, &cond, &mut NullSink).expect("run");
                println!("wltc: motor max {:.6} °C", r.summary.motor_temp_max_c);
            }
        }
        other => {
            eprintln!("rhs_count: `{other}` is neither `rhs` nor `wltc`");
            std::process::exit(2);
        }
    }
}
