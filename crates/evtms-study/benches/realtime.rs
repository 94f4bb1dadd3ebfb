//! Cost of the real-time step: B3 with fixed 1 ms steps over WLTC (the worst case
//! < 50 µs, p99 < 20 µs per step), and one simulated second (the yardstick of the FMU's
//! `doStep`).

use criterion::{Criterion, criterion_group, criterion_main};
use evtms_core::system::Scheduled;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::VehicleConfig;
use evtms_solve::{FixedOptions, FixedStepper};
use evtms_study::run::{RunConditions, build};
use std::hint::black_box;

fn realtime(c: &mut Criterion) {
    let vehicle = VehicleConfig::builtin();
    let cond = RunConditions::default();
    let wltc = load_cycle("wltc").unwrap();
    let mut g = c.benchmark_group("realtime");
    for name in ["A1", "B3"] {
        let layout = load_layout(name, None).unwrap().layout;
        let (mut m, x0) = build(&layout, &vehicle, &wltc, &cond);
        let opts = FixedOptions::default();
        let h = opts.step;
        let mut stepper = FixedStepper::new(&m, opts);
        let mut x = x0.clone();
        // warm start in the middle of the cycle, where the drive is busy
        let mut t = 600.0;
        let mut breakpoint = m.enter_interval(t);
        stepper.prepare(&m, t, &x).unwrap();
        let advance = |m: &mut _, x: &mut [f64], t: &mut f64, bp: &mut f64, st: &mut FixedStepper| {
            if *t >= *bp - 0.5 * h {
                *bp = Scheduled::enter_interval(m, *t);
            }
            black_box(st.step(m, *t, x));
            *t += h;
            if *t > 1700.0 {
                *t = 600.0;
                *bp = Scheduled::enter_interval(m, *t);
            }
        };
        g.bench_function(format!("step_{name}_1ms"), |b| {
            b.iter(|| advance(&mut m, &mut x, &mut t, &mut breakpoint, &mut stepper))
        });
        g.bench_function(format!("simulated_second_{name}_1ms"), |b| {
            b.iter(|| {
                for _ in 0..1000 {
                    advance(&mut m, &mut x, &mut t, &mut breakpoint, &mut stepper);
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, realtime);
criterion_main!(benches);
