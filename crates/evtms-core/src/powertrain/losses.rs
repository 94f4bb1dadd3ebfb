//! Physical loss models that generate efficiency maps.
//!
//! Motor (permanent-magnet synchronous): copper loss k_cu τ² (1 + f_d(ω)²), where f_d is the
//! ratio of field-weakening d-axis current to torque current above base speed; iron loss
//! P_fe,ref (ω/ω_ref)^a; bearing and seal friction T_f ω + b_v ω²; windage ∝ ω³.
//! Inverter (three-phase bridge): the peak phase current follows from the torque constant;
//! conduction and switching losses a I + r I², and a fixed gate-drive/control loss.
//! See `docs/edrive.md` for every number's source.

use super::efficiency::{EfficiencyMap, through};
use super::envelope::TorqueEnvelope;
use super::vehicle::{ParamError, non_negative, positive};
use crate::interp::{Grid2, TableError};
use serde::Deserialize;

/// Loss model of a permanent-magnet traction motor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorLossModel {
    /// copper-loss coefficient k_cu = 3 R_ph / k_t² \[W/(N·m)²\]
    pub copper_w_per_nm2: f64,
    /// iron loss at the reference speed \[W\]
    pub iron_loss_ref_w: f64,
    /// reference speed of the iron loss \[rpm\]
    pub iron_ref_speed_rpm: f64,
    /// speed exponent a of the iron loss (1 = pure hysteresis, 2 = pure eddy current) \[-\]
    pub iron_exponent: f64,
    /// bearing and seal friction torque \[N·m\]
    pub friction_torque_nm: f64,
    /// viscous drag coefficient (seals, grease) \[N·m·s/rad\]
    pub viscous_nm_per_rad_s: f64,
    /// windage loss at maximum speed \[W\]
    pub windage_at_max_speed_w: f64,
    /// ratio of d-axis (field-weakening) to q-axis current at maximum speed \[-\]
    pub field_weakening_ratio: f64,
}

impl Default for MotorLossModel {
    fn default() -> Self {
        crate::powertrain::defaults::motor_losses()
    }
}

/// Loss model of a traction inverter.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InverterLossModel {
    /// motor torque constant k_t (torque per peak phase current) \[N·m/A\]
    pub torque_constant_nm_per_a: f64,
    /// loss per ampere of peak phase current: device threshold voltages (conduction) and
    /// switching energies at the rated DC voltage and switching frequency \[W/A\]
    pub linear_w_per_a: f64,
    /// loss per squared ampere of peak phase current: device on-resistances \[W/A²\]
    pub quadratic_w_per_a2: f64,
    /// fixed loss: gate drivers, control board, DC-link capacitor \[W\]
    pub fixed_w: f64,
}

impl Default for InverterLossModel {
    fn default() -> Self {
        crate::powertrain::defaults::inverter_losses()
    }
}

impl MotorLossModel {
    /// Validates the coefficients.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("copper_w_per_nm2", self.copper_w_per_nm2)?;
        non_negative("iron_loss_ref_w", self.iron_loss_ref_w)?;
        positive("iron_ref_speed_rpm", self.iron_ref_speed_rpm)?;
        positive("iron_exponent", self.iron_exponent)?;
        non_negative("friction_torque_nm", self.friction_torque_nm)?;
        non_negative("viscous_nm_per_rad_s", self.viscous_nm_per_rad_s)?;
        non_negative("windage_at_max_speed_w", self.windage_at_max_speed_w)?;
        non_negative("field_weakening_ratio", self.field_weakening_ratio)?;
        Ok(())
    }

    /// Ratio f_d of field-weakening d-axis current to torque current at speed `w`: zero up
    /// to base speed, growing as (1 − ω_b/ω) to its maximum at top speed \[-\].
    pub fn fw_ratio(&self, env: &TorqueEnvelope, w: f64) -> f64 {
        let wb = env.base_speed();
        let wm = env.max_speed();
        if w <= wb || wm <= wb { 0.0 } else { self.field_weakening_ratio * (1.0 - wb / w) / (1.0 - wb / wm) }
    }

    /// Total motor loss at torque `tau` \[N·m\] and speed `omega` \[rad/s\] \[W\].
    pub fn loss(&self, env: &TorqueEnvelope, tau: f64, omega: f64) -> f64 {
        self.at_speed(env, omega).loss(self, tau)
    }

    /// Peak phase current at (τ, ω), including the field-weakening current \[A\].
    pub fn phase_current(&self, env: &TorqueEnvelope, inv: &InverterLossModel, tau: f64, omega: f64) -> f64 {
        self.at_speed(env, omega).phase_current(inv, tau)
    }

    /// The parts of the loss that depend on the speed `omega` \[rad/s\] alone (a map's row
    /// is sampled at one speed: its iron loss is computed once, not once per torque).
    pub fn at_speed(&self, env: &TorqueEnvelope, omega: f64) -> SpeedLosses {
        let w = omega.abs();
        let fd = self.fw_ratio(env, w);
        let w_ref = crate::units::rpm_to_rads(self.iron_ref_speed_rpm);
        let wm = env.max_speed();
        SpeedLosses {
            current_factor_sq: 1.0 + fd * fd,
            current_factor: (1.0 + fd * fd).sqrt(),
            iron: self.iron_loss_ref_w * (w / w_ref).powf(self.iron_exponent),
            mech: (self.friction_torque_nm + self.viscous_nm_per_rad_s * w) * w
                + self.windage_at_max_speed_w * (w / wm).powi(3),
        }
    }
}

