//! A loopback NRT run driven by a small Rust master: the slave's outputs equal, bit for bit,
//! those of the fixed-step driver stepped directly with the same inputs; and the safe state
//! of `evtms rt` when the inputs stop.

mod common;

use common::*;
use evtms_core::tms::coupled::Source;
use evtms_core::tms::integral;
use evtms_dcp::codes::{LogLevel, LogMode, OpMode, PduType};
use evtms_dcp::log;
use evtms_dcp::pdu::Pdu;
use evtms_dcp::{ServeOptions, SlaveModel};
use evtms_fmu::variables::{Causality, OutputKind, Role};
use evtms_model::{FixedDriver, RunConditions, build_with};
use evtms_solve::FixedOptions;

/// The inputs of communication step `k` (heat powers rising and falling, speed, ambient, fan,
/// one pump overridden for a while).
fn inputs_at(k: usize, names: &[String]) -> Vec<f64> {
    let s = (k as f64 * 0.37).sin();
    names
        .iter()
        .map(|n| match n.as_str() {
            n if n.ends_with("_heat_w") => 800.0 + 600.0 * s + if n.starts_with("inverter") { 100.0 } else { 0.0 },
            "speed_kmh" => 60.0 + 30.0 * s,
            "ambient_c" => 45.0,
            "fan_cmd" => 0.0,
            n if n.starts_with("pump_cmd_") => {
                if (20..40).contains(&k) && n.ends_with("front_motor") {
                    0.8
                } else {
                    -1.0
                }
            }
            _ => 0.0,
        })
        .collect()
}

#[test]
fn nrt_outputs_equal_the_driver_stepped_directly_bit_for_bit() {
    let probe = SlaveModel::new(setup()).expect("model");
    let inputs: Vec<u64> =
        probe.vars.list.iter().filter(|v| v.causality == Causality::Input).map(|v| v.vr as u64).collect();
    let outputs: Vec<u64> =
        probe.vars.list.iter().filter(|v| v.causality == Causality::Output).map(|v| v.vr as u64).collect();
    let names: Vec<String> = probe.vars.inputs.iter().map(|s| s.name.clone()).collect();
    let slave = spawn_slave(ServeOptions { once: true, ..ServeOptions::default() });
    let mut m = Master::new(slave.addr);
    m.configure(OpMode::NRT, &inputs, &outputs);
    m.run();
    const N: usize = 60;
    const STEPS: u32 = 50; // 50 ms communication steps of 50 internal 1 ms steps
    let mut got = Vec::new();
    for k in 0..N {
        got.push(m.step(Some(&inputs_at(k, &names)), STEPS));
    }
    m.end();
    let summary = slave.handle.join().expect("slave");
    assert_eq!(summary.do_steps, N as u64);
    assert_eq!(summary.protocol.nacks, 0);
    assert_eq!(summary.protocol.data_accepted, N as u64);
    assert_eq!(summary.safe_state_entries, 0);

    // the reference: the driver built from the same conditions (the parameters' values) and
    // stepped directly
    let s = setup();
    let param = |name: &str| probe.vars.list.iter().find(|v| v.name == name).and_then(|v| v.start).unwrap();
    let cond = RunConditions {
        initial_temp_c: Some(param("initial_temp_c")),
        motor_min_flow_lpm: Some(param("motor_min_flow_lpm")),
        inverter_min_flow_lpm: Some(param("inverter_min_flow_lpm")),
        ..s.conditions
    };
    let (model, x) = build_with(&s.layout, None, Source::Held, 0.0, &cond);
    let opts = FixedOptions { step: 1e-3, ..FixedOptions::default() };
    let mut d = FixedDriver::new(model, x, 0.0, opts, probe.vars.inputs.clone()).expect("driver");
    let out_role: Vec<Role> = outputs.iter().map(|&vr| probe.vars.list[vr as usize].role).collect();
    for (k, row) in got.iter().enumerate() {
        for (i, v) in inputs_at(k, &names).into_iter().enumerate() {
            d.set_input(i, v).expect("in range");
        }
        d.apply_inputs();
        d.invalidate_outputs();
        let t0 = k as f64 * 0.05;
        let h = 0.05 / STEPS as f64;
        for j in 0..STEPS {
            d.set_time(t0 + j as f64 * h);
            d.step_by(h);
        }
        d.set_time(((k + 1) * STEPS as usize) as f64 * 1e-3);
        d.invalidate_outputs();
        let i0 = d.model.tms0() + d.model.tms.integrals();
        for (c, role) in out_role.iter().enumerate() {
            let want = match *role {
                Role::Output(OutputKind::Column(col)) => d.outputs()[col],
                Role::Output(OutputKind::PumpEnergy) => d.x[i0 + integral::PUMP] * 1e-3,
                Role::Output(OutputKind::DriveHeatEnergy) => d.x[i0 + integral::DRIVE_HEAT] * 1e-3,
                _ => unreachable!(),
            };
            assert_eq!(
                row[c].to_bits(),
                want.to_bits(),
                "step {k}, output {}: {} over DCP, {want} directly",
                probe.vars.list[outputs[c] as usize].name,
                row[c]
            );
        }
    }
    // the inputs changed the model: the motors warmed and the overridden pump moved
    let col = |name: &str| outputs.iter().position(|&vr| probe.vars.list[vr as usize].name == name).unwrap();
    let body = col("motor_body_max_c");
    assert!(got[N - 1][body] > got[0][body] + 0.01, "the motors warm up under 800 W each");
}

