//! Fixed-step integration for real time (XiL) and co-simulation (FMU `doStep`): the same
//! linearly implicit Rosenbrock–W stages as the offline integrator, with a constant step, the
//! Jacobian refreshed one colour per step on a schedule, and a bounded cost per step: no
//! allocation, no locks, no I/O, no iteration whose count depends on the state.
//!
//! [`run_fixed`] drives a [`Scheduled`] model over an interval with fixed steps and sends
//! samples to a [`Sink`], for verification against the adaptive [`crate::run_offline`].

use crate::rosenbrock::{Method, RosOptions, RosStats, Rosenbrock, SolveError};
use crate::sink::Sink;
use evtms_core::system::{Observed, OdeSystem, Scheduled};

/// Settings of the fixed-step integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedOptions {
    /// the method (ROS2 by default: two stages, L-stable, order 2)
    pub method: Method,
    /// step \[s\]
    pub step: f64,
    /// steps from the start of one Jacobian refresh to the start of the next
    pub jacobian_period: usize,
    /// use the model's ∂f/∂t (inputs that vary within a step, as a cycle's speed reference)
    pub with_ft: bool,
}

impl Default for FixedOptions {
    fn default() -> Self {
        Self { method: Method::Ros2, step: 1e-3, jacobian_period: 500, with_ft: true }
    }
}

/// A fixed-step integrator with its work space (allocated once, in [`FixedStepper::new`]).
#[derive(Debug, Clone)]
pub struct FixedStepper {
    ros: Rosenbrock,
    opts: FixedOptions,
    since_refresh: usize,
}

impl FixedStepper {
    /// Sets up the integrator for `sys` (pattern analysis, colouring, buffers).
    pub fn new<S: OdeSystem + ?Sized>(sys: &S, opts: FixedOptions) -> Self {
        let ros = Rosenbrock::new(sys, RosOptions { method: opts.method, h_init: opts.step, ..RosOptions::default() });
        Self { ros, opts, since_refresh: 0 }
    }

    /// Evaluates the Jacobian at (t, x) and factorises the iteration matrix (before the
    /// first step; outside the real-time loop).
    pub fn prepare<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, x: &[f64]) -> Result<(), SolveError> {
        self.since_refresh = 0;
        self.ros.prepare(sys, t, x, self.opts.step)
    }

    /// One step from (t, x); `false` if it could not be taken (`x` unchanged: a singular
    /// matrix, after which a fresh Jacobian is under way, or a non-finite state).
    #[inline]
    pub fn step<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, x: &mut [f64]) -> bool {
        self.step_by(sys, t, x, self.opts.step)
    }

    /// One step of size `h` (co-simulation: a communication step split into equal steps);
    /// a new `h` refactorises the iteration matrix once.
    #[inline]
    pub fn step_by<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, x: &mut [f64], h: f64) -> bool {
        self.since_refresh += 1;
        if self.since_refresh >= self.opts.jacobian_period {
            self.since_refresh = 0;
            self.ros.begin_jacobian_refresh();
        }
        self.ros.step_realtime(sys, t, x, h, self.opts.with_ft)
    }

    /// Starts a Jacobian refresh now (after a jump of the inputs or of a pump override).
    pub fn refresh_jacobian_soon(&mut self) {
        self.since_refresh = 0;
        self.ros.begin_jacobian_refresh();
    }

    /// The step \[s\].
    pub fn step_size(&self) -> f64 {
        self.opts.step
    }

    /// The settings.
    pub fn options(&self) -> &FixedOptions {
        &self.opts
    }

    /// Counters.
    pub fn stats(&self) -> RosStats {
        self.ros.stats
    }

    /// Right-hand sides per Jacobian (one per step while a refresh is under way).
    pub fn jacobian_colors(&self) -> usize {
        self.ros.jacobian_colors()
    }
}

/// Counters of a fixed-step run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FixedReport {
    /// steps taken
    pub steps: usize,
    /// steps that could not be taken (singular matrix or non-finite state)
    pub failed: usize,
    /// samples sent to the sink
    pub samples: usize,
    /// integrator counters
    pub stats: RosStats,
}

/// Integrates `model` from `t0` to `t_end` with fixed steps (the last one shortened to land
/// on `t_end`), entering the model's input intervals at their breakpoints and sampling every
/// `sample_dt` (at the step ends nearest to the sample times; `None`: no samples).
pub fn run_fixed<M: Scheduled + Observed>(
    model: &mut M,
    x: &mut [f64],
    t0: f64,
    t_end: f64,
    opts: FixedOptions,
    sample_dt: Option<f64>,
    sink: &mut dyn Sink,
) -> Result<FixedReport, crate::run::RunError> {
    let mut stepper = FixedStepper::new(model, opts);
    let names = model.output_names();
    let mut out = vec![0.0; names.len()];
    sink.begin(&names)?;
    let mut report = FixedReport::default();
    let mut breakpoint = model.enter_interval(t0);
    stepper.prepare(model, t0, x).map_err(crate::run::RunError::from)?;
    let h = opts.step;
    let mut k: u64 = 0;
    let mut t = t0;
    let mut next_sample = t0;
    let mut record = |t: f64, x: &[f64], m: &M, next: &mut f64, report: &mut FixedReport| -> std::io::Result<()> {
        if let Some(dt) = sample_dt
            && t >= *next - 0.5 * h
        {
            m.observe(t, x, &mut out);
            sink.record(&out)?;
            report.samples += 1;
            *next = t0 + report.samples as f64 * dt;
        }
        Ok(())
    };
    record(t, x, model, &mut next_sample, &mut report)?;
    while t < t_end - 1e-9 * h {
        if t >= breakpoint - 1e-9 * h.max(breakpoint.abs() * 1e-12) {
            breakpoint = model.enter_interval(t);
        }
        let h_now = h.min(t_end - t);
        let ok = if h_now < h * (1.0 - 1e-9) {
            // the last, shorter step: a stepper of its own size (setup cost once per run)
            let mut last = FixedStepper::new(model, FixedOptions { step: h_now, ..opts });
            last.prepare(model, t, x).map_err(crate::run::RunError::from)?;
            last.step(model, t, x)
        } else {
            stepper.step(model, t, x)
        };
        if !ok {
            report.failed += 1;
        }
        k += 1;
        t = if h_now < h { t_end } else { t0 + k as f64 * h };
        report.steps += 1;
        record(t, x, model, &mut next_sample, &mut report)?;
    }
    sink.end()?;
    report.stats = stepper.stats();
    Ok(report)
}
