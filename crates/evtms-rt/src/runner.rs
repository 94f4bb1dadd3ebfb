//! The real-time loop: one fixed step of the coupled model per period, with the signal
//! exchange of an optional [`Link`] between steps.
//!
//! Per step: take up the datagrams that arrived, apply the inputs (or the safe state when
//! the peer is silent), step the model (the bounded-cost part: no allocation, no lock, no
//! I/O), compute the outputs, send them, record the timing, wait for the next period.

use crate::link::{Link, LinkReport};
use crate::pace::{Pace, Pacer, StepTimer, TimingSummary};
use crate::signals::{Input, InputMode};
use evtms_core::powertrain::{DriveCommand, EDrive, N_WHEELS};
use evtms_core::system::{Observed, OdeSystem, Scheduled};
use evtms_core::tms::coupled::CoupledModel;
use evtms_core::units::c_to_k;
use evtms_solve::{FixedOptions, FixedStepper, Sink};
use serde::Serialize;
use std::time::{Duration, Instant};

/// Consecutive failed steps after which a run ends by default (0.1 s at 1 ms).
pub const MAX_CONSECUTIVE_FAILURES: u64 = 100;
/// Name of the column the loop adds to the sampled rows: steps that failed since the
/// previous sample (0 in a healthy run).
pub const FAILED_STEPS_COLUMN: &str = "failed_steps";

/// Why a real-time run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// all the steps asked for were taken
    Completed,
    /// SIGINT or SIGTERM (the signal number is in the report)
    Signal,
    /// too many consecutive failed steps
    FailedSteps,
}

/// Settings of a real-time run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RtOptions {
    /// integration step (and period of the loop) \[s\]
    pub step: f64,
    /// simulated time to run \[s\]
    pub duration: f64,
    /// pacing
    pub pace: Pace,
    /// steps from one Jacobian refresh to the next
    pub jacobian_period: usize,
    /// spin before each period boundary instead of sleeping
    pub spin: Duration,
    /// sampling of the output rows sent to the sink (`None`: none) \[s\]
    pub sample_dt: Option<f64>,
    /// lockstep co-simulation: before each step wait for the peer's datagram of that
    /// simulated time minus this lookahead (`None`: free-running, never wait) \[s\]
    pub lockstep: Option<f64>,
    /// lockstep: resend our last datagram after this long without an answer
    pub retransmit: Duration,
    /// end the loop at the end of the period in which SIGINT or SIGTERM arrived
    /// ([`crate::stop`]; the caller installs the handler)
    pub stop_on_signal: bool,
    /// end the run after this many consecutive failed steps (the model cannot go on)
    pub max_consecutive_failures: u64,
}

impl Default for RtOptions {
    fn default() -> Self {
        Self {
            step: 1e-3,
            duration: 60.0,
            pace: Pace::Realtime,
            jacobian_period: 500,
            spin: Duration::from_micros(200),
            sample_dt: Some(1.0),
            lockstep: None,
            retransmit: Duration::from_millis(2),
            stop_on_signal: false,
            max_consecutive_failures: MAX_CONSECUTIVE_FAILURES,
        }
    }
}

/// Report of a real-time run (`evtms rt --json`).
#[derive(Debug, Clone, Serialize)]
pub struct RtReport {
    /// where the drive inputs came from
    pub mode: InputMode,
    /// pacing
    pub pace: Pace,
    /// step \[ms\]
    pub step_ms: f64,
    /// states of the model
    pub states: usize,
    /// simulated time \[s\]
    pub simulated_s: f64,
    /// wall-clock time \[s\]
    pub wall_s: f64,
    /// steps taken
    pub steps: u64,
    /// steps that could not be taken (singular matrix, non-finite state: the state was held)
    pub failed_steps: u64,
    /// longest run of consecutive failed steps
    pub failed_run_max: u64,
    /// why the run ended
    pub stop_reason: StopReason,
    /// whether SIGINT or SIGTERM ended the run (what was measured until then is reported)
    pub stopped_by_signal: bool,
    /// the signal that ended the run (2 SIGINT, 15 SIGTERM)
    pub signal: Option<i32>,
    /// timing of the model step (inputs, step, outputs) and of the loop
    pub timing: TimingSummary,
    /// the same for the whole loop body including the datagram I/O
    pub loop_timing: TimingSummary,
    /// Jacobian refreshes completed
    pub jacobians: usize,
    /// link counters (with a peer)
    pub link: Option<LinkReport>,
    /// warmest motor body at the end \[°C\]
    pub motor_body_max_c: f64,
    /// warmest inverter body at the end \[°C\]
    pub inverter_body_max_c: f64,
    /// electric power of the pumps at the end \[W\]
    pub pump_power_w: f64,
}