#[test]
fn inputs_that_stop_put_the_pumps_at_full_command_until_they_return() {
    let probe = SlaveModel::new(setup()).expect("model");
    let inputs: Vec<u64> =
        probe.vars.list.iter().filter(|v| v.causality == Causality::Input).map(|v| v.vr as u64).collect();
    let names: Vec<String> = probe.vars.inputs.iter().map(|s| s.name.clone()).collect();
    let cmds: Vec<u64> = probe
        .vars
        .list
        .iter()
        .filter(|v| v.causality == Causality::Output && v.name.starts_with("cmd_pump_"))
        .map(|v| v.vr as u64)
        .collect();
    let max_cmd: Vec<f64> = probe.driver.model.tms.net.pumps.iter().map(|p| p.model.max_cmd).collect();
    assert_eq!(cmds.len(), max_cmd.len());
    let slave = spawn_slave(ServeOptions { once: true, input_timeout_s: 0.5 });
    let mut m = Master::new(slave.addr);
    m.logging = Some((LogLevel::INFORMATION, LogMode::LOG_ON_REQUEST));
    m.configure(OpMode::NRT, &inputs, &cmds);
    m.run();
    let mut rows = Vec::new();
    // 1 s with inputs, 2 s without, 1 s with: 100 ms steps
    for k in 0..40 {
        let send = !(10..30).contains(&k);
        rows.push(m.step(send.then(|| inputs_at(0, &names)).as_deref(), 100));
    }
    // the log tells when the safe state came and went (INF_log, log on request)
    let r = m.request(|seq| Pdu::InfLog { seq, receiver: ID, category: 1, max_num: 10 });
    let Pdu::Response { kind: PduType::RSP_log_ack, entries, .. } = r else { panic!("{r:?}") };
    assert_eq!(entries.len(), 2 * (9 + 16), "two entries of two float64 arguments: {entries:?}");
    let (on, off) = (&entries[..25], &entries[25..]);
    assert_eq!((on[8], off[8]), (log::SAFE_ON, log::SAFE_OFF));
    let arg = |e: &[u8], i: usize| f64::from_le_bytes(e[9 + 8 * i..17 + 8 * i].try_into().unwrap());
    assert!((1.4..=1.5 + 1e-9).contains(&arg(on, 0)), "safe state at t = {}", arg(on, 0));
    assert!((arg(off, 0) - 3.0).abs() < 1e-9, "inputs back at t = 3 s: {}", arg(off, 0));
    m.end();
    let summary = slave.handle.join().expect("slave");
    assert_eq!(summary.safe_state_entries, 1);
    // inputs last came with step 9 (t = 0.9 s); the timeout of 0.5 s passes at t = 1.4 s
    // (step 14 or 15, by rounding); every pump then runs at (or, where the pump's power
    // limits it, just below) its full command, far above the flow control's command, and
    // returns to flow control when the inputs return with step 30
    let frac = |k: usize, p: usize| rows[k][p] / max_cmd[p];
    for p in 0..max_cmd.len() {
        for k in 0..14 {
            assert!((rows[k][p] - rows[0][p]).abs() < 0.01 && frac(k, p) < 0.8, "step {k}, pump {p}: flow control");
        }
        for k in 15..30 {
            assert!(frac(k, p) > 0.95, "step {k}, pump {p}: {} near its full command {}", rows[k][p], max_cmd[p]);
        }
        for k in 30..40 {
            assert!(frac(k, p) < 0.8, "step {k}, pump {p}: {} back under flow control", rows[k][p]);
        }
    }
    assert!(
        (1.5..=1.61).contains(&summary.safe_state_s),
        "safe from t = 1.4 or 1.5 s to 3 s: {}",
        summary.safe_state_s
    );
}

