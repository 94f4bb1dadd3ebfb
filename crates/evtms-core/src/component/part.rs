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
/// dereferences to the [`ThermalPart`] it holds; the methods read in every step (`rhs`,
/// `heat_rate`, `observe`, `outputs`, `rejects_heat`, `max_inlet_temp`, `station`) are its
/// own and call a built-in part without the interface.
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
    /// [`ThermalPart::rhs_cells`] of the part held.
    #[inline]
    pub fn rhs_cells(&self, v: &ThermalView, heat: f64, dx_own: &mut [f64], dx_cells: &mut [f64]) -> f64 {
        with_part!(self, p => p.rhs_cells(v, heat, dx_own, dx_cells))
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
    /// [`ThermalPart::outputs`] of the part held.
    #[inline]
    pub fn outputs(&self) -> &'static [(&'static str, &'static str)] {
        with_part!(self, p => p.outputs())
    }
    /// [`ThermalPart::rejects_heat`] of the part held.
    #[inline]
    pub fn rejects_heat(&self) -> bool {
        with_part!(self, p => p.rejects_heat())
    }
    /// [`ThermalPart::max_inlet_temp`] of the part held \[K\].
    #[inline]
    pub fn max_inlet_temp(&self) -> f64 {
        with_part!(self, p => p.max_inlet_temp())
    }
    /// [`ThermalPart::station`] of the part held.
    #[inline]
    pub fn station(&self) -> Option<usize> {
        with_part!(self, p => p.station())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::component::{HeatSource, Local, LocalPattern};
    use crate::fluid::Coolant;
    use crate::thermal::tables::viscosity_table;
    use crate::tms::TmsInputs;

    /// A type from outside the crate: a body of capacity C on its coolant cell through UA.
    #[derive(Debug, Clone)]
    struct Lumped {
        capacity: f64,
        ua: f64,
    }

    impl ThermalPart for Lumped {
        fn states(&self) -> &'static [&'static str] {
            &["body"]
        }
        fn heat_source(&self) -> HeatSource {
            HeatSource::Input
        }
        fn group(&self) -> (u8, &str) {
            (9, "lumped")
        }
        fn prepare(&mut self, _ambient: f64) {}
        fn pattern(&self, p: &mut LocalPattern) {
            p.add(Local::Own(0), Local::Fluid);
            p.add(Local::Fluid, Local::Own(0));
        }
        fn rhs(&self, v: &ThermalView, heat: f64, dx: &mut [f64]) -> PartFlows {
            let q = self.ua * (v.own[0] - v.fluid);
            dx[0] = (heat - q) / self.capacity;
            PartFlows { fluid: q, air_out: 0.0 }
        }
        fn heat_rate(&self, dp: f64, ft: &mut [f64]) -> f64 {
            ft[0] = dp / self.capacity;
            0.0
        }
        fn stored_heat(&self, own: &[f64], own0: &[f64], e: &mut f64) {
            *e += self.capacity * (own[0] - own0[0]);
        }
        fn outputs(&self) -> &'static [(&'static str, &'static str)] {
            &[("body_c", "degC")]
        }
        fn observe(&self, v: &ThermalView, out: &mut [f64]) -> PartObservation {
            out[0] = crate::units::k_to_c(v.own[0]);
            PartObservation { body: v.own[0], inlet: v.inlet, air_out: 0.0 }
        }
        fn conductances(&self, _v: &ThermalView) -> (f64, f64) {
            (self.ua, 0.0)
        }
        fn clone_box(&self) -> Box<dyn ThermalPart> {
            Box::new(self.clone())
        }
    }

    #[test]
    fn a_part_the_enum_does_not_name_is_held_behind_the_interface_with_its_own_equations() {
        let mut part = Lumped { capacity: 1000.0, ua: 10.0 }.to_part();
        assert!(matches!(part, Part::Other(_)));
        part.prepare(293.15);
        assert_eq!(part.group(), (9, "lumped"));
        let (viscosity, u) = (viscosity_table(&Coolant), TmsInputs::idle(293.15));
        let own = [310.0];
        let v = ThermalView {
            fluid: 300.0,
            cells: &[300.0],
            flow: 1e-4,
            mass_flow: 0.106,
            inlet: 299.0,
            own: &own,
            coolant: &Coolant,
            viscosity: &viscosity,
            inputs: &u,
            speed: crate::thermal::tables::SpeedPos::of(u.vehicle_speed),
            air_density: 1.2,
            air_cp: 1005.0,
            air_volumetric_capacity: 1200.0,
        };
        // 50 W in, UA ΔT = 10 W/K × 10 K = 100 W to the coolant: the body cools at 0.05 K/s
        let mut dx = [0.0];
        let h = part.rhs(&v, 50.0, &mut dx);
        assert!((dx[0] + 0.05).abs() < 1e-15 && (h.fluid - 100.0).abs() < 1e-12, "{dx:?} {h:?}");
        let mut ft = [0.0];
        assert_eq!(part.heat_rate(2.0, &mut ft), 0.0);
        assert!((ft[0] - 2e-3).abs() < 1e-18);
        let mut out = [0.0];
        let o = part.observe(&v, &mut out);
        assert!((out[0] - 36.85).abs() < 1e-9 && o.body == 310.0 && o.inlet == 299.0);
    }
}
