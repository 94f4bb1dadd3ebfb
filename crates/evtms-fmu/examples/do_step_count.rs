//! Counts the work of the FMU's doStep (FMI 3, B3 part `tms`, 1 ms steps, inputs set and
//! temperatures read every step) for `valgrind --tool=callgrind`: run with N simulated
//! seconds as the argument, twice (N and 10 N), and take the difference over 9 N seconds.

use evtms_fmu::config::Part;
use evtms_fmu::fmi3;
use evtms_fmu::testing::stage;
use std::ffi::CString;

const HEAT: [f64; 8] = [1500.0, 1500.0, 1200.0, 1200.0, 400.0, 400.0, 300.0, 300.0];

fn main() {
    let secs: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let (res, token) = stage("B3", Part::Tms, 1e-3, "count");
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
        (CString::new("count").unwrap(), CString::new(token).unwrap(), CString::new(res.to_str().unwrap()).unwrap());
    let hc = 1e-3;
    // SAFETY: the FMI 3 C API called as the standard prescribes, on an instance we own.
    unsafe {
        let inst = fmi3::fmi3InstantiateCoSimulation(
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
        );
        assert_eq!(fmi3::fmi3EnterInitializationMode(inst, false, 0.0, 0.0, false, 0.0), fmi3::OK);
        assert_eq!(fmi3::fmi3ExitInitializationMode(inst), fmi3::OK);
        let mut outs = vec![0.0; out_vrs.len()];
        let mut t = 0.0;
        for _ in 0..(secs / hc).round() as usize {
            let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
            fmi3::fmi3SetFloat64(inst, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len());
            assert_eq!(fmi3::fmi3DoStep(inst, t, hc, true, &mut a, &mut b, &mut e, &mut last), fmi3::OK);
            fmi3::fmi3GetFloat64(inst, out_vrs.as_ptr(), out_vrs.len(), outs.as_mut_ptr(), outs.len());
            t = last;
        }
        println!("{} s simulated, warmest body read {:.3} °C", secs, outs.iter().cloned().fold(f64::MIN, f64::max));
        fmi3::fmi3FreeInstance(inst);
    }
}
