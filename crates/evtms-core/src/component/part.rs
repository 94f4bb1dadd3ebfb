//! How a model holds the thermal parts of its components: the built-in parts by value, so
//! that the right-hand side calls them directly (and the compiler inlines them), and any other
//! [`ThermalPart`] behind the interface. The set stays open: a type this enum does not name is
//! held as [`Part::Other`] and behaves the same, one virtual call per right-hand side slower.
//! This file is the only place that tells the built-in parts apart.

use super::cold_plate::ColdPlatePart;
use super::inverter::PlateExchange;
use super::motor::JacketExchange;
use super::radiator::CoreExchange;
use super::three_mass::ThreeMassPart;
use super::{PartFlows, PartObservation, ThermalPart, ThermalView};

/// A component's thermal part as a model holds it ([`ThermalPart::to_part`] makes one). It
/// dereferences to the [`ThermalPart`] it holds; the methods of the right-hand side and of
/// the outputs (`rhs`, `heat_rate`, `observe`) are its own and call a built-in part without
/// the interface.
#[derive(Debug, Clone)]
pub enum Part {
    /// an in-wheel motor's three masses
    Motor(ThreeMassPart<JacketExchange>),
    /// an inverter's three masses
    Inverter(ThreeMassPart<PlateExchange>),
    /// a radiator's three masses
    Radiator(ThreeMassPart<CoreExchange>),
    /// a cold plate's coolant and body
    ColdPlate(ColdPlatePart),
    /// any other part (a type registered from outside the crate)
    Other(Box<dyn ThermalPart>),
}

/// `$body` with `$p` bound to the part held, whichever it is.
macro_rules! with_part {
    ($part:expr, $p:ident => $body:expr) => {
        match $part {
            Part::Motor($p) => $body,
            Part::Inverter($p) => $body,
            Part::Radiator($p) => $body,
            Part::ColdPlate($p) => $body,
            Part::Other($p) => $body,
        }
    };
}

impl Part {
    /// [`ThermalPart::rhs`] of the part held.
    #[inline]
    pub fn rhs(&self, v: &ThermalView, heat: f64, dx_own: &mut [f64]) -> PartFlows {
        with_part!(self, p => p.rhs(v, heat, dx_own))
    }
    /// [`ThermalPart::heat_rate`] of the part held.
    #[inline]
    pub fn heat_rate(&self, dp: f64, ft_own: &mut [f64]) -> f64 {
        with_part!(self, p => p.heat_rate(dp, ft_own))
    }
    /// [`ThermalPart::observe`] of the part held.
    #[inline]
    pub fn observe(&self, v: &ThermalView, out: &mut [f64]) -> PartObservation {
        with_part!(self, p => p.observe(v, out))
    }
}

impl std::ops::Deref for Part {
    type Target = dyn ThermalPart;
    fn deref(&self) -> &Self::Target {
        match self {
            Part::Motor(p) => p,
            Part::Inverter(p) => p,
            Part::Radiator(p) => p,
            Part::ColdPlate(p) => p,
            Part::Other(p) => p.as_ref(),
        }
    }
}

impl std::ops::DerefMut for Part {
    fn deref_mut(&mut self) -> &mut Self::Target {
        match self {
            Part::Motor(p) => p,
            Part::Inverter(p) => p,
            Part::Radiator(p) => p,
            Part::ColdPlate(p) => p,
            Part::Other(p) => p.as_mut(),
        }
    }
}
