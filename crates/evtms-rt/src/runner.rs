//! The real-time loop: one fixed step of the coupled model per period, with the signal
//! exchange of an optional [`Link`] between steps.
//!
//! The model steps through the one fixed-step driver (`evtms_model::FixedDriver`): the link's
//! values are set as the driver's inputs (the schema's one policy: a value out of range is
//! rejected and counted) and applied by the driver, which also holds the safe state.
//!
//! Per step: take up the datagrams that arrived, apply the inputs (or the safe state when
//! the peer is silent), step the model (the bounded-cost part: no allocation, no lock, no
//! I/O), compute the outputs, send them, record the timing, wait for the next period.

use crate::link::{Link, LinkReport};
use crate::pace::{Pace, Pacer, StepTimer, TimingSummary};
use crate::signals::{InputMode, SignalMap};
use evtms_core::schema::Output;
use evtms_core::system::Observed;
use evtms_core::tms::coupled::{CoupledModel, Source};
use evtms_model::{Bench, FixedDriver, StepStatus};
use evtms_solve::{FixedOptions, Sink, SolveError};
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
    /// input values the driver rejected (out of range, by the input schema's policy; values
    /// the link refused on arrival are in its own counters)
    pub rejected_inputs: u64,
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

/// The driver of a real-time run: `model` from state `x` at `t0` with the step and Jacobian
/// period of `opts`, taking the inputs `map` maps (none without a link); `bench` turns
/// measured torques and speeds into heat through its e-drive maps.
pub fn rt_driver(
    model: CoupledModel,
    x: Vec<f64>,
    t0: f64,
    opts: &RtOptions,
    map: Option<&SignalMap>,
    bench: Option<Bench>,
) -> Result<FixedDriver, SolveError> {
    let cycle_driven = matches!(model.source, Source::Cycle(_));
    let fixed = FixedOptions {
        step: opts.step,
        jacobian_period: opts.jacobian_period,
        with_ft: cycle_driven,
        ..Default::default()
    };
    let specs = map.map(|m| m.driver_inputs().0).unwrap_or_default();
    let d = FixedDriver::new(model, x, t0, fixed, specs)?;
    Ok(match bench {
        Some(b) => d.with_bench(b),
        None => d,
    })
}

/// Runs the driver `d` (from [`rt_driver`], with the inputs of `link`'s map) in real time (or
/// unpaced) from its time, exchanging signals over `link`. Output rows go to `sink` every
/// `opts.sample_dt`.
pub fn run_rt(
    d: &mut FixedDriver,
    mut link: Option<&mut Link>,
    opts: &RtOptions,
    sink: &mut dyn Sink,
) -> Result<RtReport, evtms_solve::run::RunError> {
    let mode = link.as_ref().map(|l| l.map.mode).unwrap_or(InputMode::Cycle);
    // the driver input each incoming value sets
    let index: Vec<Option<usize>> = link.as_ref().map(|l| l.map.driver_inputs().1).unwrap_or_default();
    debug_assert_eq!(index.iter().flatten().count(), d.inputs().len(), "the driver takes the link's inputs");
    let outputs = d.model.outputs();
    let col = |n: &str| Output::find(&outputs, n);
    let (c_motor, c_inv, c_pump) = (col("motor_body_max_c"), col("inverter_body_max_c"), col("pump_power_w"));
    let mut columns: Vec<String> = outputs.iter().map(|o| o.name.clone()).collect();
    columns.push(FAILED_STEPS_COLUMN.to_string());
    let width = columns.len();
    sink.begin(&columns)?;
    let t0 = d.time();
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
                    let safe = d.is_safe();
                    l.send(t, d.outputs(), safe);
                    // a peer that stays away past the timeout: the silence check below puts
                    // the model in its safe state and the run goes on
                    l.wait_for(t - lookahead, opts.retransmit, Duration::from_secs_f64(l.map.link.timeout));
                }
            } else {
                l.poll();
            }
            l.take_up(t);
            let silent = l.silent(Instant::now());
            if silent != d.is_safe() {
                l.note_safe(0.0, silent);
                d.set_safe(silent);
            }
            if d.is_safe() {
                l.note_safe(h, false);
            } else if l.has_values() {
                for (i, j) in index.iter().enumerate() {
                    let v = l.value(i, t);
                    // NaN: nothing valid received yet for this input (the link counted it)
                    if let Some(j) = *j
                        && !v.is_nan()
                    {
                        d.try_set_input(j, v);
                    }
                }
                d.apply_inputs();
            }
        }
        let compute_start = Instant::now();
        match d.step_by(h) {
            StepStatus::Ok => failed_run = 0,
            StepStatus::Failed => {
                failed += 1;
                failed_run += 1;
                failed_since_sample += 1;
                failed_run_max = failed_run_max.max(failed_run);
            }
        }
        // the time as a count of steps, so that it does not drift
        d.set_time(t0 + (k + 1) as f64 * h);
        steps_taken = k + 1;
        let send_now = link.is_some() && opts.lockstep.is_none() && (k + 1) % send_every == 0;
        let sample_now = sample_every.is_some_and(|e| (k + 1) % e == 0);
        if send_now || sample_now || k + 1 == n_steps {
            d.outputs();
        }
        let compute = compute_start.elapsed();
        if let Some(l) = link.as_deref_mut()
            && send_now
        {
            let safe = d.is_safe();
            l.send(d.time(), d.outputs(), safe);
        }
        if sample_now && samples.len() + width <= samples.capacity() {
            samples.extend_from_slice(d.outputs());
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
    if steps_taken < n_steps && sample_every.is_some_and(|e| !steps_taken.is_multiple_of(e)) {
        // the last state reached, for a last sample
        samples.extend_from_slice(d.outputs());
        samples.push(failed_since_sample as f64);
    }
    let wall = start.elapsed().as_secs_f64();
    for row in samples.chunks_exact(width) {
        sink.record(row)?;
    }
    sink.end()?;
    let out = d.outputs();
    let get = |c: Option<Output>| c.map(|o| o.of(out)).unwrap_or(f64::NAN);
    let (motor_body_max_c, inverter_body_max_c, pump_power_w) = (get(c_motor), get(c_inv), get(c_pump));
    Ok(RtReport {
        mode,
        pace: opts.pace,
        step_ms: h * 1e3,
        states: d.x.len(),
        simulated_s: steps_taken as f64 * h,
        wall_s: wall,
        steps: steps_taken,
        failed_steps: failed,
        rejected_inputs: d.rejected().iter().sum(),
        failed_run_max,
        stop_reason,
        stopped_by_signal: stop_reason == StopReason::Signal,
        signal,
        timing: timer.summary(),
        loop_timing: loop_timer.summary(),
        jacobians: d.stats().jacobians,
        link: link.map(|l| l.report()),
        motor_body_max_c,
        inverter_body_max_c,
        pump_power_w,
    })
}
