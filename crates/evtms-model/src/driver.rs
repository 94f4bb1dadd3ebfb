//! The one fixed-step driver: a coupled model, its state, a fixed-step integrator and the
//! current time, with the model's inputs set between steps through the input schema
//! (`evtms_core::schema`): every value is checked by the one policy (reject: the input keeps
//! its last valid value and the rejection is counted) and applied by [`FixedDriver::apply_inputs`].
//! The verification loop ([`run_fixed`]), the real-time loop, the SiL nodes and the FMU's
//! `doStep` all step through it. A step allocates nothing, takes no lock and does no I/O.

use evtms_core::powertrain::{DriveCommand, EDrive, N_WHEELS};
use evtms_core::schema::{InputKind, InputRejected, InputSpec};
use evtms_core::system::{Observed, OdeSystem, Scheduled};
use evtms_core::tms::coupled::CoupledModel;
use evtms_core::units::{c_to_k, kmh_to_ms};
use evtms_solve::rosenbrock::{RosStats, SolveError};
use evtms_solve::run::RunError;
use evtms_solve::{FixedOptions, FixedStepper, Sink};

/// Settings of the driver.
pub type DriverOptions = FixedOptions;

/// The outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// taken
    Ok,
    /// not taken (a singular matrix, after which a fresh Jacobian is under way, or a
    /// non-finite state): the state was held
    Failed,
}

/// An e-drive bench feeding measured torques and speeds: the heat follows from the e-drive's
/// efficiency maps.
#[derive(Debug, Clone)]
pub struct Bench {
    /// the e-drive maps
    pub edrive: EDrive,
    /// wheel radius, for the vehicle speed from the motor speeds \[m\]
    pub wheel_radius: f64,
}

/// The driver, of the coupled model by default; any scheduled, observed system steps with it
/// (the SiL drive node steps the drive model alone). Inputs apply to the coupled model.
#[derive(Debug, Clone)]
pub struct FixedDriver<M = CoupledModel> {
    /// the model
    pub model: M,
    /// its state
    pub x: Vec<f64>,
    stepper: FixedStepper,
    t: f64,
    breakpoint: f64,
    specs: Vec<InputSpec>,
    values: Vec<f64>,
    rejected: Vec<u64>,
    bench: Option<Bench>,
    safe: bool,
    failed: u64,
    failed_run: u64,
    out: Vec<f64>,
    out_at: f64,
}

impl<M: OdeSystem + Observed + Scheduled> FixedDriver<M> {
    /// A driver for `model` at state `x` and time `t0`, with the inputs `specs` (from the
    /// schema) at their start values; the Jacobian is evaluated and factorised here, outside
    /// any real-time loop.
    pub fn new(model: M, x: Vec<f64>, t0: f64, opts: DriverOptions, specs: Vec<InputSpec>) -> Result<Self, SolveError> {
        let mut model = model;
        let breakpoint = model.enter_interval(t0);
        let mut stepper = FixedStepper::new(&model, opts);
        stepper.prepare(&model, t0, &x)?;
        let n_out = model.output_names().len();
        let values = specs.iter().map(|s| s.start).collect();
        let rejected = vec![0; specs.len()];
        Ok(Self {
            model,
            x,
            stepper,
            t: t0,
            breakpoint,
            specs,
            values,
            rejected,
            bench: None,
            safe: false,
            failed: 0,
            failed_run: 0,
            out: vec![0.0; n_out],
            out_at: f64::NAN,
        })
    }

    /// The inputs, in order.
    pub fn inputs(&self) -> &[InputSpec] {
        &self.specs
    }

