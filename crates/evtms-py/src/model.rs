//! `evtms.Model`: the one fixed-step driver (`evtms_model::FixedDriver`) stepped from Python,
//! built as the FMU builds its instance: part `tms` (heat powers, speed, ambient, fan and
//! pump commands in) or part `full` (motor torques and brake force in), from the same
//! scenario and input schema. Every value set goes through the driver's one policy.

use crate::columns::{ColumnSink, column_of};
use crate::conditions::Conditions;
use crate::errors;
use crate::interrupt;
use evtms_core::system::{Observed, OutputSpec};
use evtms_core::tms::coupled::Source;
use evtms_core::units::kmh_to_ms;
use evtms_model::{FixedDriver, Scenario, StepStatus};
use evtms_solve::FixedOptions;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::collections::HashMap;

/// Steps between two looks for Ctrl-C (10 simulated seconds at 1 ms).
const CHUNK: u64 = 10_000;

/// One input as Python sees it: name, unit, smallest and largest valid value, start value,
/// description.
type InputRow = (String, String, f64, f64, f64, String);

/// A model stepped with fixed steps.
#[pyclass(module = "evtms._native")]
pub struct Model {
    driver: FixedDriver,
    /// the step \[s\]
    h: f64,
    /// time at the start \[s\]
    t0: f64,
    /// steps taken: the time is `t0 + steps · h`, exact
    steps: u64,
    outputs: Vec<OutputSpec>,
}

impl Model {
    /// One step; the time counted in steps so that it does not drift.
    #[inline]
    fn step_once(&mut self) -> PyResult<()> {
        let t = self.t0 + self.steps as f64 * self.h;
        self.driver.set_time(t);
        let status = self.driver.step_by(self.h);
        self.steps += 1;
        self.driver.set_time(self.t0 + self.steps as f64 * self.h);
        match status {
            StepStatus::Ok => Ok(()),
            StepStatus::Failed => Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "the step at t = {t} s failed (a singular matrix or a non-finite state); the state is held"
            ))),
        }
    }

    /// `n` steps with the inputs as set, the GIL released, looking for Ctrl-C every
    /// [`CHUNK`] steps.
    fn advance(&mut self, n: u64) -> PyResult<()> {
        self.driver.apply_inputs();
        self.driver.invalidate_outputs();
        for k in 0..n {
            if k > 0 && k.is_multiple_of(CHUNK) {
                interrupt::check()?;
            }
            self.step_once()?;
        }
        Ok(())
    }

    /// The index of input `name`, or an error naming the known ones.
    fn index(&self, name: &str) -> PyResult<usize> {
        self.driver.input_index(name).ok_or_else(|| {
            let known: Vec<&str> = self.driver.inputs().iter().map(|s| s.name.as_str()).collect();
            errors::value(format!("unknown input {name} (inputs: {})", known.join(", ")))
        })
    }
}

#[pymethods]
impl Model {
    /// A model of `layout`, part `tms` or `full`, stepping `step_ms` milliseconds.
    #[new]
    #[pyo3(signature = (layout, part, step_ms, conditions, start_speed_kmh=0.0))]
    fn new(layout: String, part: &str, step_ms: f64, conditions: Conditions, start_speed_kmh: f64) -> PyResult<Self> {
        if !(step_ms.is_finite() && step_ms > 0.0 && step_ms <= 1000.0) {
            return Err(errors::value(format!("step_ms {}: must lie in (0, 1000] ms", evtms_io::error::num(step_ms))));
        }
        if !(start_speed_kmh.is_finite() && (0.0..=400.0).contains(&start_speed_kmh)) {
            return Err(errors::value(format!(
                "start_speed_kmh {}: must lie in 0…400 km/h",
                evtms_io::error::num(start_speed_kmh)
            )));
        }
        let cond = conditions.to_run()?;
        let layout = crate::builtins::layout(&layout, conditions.components.as_deref()).map_err(errors::input)?;
        let (source, vehicle) = match part {
            "tms" => (Source::Held, None),
            "full" => (
                Source::DriveHeld,
                Some(crate::builtins::vehicle(conditions.vehicle.as_deref()).map_err(errors::input)?),
            ),
            other => return Err(errors::value(format!("part {other}: must be tms or full"))),
        };
        let s = Scenario::new(layout, vehicle, source, "python", cond)
            .map_err(errors::scenario)?
            .with_start_speed(kmh_to_ms(start_speed_kmh));
        let (model, x) = s.build();
        let specs = s.inputs(&model.tms);
        let outputs = model.outputs();
        let h = step_ms * 1e-3;
        // as the FMU: inputs held over a step, no explicit time dependence
        let opts = FixedOptions { step: h, with_ft: false, ..FixedOptions::default() };
        let mut driver = FixedDriver::new(model, x, 0.0, opts, specs).map_err(|e| errors::runtime(&e))?;
        if let Some(i) = driver.input_index("fan_cmd") {
            driver.set_input(i, cond.fan).map_err(|e| errors::value(e.to_string()))?;
        }
        Ok(Self { driver, h, t0: 0.0, steps: 0, outputs })
    }

