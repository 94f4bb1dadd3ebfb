//! The efficiency maps generated from the loss models give back the loss models' heat: the
//! maps are the models sampled on a grid and interpolated bilinearly, so between the nodes
//! the heat P (1/η − 1) departs from the loss P_loss(τ, ω) the node values came from. The
//! default grid is dense enough that this departure does not show in the results (docs/edrive.md,
//! "Map resolution").

use evtms_core::powertrain::edrive::EDrive;
use evtms_core::powertrain::envelope::TorqueEnvelope;
use evtms_core::powertrain::{InverterLossModel, MapGrid, MotorLossModel, generate_maps};

/// Largest relative difference between the maps' heat and the loss models' over operating
/// points at the centres of the grid's cells (where bilinear interpolation errs most),
/// motoring, within the envelope, above `p_min` of mechanical power: (motor, inverter).
fn worst_heat_error(grid: &MapGrid, p_min: f64) -> (f64, f64) {
    let env = TorqueEnvelope::default();
    let (ml, il) = (MotorLossModel::default(), InverterLossModel::default());
    let (motor, inverter) = generate_maps(&env, &ml, &il, grid).unwrap();
    let drive = EDrive { envelope: env.clone(), motor, inverter };
    let (wmax, tmax) = (env.max_speed(), env.peak_torque_nm.max(env.regen_torque_nm));
    let (w0, t0) = (grid.min_speed_fraction * wmax, grid.min_torque_fraction * tmax);
    let (dw, dt) = ((wmax - w0) / (grid.n_speed - 1) as f64, (tmax - t0) / (grid.n_torque - 1) as f64);
    let (mut em, mut ei) = (0.0f64, 0.0f64);
    for i in 0..grid.n_speed - 1 {
        for j in 0..grid.n_torque - 1 {
            let (w, t) = (w0 + (i as f64 + 0.5) * dw, t0 + (j as f64 + 0.5) * dt);
            if t > env.max_motoring(w) || t * w < p_min {
                continue;
            }
            let p = drive.power(t, w);
            let l_em = ml.loss(&env, t, w);
            let l_inv = il.loss(ml.phase_current(&env, &il, t, w));
            em = em.max((p.motor_heat - l_em).abs() / l_em);
            ei = ei.max((p.inverter_heat - l_inv).abs() / l_inv);
        }
    }
    (em, ei)
}

/// The grid with the cells of `g` halved.
fn doubled(g: &MapGrid) -> MapGrid {
    MapGrid { n_speed: 2 * g.n_speed - 1, n_torque: 2 * g.n_torque - 1, ..*g }
}

#[test]
fn the_maps_give_back_the_loss_models_heat_and_converge_at_second_order() {
    let g = MapGrid::default();
    // above 2 kW of mechanical power: where the drive delivers its heat on the cycles
    let (em, ei) = worst_heat_error(&g, 2000.0);
    assert!(em < 0.02 && ei < 0.02, "default grid: heat off the loss models by {em:.4} (motor), {ei:.4} (inverter)");
    // bilinear interpolation errs by O(h²): a quarter per halving once the cells resolve the
    // curvature; the default grid is there (the coarse 61 × 51 was not: 2.9× per halving)
    let (fm, fi) = worst_heat_error(&doubled(&g), 2000.0);
    assert!(em / fm > 3.0 && ei / fi > 3.0, "halving the cells: {em:.4} → {fm:.4}, {ei:.4} → {fi:.4}");
    // and at half a kilowatt still within a few per cent
    let (lm, li) = worst_heat_error(&g, 500.0);
    assert!(lm < 0.05 && li < 0.05, "above 500 W: {lm:.4}, {li:.4}");
}
