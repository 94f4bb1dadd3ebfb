//! The paper's three-mass thermal component (section 3): a coolant (fluid) mass, a body mass
//! and an air mass, in series, with the component's heat power split between fluid and body.
//!
//! ```text
//!   m_f c_f dT_f/dt = ṁ_f c_f (T_in − T_f) + k_heat,fluid·P − α_fb A_fb (T_f − T_b)
//!   m_b c_b dT_b/dt = α_fb A_fb (T_f − T_b) + k_heat,body·P − α_ba A_ba (T_b − T_a)
//!   m_a c_a dT_a/dt = α_ba A_ba (T_b − T_a) − ṁ_a c_a (T_a − T_air,in)
//! ```
//!
//! with k_heat,fluid + k_heat,body = 1. As implemented, the fluid mass's state is its outlet
//! temperature (upwind cells), and its exchange with the body is taken at the coolant's mean
//! along the channel, between inlet and outlet on the exponential profile
//! ([`crate::component::ThermalView::channel_mean`], [`upwind_weight`]); the air mass is
//! perfectly mixed (its outlet is its mean). The coolant advection term ṁ_f c_f (T_in − T_f) belongs to the coolant network (it is written
//! once, for every cell, in enthalpy form), so [`ThreeMass::heat_flows`] returns the
//! exchange terms only. An adiabatic component (P = 0, no air renewal) conserves
//! C_f T_f + C_b T_b + C_a T_a exactly.
//!
//! The models use the air mass quasi-statically ([`ThreeMass::quasi_static`]): its time
//! constant m_a c_a / (α_ba A_ba + ṁ_a c_a) is milliseconds (8 ms for the radiator core,
//! 8–16 ms around a motor or inverter at speed), three orders below the output step, so it
//! stores nothing and its outlet follows from the air stream's effectiveness ε(NTU),
//! NTU = α_ba A_ba / ṁ_a c_a: T_a,out = T_air,in + ε (T_b − T_air,in), between the body
//! and the incoming air by construction.

/// Heat split and conductances of a three-mass component at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreeMass {
    /// share of the heat power released in the fluid, k_heat,fluid (body: 1 − this) \[-\]
    pub k_heat_fluid: f64,
    /// fluid–body conductance α_fb A_fb \[W/K\]
    pub ua_fluid_body: f64,
    /// body–air conductance α_ba A_ba \[W/K\]
    pub ua_body_air: f64,
    /// heat-capacity flow of the air renewing the air mass, ṁ_a c_a \[W/K\]
    pub air_capacity_flow: f64,
}

/// Heat flows of a three-mass component (positive into the mass named).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreeMassFlows {
    /// into the fluid mass, advection excluded \[W\]
    pub fluid: f64,
    /// into the body mass \[W\]
    pub body: f64,
    /// into the air mass, its renewal included \[W\]
    pub air: f64,
    /// carried away by the air stream, ṁ_a c_a (T_a − T_air,in) \[W\]
    pub air_out: f64,
}

/// How an air stream meets the body it cools.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AirStream {
    /// a perfectly mixed air volume renewed by the stream (wheel house, electronics bay):
    /// ε = NTU / (1 + NTU)
    Mixed,
    /// the stream passes once over a body of uniform temperature (a radiator core's fins):
    /// ε = 1 − exp(−NTU)
    Crossing,
}

impl AirStream {
    /// Effectiveness at `ntu` = α_ba A_ba / ṁ_a c_a (≥ 0) \[-\].
    #[inline]
    pub fn effectiveness(self, ntu: f64) -> f64 {
        match self {
            AirStream::Mixed => ntu / (1.0 + ntu),
            // 1 − e^(−NTU) rather than −expm1(−NTU): the absolute error stays below 2.2e-16
            // (what the heat ε ṁ c_p ΔT needs), and glibc's expm1 costs about four times its
            // exp (a tenth of a run's time at 16 calls per right-hand side, `validation.md`)
            AirStream::Crossing => 1.0 - (-ntu).exp(),
        }
    }
    /// Effectiveness of conductance `ua` \[W/K\] on an air stream of capacity flow `c` \[W/K\]
    /// (no stream, `c` = 0: nothing leaves by the air, 0) \[-\]. The effectiveness at
    /// NTU = ua/c, with one division (the mixed volume's ua/(ua + c), not NTU/(1 + NTU)).
    #[inline]
    pub fn effectiveness_of(self, ua: f64, c: f64) -> f64 {
        // as `c > 0` guarded the effectiveness at NTU before: no stream (or a NaN one), none
        if c > 0.0 {
            match self {
                AirStream::Mixed => ua / (ua + c),
                AirStream::Crossing => self.effectiveness(ua / c),
            }
        } else {
            0.0
        }
    }
}

