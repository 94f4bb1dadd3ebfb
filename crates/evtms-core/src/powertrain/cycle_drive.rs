//! A [`DriveModel`] following a [`DriveCycle`]: the model the `evtms drive` command runs.
//!
//! Breakpoints are the cycle's samples (runs of equal acceleration merged), so each step sees
//! one linear piece of the speed trace.

use super::drive_model::{DriveCommand, DriveModel, idx};
use super::vehicle::{N_WHEELS, WHEEL_NAMES};
use crate::cycle::DriveCycle;
use crate::system::{Observed, OdeSystem, OutputSpec, Pattern, Scheduled, StateInfo};
use crate::units::{ms_to_kmh, rads_to_rpm};

/// A drive model and the cycle it follows.
#[derive(Debug, Clone)]
pub struct CycleDrive {
    /// the vehicle and its e-drives
    pub model: DriveModel,
    /// the speed trace
    pub cycle: DriveCycle,
}

impl CycleDrive {
    /// Couples a drive with a cycle.
    pub fn new(model: DriveModel, cycle: DriveCycle) -> Self {
        Self { model, cycle }
    }
    /// Initial state: at the cycle's first speed.
    pub fn initial_state(&self) -> Vec<f64> {
        self.model.initial_state(self.cycle.speed()[0]).to_vec()
    }
}

impl OdeSystem for CycleDrive {
    fn len(&self) -> usize {
        idx::LEN
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.model.rhs_into(t, x, dx)
    }
    fn pattern(&self) -> Pattern {
        self.model.sub_pattern()
    }
    fn states(&self) -> Vec<StateInfo> {
        self.model.sub_states()
    }
}

impl Scheduled for CycleDrive {
    fn enter_interval(&mut self, t: f64) -> f64 {
        let k = self.cycle.segment_index(t);
        let mut seg = self.cycle.segment(k);
        if t >= self.cycle.t_end() {
            // past the end: hold the last speed
            seg.t0 = t;
            seg.v0 = *self.cycle.speed().last().expect("cycle has samples");
            seg.accel = 0.0;
            seg.grade_rate = 0.0;
            self.model.command = DriveCommand::Speed(seg);
            return f64::INFINITY;
        }
        let end = self.cycle.smooth_run_end(k);
        self.model.command = DriveCommand::Speed(seg);
        self.cycle.time()[end]
    }
}

/// Output columns of a drive run, in order.
pub fn drive_outputs() -> Vec<OutputSpec> {
    let mut v: Vec<OutputSpec> = [
        ("time_s", "s"),
        ("speed_ref_kmh", "km/h"),
        ("speed_kmh", "km/h"),
        ("speed_error_kmh", "km/h"),
        ("accel_m_per_s2", "m/s2"),
        ("wheel_power_kw", "kW"),
        ("battery_power_kw", "kW"),
        ("brake_force_n", "N"),
    ]
    .iter()
    .map(|&(n, u)| OutputSpec::new(n, u))
    .collect();
    for (pattern, unit) in
        [("torque_{}_nm", "N.m"), ("motor_speed_{}_rpm", "rpm"), ("motor_{}_heat_w", "W"), ("inverter_{}_heat_w", "W")]
    {
        v.extend(WHEEL_NAMES.iter().map(|w| OutputSpec::new(pattern.replace("{}", w), unit)));
    }
    v.push(OutputSpec::new("torque_limited", "1"));
    v
}

/// Number of drive output columns.
pub const DRIVE_OUTPUTS: usize = 8 + 4 * N_WHEELS + 1;

/// Fills the drive outputs (see [`drive_outputs`]) for state `x` at `t`.
pub fn observe_drive(model: &DriveModel, t: f64, x: &[f64], out: &mut [f64]) {
    let e = model.eval(t, x);
    let head = [
        t,
        ms_to_kmh(e.v_ref),
        ms_to_kmh(e.v),
        ms_to_kmh(e.v_ref - e.v),
        e.accel,
        e.wheel_power * 1e-3,
        e.battery_power * 1e-3,
        e.split.brake_force,
    ];
    out[..head.len()].copy_from_slice(&head);
    let k = head.len();
    for i in 0..N_WHEELS {
        out[k + i] = e.split.torque[i];
        out[k + N_WHEELS + i] = rads_to_rpm(e.omega);
        out[k + 2 * N_WHEELS + i] = e.wheel[i].motor_heat;
        out[k + 3 * N_WHEELS + i] = e.wheel[i].inverter_heat;
    }
    out[k + 4 * N_WHEELS] = if e.torque_limited { 1.0 } else { 0.0 };
}

impl Observed for CycleDrive {
    fn outputs(&self) -> Vec<OutputSpec> {
        drive_outputs()
    }
    fn observe(&self, t: f64, x: &[f64], out: &mut [f64]) {
        observe_drive(&self.model, t, x, out)
    }
}
