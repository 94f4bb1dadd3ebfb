//! The FMU's doStep cost per simulated second against the native fixed-step runner's (the
//! issue's "within 10 %"), B3 part `tms`, 1 ms internal steps, the drive's heat held.

use criterion::{Criterion, criterion_group, criterion_main};
use evtms_core::tms::TmsInputs;
use evtms_core::tms::coupled::Source;
use evtms_core::units::c_to_k;
use evtms_fmu::config::Part;
use evtms_fmu::fmi3;
use evtms_fmu::testing::stage;
use evtms_io::layouts::load_layout;
use evtms_model::{RunConditions, build_with};
use evtms_solve::{FixedOptions, FixedStepper};
use std::ffi::CString;
use std::hint::black_box;

const HEAT: [f64; 8] = [1500.0, 1500.0, 1200.0, 1200.0, 400.0, 400.0, 300.0, 300.0];

fn do_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("fmu");
    // native: the fixed-step integrator on the same TMS model, inputs held
    let layout = load_layout("B3", None).unwrap().layout;
    let (mut m, x0) = build_with(&layout, None, Source::Held, 0.0, &RunConditions::default());
    let mut u = TmsInputs::idle(c_to_k(45.0));
    // heat inputs 0…3: the motors, 4…7: the inverters (the paper's layouts)
    u.heat[..8].copy_from_slice(&HEAT);
    u.vehicle_speed = 15.0;
    m.set_inputs(u);
    let opts = FixedOptions { with_ft: false, ..FixedOptions::default() };
    let mut st = FixedStepper::new(&m, opts);
    let mut x = x0.clone();
    st.prepare(&m, 0.0, &x).unwrap();
    let mut t = 0.0;
    g.bench_function("native_simulated_second_B3", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                black_box(st.step(&m, t, &mut x));
                t += 1e-3;
            }
        })
    });
    // native with the outputs of every step (what a real-time loop sends each period)
    let mut out = vec![0.0; evtms_core::system::Observed::output_names(&m).len()];
    g.bench_function("native_simulated_second_B3_outputs_every_step", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                black_box(st.step(&m, t, &mut x));
                t += 1e-3;
                evtms_core::system::Observed::observe(&m, t, &x, &mut out);
            }
            black_box(out[0])
        })
    });
    // the FMU through its C API (FMI 3): inputs set every communication step
    let (res, token) = stage("B3", Part::Tms, 1e-3, "bench");
    let probe = evtms_fmu::Instance::new(evtms_fmu::Setup::load(&res).unwrap(), &token).unwrap();
    let names = [
        "motor_FL_heat_w",
        "motor_FR_heat_w",
        "motor_RL_heat_w",
        "motor_RR_heat_w",
        "inverter_FL_heat_w",
        "inverter_FR_heat_w",
        "inverter_RL_heat_w",
        "inverter_RR_heat_w",
        "speed_kmh",
    ];
    let vrs: Vec<u32> = names.iter().map(|n| probe.vars.list.iter().find(|v| v.name == *n).unwrap().vr).collect();
    let out_vrs: Vec<u32> = probe.vars.list.iter().filter(|v| v.name.ends_with("_c")).map(|v| v.vr).collect();
    let mut vals = HEAT.to_vec();
    vals.push(54.0);
    let (n, tk, r) =
        (CString::new("bench").unwrap(), CString::new(token).unwrap(), CString::new(res.to_str().unwrap()).unwrap());
    for hc in [0.1f64, 0.01, 0.001] {
        let inst = unsafe {
            fmi3::fmi3InstantiateCoSimulation(
                n.as_ptr(),
                tk.as_ptr(),
                r.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                None,
            )
        };
        unsafe {
            assert_eq!(fmi3::fmi3EnterInitializationMode(inst, false, 0.0, 0.0, false, 0.0), fmi3::OK);
            assert_eq!(fmi3::fmi3ExitInitializationMode(inst), fmi3::OK);
        }
        let steps = (1.0 / hc).round() as usize;
        let mut outs = vec![0.0; out_vrs.len()];
        let mut t = 0.0;
        g.bench_function(format!("fmi3_simulated_second_B3_comm_{}ms", hc * 1e3), |b| {
            b.iter(|| {
                for _ in 0..steps {
                    let (mut a, mut bb, mut e, mut last) = (false, false, false, 0.0);
                    unsafe {
                        fmi3::fmi3SetFloat64(inst, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len());
                        assert_eq!(fmi3::fmi3DoStep(inst, t, hc, true, &mut a, &mut bb, &mut e, &mut last), fmi3::OK);
                        fmi3::fmi3GetFloat64(inst, out_vrs.as_ptr(), out_vrs.len(), outs.as_mut_ptr(), outs.len());
                    }
                    t = last;
                }
                black_box(outs[0])
            })
        });
        unsafe { fmi3::fmi3FreeInstance(inst) };
    }
    g.finish();
}

criterion_group!(benches, do_step);
criterion_main!(benches);
