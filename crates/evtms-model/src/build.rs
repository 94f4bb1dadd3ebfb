//! One place where a model is built: the layout with the run's conditions applied, the
//! coupled model with its input source, its initial state at the hydraulic operating point.

use crate::conditions::RunConditions;
use crate::steady::solve_steady;
use evtms_core::circuit::Layout;
use evtms_core::cycle::DriveCycle;
use evtms_core::tms::TmsModel;
use evtms_core::tms::coupled::{CoupledModel, Source};
use evtms_core::units::{c_to_k, lpm_to_m3s};
use evtms_io::vehicle::VehicleConfig;

/// The layout with the run's minimum flows and derating limits applied (to the elements of
/// the report groups `motor` and `inverter`).
pub fn layout_with(layout: &Layout, c: &RunConditions) -> Layout {
    let mut l = layout.clone();
    if let Some(t) = c.motor_max_inlet_c {
        l.set_group_max_inlet("motor", c_to_k(t));
    }
    if let Some(t) = c.inverter_max_inlet_c {
        l.set_group_max_inlet("inverter", c_to_k(t));
    }
    if let Some(q) = c.motor_min_flow_lpm {
        l.set_group_min_flow("motor", lpm_to_m3s(q));
    }
    if let Some(q) = c.inverter_min_flow_lpm {
        l.set_group_min_flow("inverter", lpm_to_m3s(q));
    }
    l
}

/// Builds the coupled model of `layout` with `vehicle` on `cycle`, and its initial state: every
/// temperature at the initial temperature, the coolant network at its operating point there.
pub fn build(
    layout: &Layout,
    vehicle: &VehicleConfig,
    cycle: &DriveCycle,
    c: &RunConditions,
) -> (CoupledModel, Vec<f64>) {
    build_with(layout, Some(vehicle), Source::Cycle(cycle.clone()), cycle.speed()[0], c)
}

/// Builds a coupled model with any input source: with a vehicle (`Source::Cycle`,
/// `Source::DriveHeld`: the drive starts at `v0` \[m/s\]) or without (`Source::Held`,
/// `Source::Table`: the TMS alone), and its initial state as in [`build`].
pub fn build_with(
    layout: &Layout,
    vehicle: Option<&VehicleConfig>,
    source: Source,
    v0: f64,
    c: &RunConditions,
) -> (CoupledModel, Vec<f64>) {
    let layout = layout_with(layout, c);
    let ambient = c_to_k(c.ambient_c);
    let t0 = c_to_k(c.initial_temp_c.unwrap_or(c.ambient_c));
    let tms = TmsModel::from_layout(&layout, ambient);
    let hyd = match solve_steady(&tms.net, vec![t0; tms.net.elements.len()]) {
        Ok((x, _)) => x,
        Err(_) => tms.net.initial_state(crate::steady::CMD0),
    };
    let xt = tms.initial_state(t0, &hyd);
    let drive = vehicle.map(|v| v.drive_model());
    let mut x = drive.as_ref().map(|d| d.initial_state(v0).to_vec()).unwrap_or_default();
    x.extend(xt);
    let mut m = CoupledModel::new(drive, tms, source, ambient);
    m.derating = c.derating;
    m.fan = c.fan;
    let mut u = evtms_core::tms::TmsInputs::idle(ambient);
    u.fan = c.fan;
    m.set_inputs(u);
    (m, x)
}

/// Names of the heat inputs of `layout`'s model (`ELEMENT_heat_w`), in input order: the heat
/// columns of a TMS input table.
pub fn heat_input_names(layout: &Layout) -> Vec<String> {
    TmsModel::from_layout(layout, c_to_k(45.0)).heat_input_names()
}