    /// The index of the input `name`.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.specs.iter().position(|s| s.name == name)
    }

    /// Sets input `i` to `v` (its file unit: W, km/h, °C, …) by the one policy: a value out
    /// of range or not finite is rejected, counted, and the input keeps its last valid value.
    #[inline]
    pub fn set_input(&mut self, i: usize, v: f64) -> Result<(), InputRejected> {
        match self.specs[i].check(v) {
            Ok(v) => {
                self.values[i] = v;
                Ok(())
            }
            Err(e) => {
                self.rejected[i] += 1;
                Err(e)
            }
        }
    }

    /// [`Self::set_input`] without the error value (no allocation, for real-time loops):
    /// whether `v` was taken.
    #[inline]
    pub fn try_set_input(&mut self, i: usize, v: f64) -> bool {
        if self.specs[i].accepts(v) {
            self.values[i] = v;
            true
        } else {
            self.rejected[i] += 1;
            false
        }
    }

    /// The current (last valid) value of input `i`.
    #[inline]
    pub fn input_value(&self, i: usize) -> f64 {
        self.values[i]
    }

    /// Rejected values per input, in input order.
    pub fn rejected(&self) -> &[u64] {
        &self.rejected
    }

    /// One step of the configured size.
    #[inline]
    pub fn do_step(&mut self) -> StepStatus {
        let h = self.stepper.step_size();
        self.step_by(h)
    }

    /// One step of size `h` (a communication step split into equal steps); a new `h`
    /// refactorises the iteration matrix once.
    #[inline]
    pub fn step_by(&mut self, h: f64) -> StepStatus {
        if self.t >= self.breakpoint - 1e-9 * h.max(self.breakpoint.abs() * 1e-12) {
            self.breakpoint = self.model.enter_interval(self.t);
        }
        let ok = self.stepper.step_by(&self.model, self.t, &mut self.x, h);
        self.t += h;
        if ok {
            self.failed_run = 0;
            StepStatus::Ok
        } else {
            self.failed += 1;
            self.failed_run += 1;
            StepStatus::Failed
        }
    }

    /// Sets the time without stepping (a driver that counts steps from a start time keeps
    /// the sum exact) \[s\].
    pub fn set_time(&mut self, t: f64) {
        self.t = t;
    }

    /// The outputs at the current time (computed once per instant). No allocation.
    pub fn outputs(&mut self) -> &[f64] {
        if self.out_at != self.t {
            self.model.observe(self.t, &self.x, &mut self.out);
            self.out_at = self.t;
        }
        &self.out
    }

    /// Marks the outputs stale (after a change of the state from outside).
    pub fn invalidate_outputs(&mut self) {
        self.out_at = f64::NAN;
    }

    /// The current time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Steps that could not be taken, and the current run of them.
    pub fn failed_steps(&self) -> (u64, u64) {
        (self.failed, self.failed_run)
    }

    /// Starts a Jacobian refresh now (after a jump of the inputs or of a pump override).
    pub fn refresh_jacobian_soon(&mut self) {
        self.stepper.refresh_jacobian_soon();
    }

    /// Integrator counters.
    pub fn stats(&self) -> RosStats {
        self.stepper.stats()
    }

    /// The integrator's step \[s\].
    pub fn step_size(&self) -> f64 {
        self.stepper.step_size()
    }
}

impl FixedDriver<CoupledModel> {
    /// Turns measured torques and speeds into heat through `bench`'s maps.
    pub fn with_bench(mut self, bench: Bench) -> Self {
        self.bench = Some(bench);
        self
    }

    /// Applies the input values to the model: TMS inputs, pump overrides, the drive's torque
    /// command, an e-drive bench's heat. A speed set point is the caller's (its reference
    /// ramp depends on the communication step). No allocation.
    pub fn apply_inputs(&mut self) {
        let m = &mut self.model;
        let mut u = m.tms.inputs;
        let (mut torque, mut speed_rpm, mut brake) = ([0.0; N_WHEELS], [0.0; N_WHEELS], 0.0);
        let (mut torques, mut speeds, mut vehicle_speed) = (false, false, None);
        for (s, &v) in self.specs.iter().zip(&self.values) {
            match s.kind {
                InputKind::Heat(slot) => u.heat[slot] = v,
                InputKind::Speed => vehicle_speed = Some(kmh_to_ms(v.max(0.0))),
                InputKind::Ambient => u.ambient = c_to_k(v),
                InputKind::Fan => u.fan = v,
                InputKind::PumpCmd(_) => {}
                InputKind::Torque(w) => {
                    torque[w] = v;
                    torques = true;
                }
                InputKind::MotorSpeed(w) => {
                    speed_rpm[w] = v;
                    speeds = true;
                }
                InputKind::BrakeForce => brake = -v.abs(),
                InputKind::SpeedSetpoint => {}
            }
        }
        match (&self.bench, speeds) {
            (Some(b), true) => {
                use evtms_core::component::HeatSource;
                let mut v_sum = 0.0;
                for w in 0..N_WHEELS {
                    let omega = speed_rpm[w] * std::f64::consts::PI / 30.0;
                    let p = b.edrive.power(torque[w], omega);
                    if let Some(s) = m.tms.heat_slot(HeatSource::DriveMotor(w)) {
                        u.heat[s] = p.motor_heat;
                    }
                    if let Some(s) = m.tms.heat_slot(HeatSource::DriveInverter(w)) {
                        u.heat[s] = p.inverter_heat;
                    }
                    v_sum += omega * b.wheel_radius;
                }
                u.vehicle_speed = vehicle_speed.unwrap_or(v_sum / N_WHEELS as f64);
            }
            _ => {
                if let Some(v) = vehicle_speed {
                    u.vehicle_speed = v;
                }
                if torques && let Some(d) = m.drive.as_mut() {
                    d.command = DriveCommand::Torques { torque, brake_force: brake };
                }
            }
        }
        m.set_inputs(u);
        self.apply_pumps();
    }