    /// The inputs: name, unit, smallest and largest valid value, start value, description.
    #[getter]
    fn inputs(&self) -> Vec<InputRow> {
        self.driver
            .inputs()
            .iter()
            .map(|s| (s.name.clone(), s.unit.to_string(), s.lo, s.hi, s.start, s.description.clone()))
            .collect()
    }

    /// The current (last valid) value of every input.
    fn input_values(&self) -> Vec<(String, f64)> {
        (0..self.driver.inputs().len())
            .map(|i| (self.driver.inputs()[i].name.clone(), self.driver.input_value(i)))
            .collect()
    }

    /// The output names, each with its unit in the name.
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.outputs.iter().map(|o| o.name.clone()).collect()
    }

    /// The output units, in output order.
    #[getter]
    fn output_units(&self) -> Vec<String> {
        self.outputs.iter().map(|o| o.unit.to_string()).collect()
    }

    /// The current time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.driver.time()
    }

    /// The step [s].
    #[getter]
    fn step_s(&self) -> f64 {
        self.h
    }

    /// Sets inputs by name; every value is checked first (none is set if one is refused).
    fn set_inputs(&mut self, values: HashMap<String, f64>) -> PyResult<()> {
        let mut checked = Vec::with_capacity(values.len());
        for (name, v) in &values {
            let i = self.index(name)?;
            self.driver.inputs()[i].check(*v).map_err(|e| errors::value(e.to_string()))?;
            checked.push((i, *v));
        }
        for (i, v) in checked {
            self.driver.set_input(i, v).map_err(|e| errors::value(e.to_string()))?;
        }
        Ok(())
    }

    /// `n` steps with the inputs as set (the GIL released, Ctrl-C honoured).
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        py.detach(|| self.advance(n))
    }

    /// The outputs at the current time, in output order.
    fn outputs(&mut self) -> Vec<f64> {
        self.driver.outputs().to_vec()
    }

    /// Steps through a table of inputs: for each row, the row's inputs are set, then
    /// `steps_per_row` steps taken, then the outputs recorded (those of `outputs`, default
    /// all). The table is `[(input name, bytes of little-endian float64)]`, all of one
    /// length; every value is checked before the first step. Returns the recorded column
    /// names and columns (bytes).
    #[pyo3(signature = (table, steps_per_row=1, outputs=None))]
    fn run_steps(
        &mut self,
        py: Python<'_>,
        table: Vec<(String, Bound<'_, PyBytes>)>,
        steps_per_row: u64,
        outputs: Option<Vec<String>>,
    ) -> PyResult<(Vec<String>, Vec<Py<PyBytes>>)> {
        if steps_per_row == 0 {
            return Err(errors::value("steps_per_row 0: must be at least 1"));
        }
        let mut cols: Vec<(usize, Vec<f64>)> = Vec::with_capacity(table.len());
        let mut rows = None;
        for (name, b) in &table {
            let i = self.index(name)?;
            if cols.iter().any(|(j, _)| *j == i) {
                return Err(errors::value(format!("input {name} is given twice")));
            }
            let c = column_of(name, b.as_bytes())?;
            match rows {
                None => rows = Some(c.len()),
                Some(n) if n != c.len() => {
                    return Err(errors::value(format!("column {name}: {} rows, the others {n}", c.len())));
                }
                _ => {}
            }
            let spec = &self.driver.inputs()[i];
            for (r, &v) in c.iter().enumerate() {
                spec.check(v).map_err(|e| errors::value(format!("row {r}: {e}")))?;
            }
            cols.push((i, c));
        }
        let rows = rows.unwrap_or(0);
        let mut sink = ColumnSink::new(outputs).with_capacity(rows);
        sink.select(&self.output_names());
        let missing = sink.missing();
        if !missing.is_empty() {
            return Err(errors::value(format!("outputs: the model has no output {}", missing.join(", "))));
        }
        py.detach(|| -> PyResult<()> {
            let mut since_check = 0u64;
            for r in 0..rows {
                for (i, c) in &cols {
                    // every value was checked above
                    let _ = self.driver.try_set_input(*i, c[r]);
                }
                self.driver.apply_inputs();
                self.driver.invalidate_outputs();
                for _ in 0..steps_per_row {
                    self.step_once()?;
                }
                sink.push(self.driver.outputs());
                since_check += steps_per_row;
                if since_check >= CHUNK {
                    since_check = 0;
                    interrupt::check()?;
                }
            }
            Ok(())
        })?;
        sink.into_py(py)
    }
}