/// Weight of the inlet in the mean coolant temperature of a channel cell whose outlet
/// temperature is its state: T̄ = T_out + w (T_in − T_out) with w = 1/N − 1/(e^N − 1) at
/// N = UA/(ṁ c_p) of the cell, the mean of the exponential profile along a channel at a
/// uniform wall temperature, so that UA (T̄ − T_wall) is the exact steady heat ṁ c_p (T_in −
/// T_out). w falls from 1/2 (the arithmetic mean, N → 0) to 0 (the mixed cell, N → ∞: no
/// flow); a NaN N (no conductance and no flow) gives 0 \[-\].
#[inline]
pub fn upwind_weight(ntu: f64) -> f64 {
    if ntu < 0.25 {
        // a negative N (no physical conductance gives one) as N = 0
        let n = ntu.max(0.0);
        // the Bernoulli series (its next term is below 1e-16 here), where the closed form
        // loses digits to cancellation
        let n2 = n * n;
        0.5 - n * (1.0 / 12.0 - n2 * (1.0 / 720.0 - n2 * (1.0 / 30240.0 - n2 * (1.0 / 1209600.0 - n2 / 47900160.0))))
    } else if ntu < 700.0 {
        1.0 / ntu - 1.0 / (ntu.exp() - 1.0)
    } else if ntu.is_nan() {
        0.0
    } else {
        // e^−N below 1e-304: 1/N, and 0 at no flow (N = ∞)
        1.0 / ntu
    }
}

impl ThreeMass {
    /// Heat flows with a quasi-static air stream of kind `stream` (no air storage: `air` is
    /// 0 and the body's loss to the air is `air_out`), and the air outlet temperature (K).
    /// At zero air flow nothing leaves by the air.
    #[inline]
    pub fn quasi_static(&self, t_f: f64, t_b: f64, p: f64, t_air_in: f64, stream: AirStream) -> (ThreeMassFlows, f64) {
        self.quasi_static_at(stream.effectiveness_of(self.ua_body_air, self.air_capacity_flow), t_f, t_b, p, t_air_in)
    }

    /// [`ThreeMass::quasi_static`] with the air stream's effectiveness `eps` already known
    /// (`stream.effectiveness_of(ua_body_air, air_capacity_flow)`).
    #[inline]
    pub fn quasi_static_at(&self, eps: f64, t_f: f64, t_b: f64, p: f64, t_air_in: f64) -> (ThreeMassFlows, f64) {
        let c = self.air_capacity_flow;
        let t_out = t_air_in + eps * (t_b - t_air_in);
        let air_out = eps * c * (t_b - t_air_in);
        let q_fb = self.ua_fluid_body * (t_f - t_b);
        let flows = ThreeMassFlows {
            fluid: self.k_heat_fluid * p - q_fb,
            body: q_fb + (1.0 - self.k_heat_fluid) * p - air_out,
            air: 0.0,
            air_out,
        };
        (flows, t_out)
    }