/// The inputs a link sets, applied to the model.
struct Inputs {
    mode: InputMode,
    edrive: Option<EDrive>,
    wheel_radius: f64,
    safe: bool,
    overrides: Vec<Option<f64>>,
    /// last valid motor torques \[N·m\] (a non-finite value keeps the previous one)
    torque: [f64; N_WHEELS],
    /// last valid motor speeds \[rpm\]
    speed_rpm: [f64; N_WHEELS],
    /// last valid friction-brake force \[N\]
    brake: f64,
    /// heat inputs of each station's motor and inverter
    slots: [(Option<usize>, Option<usize>); N_WHEELS],
}

/// Sets heat input `slot` (a station without that component has none).
#[inline]
fn set_heat(u: &mut evtms_core::tms::TmsInputs, slot: Option<usize>, v: f64) {
    if let Some(s) = slot {
        u.heat[s] = v;
    }
}

impl Inputs {
    fn apply(&mut self, m: &mut CoupledModel, link: &Link, t: f64) {
        if !link.has_values() {
            return;
        }
        let mut u = m.tms.inputs;
        let mut vehicle_speed = None;
        for (i, input) in link.map.inputs.iter().enumerate() {
            let v = link.value(i, t);
            match *input {
                Input::PumpCmd(p) => {
                    // in range (the link refused the rest): negative or NaN hands back to flow control
                    self.overrides[p] = if v >= 0.0 { Some(v) } else { None };
                    continue;
                }
                _ if !v.is_finite() => continue,
                Input::MotorHeat(w) => set_heat(&mut u, self.slots[w].0, v.max(0.0)),
                Input::InverterHeat(w) => set_heat(&mut u, self.slots[w].1, v.max(0.0)),
                Input::Speed => vehicle_speed = Some(v / 3.6),
                Input::Torque(w) => self.torque[w] = v,
                Input::MotorSpeed(w) => self.speed_rpm[w] = v,
                Input::BrakeForce => self.brake = v.min(0.0),
                Input::Ambient => {
                    u.ambient = c_to_k(v);
                    m.ambient = u.ambient;
                }
                Input::Fan => {
                    u.fan = v;
                    m.fan = u.fan;
                }
                Input::Ignored => {}
            }
        }
        match self.mode {
            InputMode::Bench => {
                if let Some(e) = &self.edrive {
                    let mut v_sum = 0.0;
                    for w in 0..N_WHEELS {
                        let omega = self.speed_rpm[w] * std::f64::consts::PI / 30.0;
                        let p = e.power(self.torque[w], omega);
                        set_heat(&mut u, self.slots[w].0, p.motor_heat);
                        set_heat(&mut u, self.slots[w].1, p.inverter_heat);
                        v_sum += omega * self.wheel_radius;
                    }
                    u.vehicle_speed = vehicle_speed.unwrap_or(v_sum / N_WHEELS as f64);
                }
            }
            InputMode::Torque => {
                if let Some(d) = m.drive.as_mut() {
                    d.command = DriveCommand::Torques { torque: self.torque, brake_force: self.brake };
                }
            }
            InputMode::Heat => {
                if let Some(v) = vehicle_speed {
                    u.vehicle_speed = v;
                }
            }
            InputMode::Cycle => {}
        }
        m.set_inputs(u);
        self.set_pumps(m);
    }

