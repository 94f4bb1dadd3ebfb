//! A hose or pipe: Darcy–Weisbach friction (laminar, transition, turbulent) plus minor losses
//! (bends, tees, couplings), an inertance ρL/A, and a compliant wall.

use std::f64::consts::PI;

/// Reynolds number where laminar flow ends.
pub const RE_LAMINAR: f64 = 2300.0;
/// Reynolds number where fully turbulent flow begins.
pub const RE_TURBULENT: f64 = 4000.0;

/// Geometry of a smooth hose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pipe {
    /// length \[m\]
    pub length: f64,
    /// inner diameter \[m\]
    pub diameter: f64,
    /// sum of minor-loss coefficients ΣK (bends, tees, couplings) \[-\]
    pub minor_loss: f64,
    /// wall compliance (1/V)(dV/dp) of the hose, D/(E t) for a thin wall \[1/Pa\]
    pub wall_compliance: f64,
}

/// Darcy friction factor of a smooth pipe at Reynolds number `re`: 64/Re when laminar,
/// Blasius 0.3164 Re^-0.25 when turbulent, a C¹ blend in 2300 < Re < 4000.
#[inline]
pub fn friction_factor(re: f64) -> f64 {
    let re = re.max(1e-9);
    let lam = 64.0 / re;
    if re <= RE_LAMINAR {
        return lam;
    }
    let turb = 0.3164 / re.sqrt().sqrt();
    if re >= RE_TURBULENT {
        return turb;
    }
    let u = (re - RE_LAMINAR) / (RE_TURBULENT - RE_LAMINAR);
    let s = u * u * (3.0 - 2.0 * u);
    (1.0 - s) * lam + s * turb
}

impl Pipe {
    /// Flow area \[m²\].
    pub fn area(&self) -> f64 {
        0.25 * PI * self.diameter * self.diameter
    }
    /// Volume \[m³\].
    pub fn volume(&self) -> f64 {
        self.area() * self.length
    }
    /// Geometric inertance L/A (multiply by ρ for k_mass) \[1/m\].
    pub fn inertance(&self) -> f64 {
        self.length / self.area()
    }
    /// Pressure loss along the flow, sign of `q` (positive for q > 0) \[Pa\], for flow `q`
    /// \[m³/s\], density `rho` \[kg/m³\] and viscosity `mu` \[Pa·s\].
    pub fn pressure_loss(&self, q: f64, rho: f64, mu: f64) -> f64 {
        PipeLoss::new(self).pressure_loss(q, rho, mu)
    }
}

/// A pipe's pressure-loss law with its geometry folded into constants once, for the
/// right-hand side: Δp = (f L/D + ΣK) ½ρv|v|, where the laminar part f L/D ½ρv|v| with
/// f = 64/Re is written 32 μ L v / D² (no division by Re); laminar flow needs no division,
/// turbulent flow one, the transition between them two.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipeLoss {
    pipe: Pipe,
    inv_area: f64,
    l_over_d: f64,
    /// 32 L / D² \[1/m\]
    lam: f64,
}

impl PipeLoss {
    /// The loss law of `pipe`.
    pub fn new(pipe: &Pipe) -> Self {
        let d = pipe.diameter;
        Self { pipe: *pipe, inv_area: 1.0 / pipe.area(), l_over_d: pipe.length / d, lam: 32.0 * pipe.length / (d * d) }
    }
    /// The geometry.
    pub fn pipe(&self) -> &Pipe {
        &self.pipe
    }
    /// Pressure loss along the flow, sign of `q` \[Pa\] (as [`Pipe::pressure_loss`]).
    #[inline]
    pub fn pressure_loss(&self, q: f64, rho: f64, mu: f64) -> f64 {
        let v = q * self.inv_area;
        let s = v.abs();
        let dynamic = 0.5 * rho * v * s;
        let minor = self.pipe.minor_loss * dynamic;
        let laminar = self.lam * mu * v;
        // Re μ: the regime is decided and Blasius's Re^(−1/4) = (μ / ρ|v|D)^(1/4) computed with
        // one division (the divisions and roots of the hoses were a tenth of a right-hand side)
        let re_mu = rho * s * self.pipe.diameter;
        if re_mu <= RE_LAMINAR * mu {
            return laminar + minor;
        }
        let turbulent = 0.3164 * (mu / re_mu).sqrt().sqrt() * self.l_over_d * dynamic;
        if re_mu >= RE_TURBULENT * mu {
            return turbulent + minor;
        }
        let u = (re_mu / mu - RE_LAMINAR) * (1.0 / (RE_TURBULENT - RE_LAMINAR));
        let w = u * u * (3.0 - 2.0 * u);
        (1.0 - w) * laminar + w * turbulent + minor
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folded_law_matches_darcy_weisbach_in_every_regime() {
        let p = Pipe { length: 1.7, diameter: 0.016, minor_loss: 1.3, wall_compliance: 0.0 };
        let (rho, mu) = (1060.0, 1.6e-3);
        for i in -60..=60 {
            let q = i as f64 * 2e-5;
            let v = q / p.area();
            let re = rho * v.abs() * p.diameter / mu;
            let direct = (friction_factor(re) * p.length / p.diameter + p.minor_loss) * 0.5 * rho * v * v.abs();
            let folded = PipeLoss::new(&p).pressure_loss(q, rho, mu);
            assert!((folded - direct).abs() <= 1e-12 * direct.abs().max(1e-9), "q {q}: {folded} vs {direct}");
        }
    }

    #[test]
    fn laminar_loss_is_hagen_poiseuille() {
        let p = Pipe { length: 2.0, diameter: 0.01, minor_loss: 0.0, wall_compliance: 0.0 };
        let (rho, mu) = (1000.0, 0.05); // very viscous: laminar
        let q = 1e-5;
        let hp = 128.0 * mu * p.length * q / (PI * p.diameter.powi(4));
        assert!((p.pressure_loss(q, rho, mu) - hp).abs() < 1e-9 * hp);
        assert!((p.pressure_loss(-q, rho, mu) + hp).abs() < 1e-9 * hp);
    }

    #[test]
    fn friction_factor_is_continuous() {
        for re in [RE_LAMINAR, RE_TURBULENT] {
            let (a, b) = (friction_factor(re * (1.0 - 1e-9)), friction_factor(re * (1.0 + 1e-9)));
            assert!((a - b).abs() < 1e-9, "{re}");
        }
        assert!((friction_factor(1e4) - 0.3164 / 10.0).abs() < 1e-12);
    }
}