    /// Heat flows at fluid, body and air temperatures `t_f`, `t_b`, `t_a`, heat power
    /// `p` \[W\] and air inlet temperature `t_air_in` (temperatures in K).
    #[inline]
    pub fn heat_flows(&self, t_f: f64, t_b: f64, t_a: f64, p: f64, t_air_in: f64) -> ThreeMassFlows {
        let q_fb = self.ua_fluid_body * (t_f - t_b);
        let q_ba = self.ua_body_air * (t_b - t_a);
        let air_out = self.air_capacity_flow * (t_a - t_air_in);
        ThreeMassFlows {
            fluid: self.k_heat_fluid * p - q_fb,
            body: q_fb + (1.0 - self.k_heat_fluid) * p - q_ba,
            air: q_ba - air_out,
            air_out,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_split_and_exchange_conserve_energy() {
        let tm = ThreeMass { k_heat_fluid: 0.3, ua_fluid_body: 600.0, ua_body_air: 5.0, air_capacity_flow: 2.0 };
        let f = tm.heat_flows(330.0, 340.0, 320.0, 1500.0, 318.0);
        // everything generated either stays in a mass or leaves with the air
        assert!((f.fluid + f.body + f.air + f.air_out - 1500.0).abs() < 1e-9);
        assert!((f.air_out - 2.0 * 2.0).abs() < 1e-12);
    }

    #[test]
    fn effectiveness_of_a_conductance_is_the_effectiveness_at_its_ntu() {
        for s in [AirStream::Mixed, AirStream::Crossing] {
            for (ua, c) in [(5.0, 2.0), (3500.0, 900.0), (1e-9, 50.0), (40.0, 1e-6), (0.0, 3.0)] {
                let (e, want) = (s.effectiveness_of(ua, c), s.effectiveness(ua / c));
                assert!((e - want).abs() <= 4e-16 * want.max(1e-300) + 2.3e-16, "{s:?} {ua} {c}: {e} vs {want}");
                assert!((0.0..=1.0).contains(&e));
            }
            // no stream: nothing leaves by the air
            assert_eq!(s.effectiveness_of(5.0, 0.0), 0.0);
            assert_eq!(s.effectiveness_of(5.0, f64::NAN), 0.0);
        }
        // the cross-flow limit: ε → 1 − e^(−NTU) exactly at NTU = 1
        assert!((AirStream::Crossing.effectiveness_of(2.0, 2.0) - (1.0 - (-1f64).exp())).abs() < 1e-16);
    }

    #[test]
    fn quasi_static_air_is_the_steady_air_mass_and_between_body_and_inlet() {
        let tm = ThreeMass { k_heat_fluid: 0.3, ua_fluid_body: 600.0, ua_body_air: 5.0, air_capacity_flow: 2.0 };
        // mixed: the steady state of the air-mass equation, UA (T_b − T_a) = C (T_a − T_in)
        let (f, ta) = tm.quasi_static(330.0, 340.0, 1500.0, 318.0, AirStream::Mixed);
        let ta_steady = (5.0 * 340.0 + 2.0 * 318.0) / 7.0;
        assert!((ta - ta_steady).abs() < 1e-12);
        let d = tm.heat_flows(330.0, 340.0, ta_steady, 1500.0, 318.0);
        assert!(d.air.abs() < 1e-9 && (d.body - f.body).abs() < 1e-9 && (d.air_out - f.air_out).abs() < 1e-9);
        // a crossing stream over a uniform body: T_out = T_b − (T_b − T_in) e^(−NTU)
        let (g, to) = tm.quasi_static(330.0, 340.0, 1500.0, 318.0, AirStream::Crossing);
        assert!((to - (340.0 - 22.0 * (-2.5f64).exp())).abs() < 1e-12);
        assert!(to > ta && to < 340.0 && (g.fluid + g.body + g.air_out - 1500.0).abs() < 1e-9);
        // below the incoming air for a body colder than it, never beyond either
        for tb in [300.0, 318.0, 340.0] {
            for s in [AirStream::Mixed, AirStream::Crossing] {
                let (_, t) = tm.quasi_static(330.0, tb, 0.0, 318.0, s);
                assert!(t >= tb.min(318.0) && t <= tb.max(318.0));
            }
        }
        let still = ThreeMass { air_capacity_flow: 0.0, ..tm };
        assert_eq!(still.quasi_static(330.0, 340.0, 0.0, 318.0, AirStream::Crossing).0.air_out, 0.0);
    }
}
