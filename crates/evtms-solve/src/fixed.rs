//! Fixed-step integration for real time (XiL) and co-simulation (FMU `doStep`): the same
//! linearly implicit Rosenbrock–W stages as the offline integrator, with a constant step, the
//! Jacobian refreshed one colour per step on a schedule, and a bounded cost per step: no
//! allocation, no locks, no I/O, no iteration whose count depends on the state.
//!
//! The loop around it is the one fixed-step driver of `evtms-model` (`FixedDriver`, and its
//! `run_fixed` that verifies it against the adaptive [`crate::run_offline`]).

use crate::rosenbrock::{Method, RosOptions, RosStats, Rosenbrock, SolveError};
use evtms_core::system::OdeSystem;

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