/// A motor's losses at one speed ([`MotorLossModel::at_speed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLosses {
    /// 1 + f_d², the copper loss's field-weakening factor \[-\]
    pub current_factor_sq: f64,
    /// √(1 + f_d²), the phase current's \[-\]
    pub current_factor: f64,
    /// iron loss \[W\]
    pub iron: f64,
    /// bearings, seals and windage \[W\]
    pub mech: f64,
}

impl SpeedLosses {
    /// Total motor loss at torque `tau` \[N·m\] \[W\].
    #[inline]
    pub fn loss(&self, m: &MotorLossModel, tau: f64) -> f64 {
        let copper = m.copper_w_per_nm2 * tau * tau * self.current_factor_sq;
        copper + self.iron + self.mech
    }
    /// Peak phase current at torque `tau` \[N·m\] \[A\].
    #[inline]
    pub fn phase_current(&self, inv: &InverterLossModel, tau: f64) -> f64 {
        tau.abs() / inv.torque_constant_nm_per_a * self.current_factor
    }
}

impl InverterLossModel {
    /// Validates the coefficients.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("torque_constant_nm_per_a", self.torque_constant_nm_per_a)?;
        non_negative("linear_w_per_a", self.linear_w_per_a)?;
        non_negative("quadratic_w_per_a2", self.quadratic_w_per_a2)?;
        non_negative("fixed_w", self.fixed_w)?;
        Ok(())
    }
    /// Inverter loss at peak phase current `i` \[A\] \[W\].
    pub fn loss(&self, i: f64) -> f64 {
        self.fixed_w + self.linear_w_per_a * i + self.quadratic_w_per_a2 * i * i
    }
}

/// Grid on which loss models are sampled into maps. The default, 241 × 201 points (0.52 rad/s
/// and 5.4 N·m apart for the built-in motor), is where the maps stop mattering: between the
/// nodes the bilinear efficiency departs from the loss model most at low torque, where
/// η = τω / (τω + P_loss) rises steeply, and on 61 × 51 points that made the drive heat over
/// WLTC 1.35 % too large and the warmest inverter 0.1–0.28 K too warm. The default is within
/// 0.004 K (motor), 0.010 K (inverter) and 0.07 % (drive heat) of a 601 × 501 grid, and
/// halving its cells moves the drive heat over WLTC by 0.063 % (`docs/edrive.md`, "Map
/// resolution").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapGrid {
    /// number of speed points
    pub n_speed: usize,
    /// number of torque points
    pub n_torque: usize,
    /// lowest sampled speed as a fraction of the maximum (efficiency at ω = 0 is undefined) \[-\]
    pub min_speed_fraction: f64,
    /// lowest sampled torque as a fraction of the peak \[-\]
    pub min_torque_fraction: f64,
    /// floor of generated efficiencies (generating at very low speed cannot cover the losses) \[-\]
    pub eta_floor: f64,
}

impl Default for MapGrid {
    fn default() -> Self {
        Self { n_speed: 241, n_torque: 201, min_speed_fraction: 0.01, min_torque_fraction: 0.01, eta_floor: 0.05 }
    }
}

fn axis(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect()
}

/// Samples the motor and inverter loss models into efficiency maps (motor, inverter).
pub fn generate_maps(
    env: &TorqueEnvelope,
    motor: &MotorLossModel,
    inv: &InverterLossModel,
    grid: &MapGrid,
) -> Result<(EfficiencyMap, EfficiencyMap), TableError> {
    let wmax = env.max_speed();
    let tmax = env.peak_torque_nm.max(env.regen_torque_nm);
    let ws = axis(grid.min_speed_fraction * wmax, wmax, grid.n_speed);
    let ts = axis(grid.min_torque_fraction * tmax, tmax, grid.n_torque);
    let floor = grid.eta_floor;
    let n = ws.len() * ts.len();
    let mut em = [Vec::with_capacity(n), Vec::with_capacity(n)];
    let mut iv = [Vec::with_capacity(n), Vec::with_capacity(n)];
    for &w in &ws {
        let at = motor.at_speed(env, w);
        for &t in &ts {
            let i = at.phase_current(inv, t);
            let l_em = at.loss(motor, t);
            let l_inv = inv.loss(i);
            let p = t * w;
            // motoring
            let eta_m = (p / (p + l_em)).clamp(floor, 1.0);
            let p_el = through(p, eta_m);
            let eta_i = (p_el / (p_el + l_inv)).clamp(floor, 1.0);
            em[0].push(eta_m);
            iv[0].push(eta_i);
            // generating (mechanical power −p)
            let eta_g = ((p - l_em) / p).clamp(floor, 1.0);
            let p_el_g = p * eta_g; // magnitude delivered to the inverter
            let eta_ig = ((p_el_g - l_inv) / p_el_g).clamp(floor, 1.0);
            em[1].push(eta_g);
            iv[1].push(eta_ig);
        }
    }
    let mk = |z: Vec<f64>| Grid2::with_axis_names(ws.clone(), ts.clone(), z, "speed", "torque");
    let [em_m, em_g] = em;
    let [iv_m, iv_g] = iv;
    Ok((EfficiencyMap::new(mk(em_m)?, mk(em_g)?)?, EfficiencyMap::new(mk(iv_m)?, mk(iv_g)?)?))
}