#[test]
fn a_parameter_set_before_the_run_starts_the_model_there() {
    let probe = SlaveModel::new(setup()).expect("model");
    let vr = |name: &str| probe.vars.list.iter().find(|v| v.name == name).map(|v| v.vr as u64).unwrap();
    let outputs = [vr("motor_body_max_c"), vr("radiator_fluid_c")];
    let slave = spawn_slave(ServeOptions { once: true, ..ServeOptions::default() });
    let mut m = Master::new(slave.addr);
    m.parameters = vec![(vr("initial_temp_c"), 30.0)];
    m.configure(OpMode::NRT, &[], &outputs);
    m.run();
    let row = m.step(None, 10);
    m.end();
    slave.handle.join().expect("slave");
    // 10 ms after a start at 30 °C (the ambient is 45 °C): still at 30 °C
    for (i, t) in row.iter().enumerate() {
        assert!((t - 30.0).abs() < 0.01, "output {i}: {t} °C");
    }
}

#[test]
fn part_full_follows_the_speed_set_point() {
    let probe = SlaveModel::new(setup_full()).expect("model");
    let vr = |name: &str, c: Causality| {
        probe.vars.list.iter().find(|v| v.name == name && v.causality == c).map(|v| v.vr as u64).unwrap()
    };
    let inputs = [vr("speed_setpoint_kmh", Causality::Input)];
    let outputs = [vr("speed_kmh", Causality::Output), vr("pump_energy_kj", Causality::Output)];
    let slave = spawn_slave_of(setup_full(), ServeOptions { once: true, ..ServeOptions::default() });
    let mut m = Master::new(slave.addr);
    m.configure(OpMode::NRT, &inputs, &outputs);
    m.run();
    // a ramp from standstill to 36 km/h over 10 s, then held for 5 s: 0.2 s steps
    let mut rows = Vec::new();
    for k in 0..75 {
        let v = (k as f64 * 0.2 * 3.6).min(36.0);
        rows.push(m.step(Some(&[v]), 200));
    }
    m.end();
    slave.handle.join().expect("slave");
    let last = rows.last().unwrap();
    assert!((last[0] - 36.0).abs() < 1.0, "the driver holds the set point: {} km/h", last[0]);
    assert!(rows[25][0] > 10.0 && rows[25][0] < 25.0, "half-way up the ramp at 5 s: {} km/h", rows[25][0]);
    assert!(last[1] > rows[10][1] && rows[10][1] > 0.0, "the pumps use energy");
}