    fn set_pumps(&self, m: &mut CoupledModel) {
        for (p, pump) in m.tms.net.pumps.iter_mut().enumerate() {
            pump.cmd_override = if self.safe { Some(pump.model.max_cmd) } else { self.overrides[p] };
        }
    }
}

/// Runs `model` from state `x` at `t0` in real time (or unpaced), exchanging signals over
/// `link`; `edrive` turns bench inputs (torque, speed) into heat powers. Output rows go to
/// `sink` every `opts.sample_dt`.
pub fn run_rt(
    model: &mut CoupledModel,
    x: &mut [f64],
    t0: f64,
    mut link: Option<&mut Link>,
    edrive: Option<EDrive>,
    wheel_radius: f64,
    opts: &RtOptions,
    sink: &mut dyn Sink,
) -> Result<RtReport, evtms_solve::run::RunError> {
    let mode = link.as_ref().map(|l| l.map.mode).unwrap_or(InputMode::Cycle);
    let cycle_driven = matches!(model.source, evtms_core::tms::coupled::Source::Cycle(_));
    let fixed = FixedOptions {
        step: opts.step,
        jacobian_period: opts.jacobian_period,
        with_ft: cycle_driven,
        ..Default::default()
    };
    let mut stepper = FixedStepper::new(model, fixed);
    let names = model.output_names();
    let mut out = vec![0.0; names.len()];
    let col = |n: &str| names.iter().position(|c| c == n);
    let (c_motor, c_inv, c_pump) = (col("motor_body_max_c"), col("inverter_body_max_c"), col("pump_power_w"));
    let mut columns = names.clone();
    columns.push(FAILED_STEPS_COLUMN.to_string());
    let width = columns.len();
    sink.begin(&columns)?;
    let mut breakpoint = model.enter_interval(t0);
    stepper.prepare(model, t0, x)?;
    let mut inputs = Inputs {
        mode,
        edrive,
        wheel_radius,
        safe: false,
        overrides: vec![None; model.tms.net.pumps.len()],
        torque: [0.0; N_WHEELS],
        speed_rpm: [0.0; N_WHEELS],
        brake: 0.0,
        slots: std::array::from_fn(|w| {
            use evtms_core::component::HeatSource;
            (model.tms.heat_slot(HeatSource::DriveMotor(w)), model.tms.heat_slot(HeatSource::DriveInverter(w)))
        }),
    };
    let h = opts.step;
    let n_steps = (opts.duration / h).round().max(0.0) as u64;
    let mut timer = StepTimer::default();
    let mut loop_timer = StepTimer::default();
    let mut pacer = Pacer::new(Duration::from_secs_f64(h), opts.spin);
    let mut failed = 0;
    let mut failed_run = 0u64;
    let mut failed_run_max = 0u64;
    let mut failed_since_sample = 0u64;
    let mut stop_reason = StopReason::Completed;
    let mut signal = None;
    let mut steps_taken = 0u64;
    let sample_every = opts.sample_dt.map(|dt| ((dt / h).round() as u64).max(1));
    // the samples wait in memory reserved here and reach the sink after the loop: no I/O in a
    // period (the file sinks publish their file at the end anyway)
    let n_samples = sample_every.map(|e| (n_steps / e) as usize + 1).unwrap_or(0);
    let mut samples: Vec<f64> = Vec::with_capacity(n_samples * width);
    let start = Instant::now();
    if let Some(l) = link.as_deref_mut() {
        l.restart_clock();
    }
    pacer.restart();
    let send_every = link.as_ref().map(|l| l.map.link.send_every.max(1) as u64).unwrap_or(1);
    for k in 0..n_steps {
        if opts.stop_on_signal
            && let Some(sig) = crate::stop::requested()
        {
            stop_reason = StopReason::Signal;
            signal = Some(sig);
            break;
        }
        let t = t0 + k as f64 * h;
        let body_start = Instant::now();
        let lateness = body_start.saturating_duration_since(pacer.period_start());
        // inputs from the peer
        if let Some(l) = link.as_deref_mut() {
            if let Some(lookahead) = opts.lockstep {
                if k % send_every == 0 {
                    // our outputs of this instant first, so the peer can advance too
                    model.observe(t, x, &mut out);
                    l.send(t, &out, inputs.safe);
                    // a peer that stays away past the timeout: the silence check below puts
                    // the model in its safe state and the run goes on
                    l.wait_for(t - lookahead, opts.retransmit, Duration::from_secs_f64(l.map.link.timeout));
                }
            } else {
                l.poll();
            }
            l.take_up(t);
            let silent = l.silent(Instant::now());
            if silent != inputs.safe {
                inputs.safe = silent;
                l.note_safe(0.0, silent);
                inputs.set_pumps(model);
                stepper.refresh_jacobian_soon();
            }
            if inputs.safe {
                l.note_safe(h, false);
            } else {
                inputs.apply(model, l, t);
            }
        }
        let compute_start = Instant::now();
        if t >= breakpoint - 1e-9 {
            breakpoint = model.enter_interval(t);
        }
        if stepper.step(model, t, x) {
            failed_run = 0;
        } else {
            failed += 1;
            failed_run += 1;
            failed_since_sample += 1;
            failed_run_max = failed_run_max.max(failed_run);
        }
        steps_taken = k + 1;
        let t_new = t0 + (k + 1) as f64 * h;
        let send_now = link.is_some() && opts.lockstep.is_none() && (k + 1) % send_every == 0;
        let sample_now = sample_every.is_some_and(|e| (k + 1) % e == 0);
        if send_now || sample_now || k + 1 == n_steps {
            model.observe(t_new, x, &mut out);
        }
        let compute = compute_start.elapsed();
        if let Some(l) = link.as_deref_mut()
            && send_now
        {
            l.send(t_new, &out, inputs.safe);
        }
        if sample_now && samples.len() + width <= samples.capacity() {
            samples.extend_from_slice(&out);
            samples.push(failed_since_sample as f64);
            failed_since_sample = 0;
        }
        let body = body_start.elapsed();
        match opts.pace {
            Pace::Realtime => {
                let overrun = Instant::now() > pacer.deadline();
                timer.record(compute, lateness, overrun);
                loop_timer.record(body, lateness, overrun);
                pacer.wait();
            }
            Pace::Fast => {
                timer.record_compute(compute);
                loop_timer.record_compute(body);
            }
        }
        if failed_run >= opts.max_consecutive_failures.max(1) {
            stop_reason = StopReason::FailedSteps;
            break;
        }
    }
    if steps_taken < n_steps {
        // the last state reached, for the report and a last sample
        model.observe(t0 + steps_taken as f64 * h, x, &mut out);
        if sample_every.is_some_and(|e| !steps_taken.is_multiple_of(e)) {
            samples.extend_from_slice(&out);
            samples.push(failed_since_sample as f64);
        }
    }
    let wall = start.elapsed().as_secs_f64();
    for row in samples.chunks_exact(width) {
        sink.record(row)?;
    }
    sink.end()?;
    let get = |c: Option<usize>| c.map(|i| out[i]).unwrap_or(f64::NAN);
    Ok(RtReport {
        mode,
        pace: opts.pace,
        step_ms: h * 1e3,
        states: model.len(),
        simulated_s: steps_taken as f64 * h,
        wall_s: wall,
        steps: steps_taken,
        failed_steps: failed,
        failed_run_max,
        stop_reason,
        stopped_by_signal: stop_reason == StopReason::Signal,
        signal,
        timing: timer.summary(),
        loop_timing: loop_timer.summary(),
        jacobians: stepper.stats().jacobians,
        link: link.map(|l| l.report()),
        motor_body_max_c: get(c_motor),
        inverter_body_max_c: get(c_inv),
        pump_power_w: get(c_pump),
    })
}