    /// The pumps' command overrides: in the safe state every pump at its full command, else
    /// a pump command input's value (negative: flow control), else flow control.
    fn apply_pumps(&mut self) {
        let mut switched = false;
        for (p, pump) in self.model.tms.net.pumps.iter_mut().enumerate() {
            let was = pump.cmd_override.is_some();
            pump.cmd_override = if self.safe {
                Some(pump.model.max_cmd)
            } else {
                self.specs
                    .iter()
                    .zip(&self.values)
                    .find(|(s, _)| s.kind == InputKind::PumpCmd(p))
                    .and_then(|(_, &v)| (v >= 0.0).then_some(v))
            };
            switched |= was != pump.cmd_override.is_some();
        }
        // a pump handed to or taken from its flow controller changes the Jacobian's structure
        if switched {
            self.stepper.refresh_jacobian_soon();
        }
    }

    /// Enters (`true`) or leaves the safe state of a model whose inputs stopped coming: every
    /// pump at its full command, whatever the inputs say; a change refreshes the Jacobian.
    pub fn set_safe(&mut self, safe: bool) {
        if safe != self.safe {
            self.safe = safe;
            self.apply_pumps();
        }
    }

    /// Whether the model is in its safe state.
    pub fn is_safe(&self) -> bool {
        self.safe
    }
}

/// Counters of a fixed-step run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FixedReport {
    /// steps taken
    pub steps: usize,
    /// steps that could not be taken
    pub failed: usize,
    /// samples sent to the sink
    pub samples: usize,
    /// integrator counters
    pub stats: RosStats,
}

/// Steps `d` from its time to `t_end` with its fixed step (the last one shortened to land on
/// `t_end`), sampling every `sample_dt` at the step ends nearest the sample times (`None`: no
/// samples): the verification of the fixed-step driver against the adaptive run.
pub fn run_fixed<M: OdeSystem + Observed + Scheduled>(
    d: &mut FixedDriver<M>,
    t_end: f64,
    sample_dt: Option<f64>,
    sink: &mut dyn Sink,
) -> Result<FixedReport, RunError> {
    let names = d.model.output_names();
    sink.begin(&names)?;
    let t0 = d.time();
    let h = d.step_size();
    let mut report = FixedReport::default();
    let mut next = t0;
    let mut k: u64 = 0;
    let mut record = |d: &mut FixedDriver<M>, next: &mut f64, report: &mut FixedReport| -> std::io::Result<()> {
        if let Some(dt) = sample_dt
            && d.time() >= *next - 0.5 * h
        {
            sink.record(d.outputs())?;
            report.samples += 1;
            *next = t0 + report.samples as f64 * dt;
        }
        Ok(())
    };
    record(d, &mut next, &mut report)?;
    while d.time() < t_end - 1e-9 * h {
        let h_now = h.min(t_end - d.time());
        let status = d.step_by(if h_now < h * (1.0 - 1e-9) { h_now } else { h });
        if status == StepStatus::Failed {
            report.failed += 1;
        }
        k += 1;
        // the time as a count of steps, so that it does not drift
        d.set_time(if h_now < h { t_end } else { t0 + k as f64 * h });
        report.steps += 1;
        record(d, &mut next, &mut report)?;
    }
    sink.end()?;
    report.stats = d.stats();
    Ok(report)
}
