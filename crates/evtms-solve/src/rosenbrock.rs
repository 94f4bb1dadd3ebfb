//! Adaptive linearly implicit Rosenbrock–W methods for offline runs.
//!
//! Two methods, in the transformed form of Hairer & Wanner (no Jacobian–vector products):
//!
//! ```text
//! (I/(γh) − J) u_i = f(t + α_i h, y + Σ_{j<i} a_ij u_j) + Σ_{j<i} (c_ij/h) u_j + γ_i h f_t
//! y_new = y + Σ m_i u_i,      error estimate Σ (m_i − m̂_i) u_i
//! ```
//!
//! - [`Method::Ros34pw2`] (default): ROS34PW2 of Rang & Angermann (BIT 45, 2005): 4 stages,
//!   order 3 with an embedded order-2 solution, L-stable, stiffly accurate, a W-method (order 3
//!   for approximate Jacobians).
//! - [`Method::Ros2`]: ROS2 of Verwer, Spee, Blom, Hundsdorfer (SIAM J. Sci. Comput. 20(4),
//!   1999): 2 stages, order 2 for any Jacobian, embedded order 1.
//!
//! Being W-methods, both keep their order with a finite-difference Jacobian that is
//! re-evaluated only every few steps; the matrix is refactorised only when γh changes.
//! Inputs make the models non-autonomous: the methods are applied to the autonomised system
//! (time as a state), which adds the γ_i h f_t terms; f_t is a finite difference taken once
//! per input interval (the driving loop calls [`Rosenbrock::advance`] once per interval).
//! Without them the embedded solution errs by O(h² ∂f/∂t) and the step size collapses on every
//! ramp of the inputs.

use crate::jacobian::FdJacobian;
use crate::sparse::SparseLu;
use evtms_core::system::{OdeSystem, Pattern, StateKind};

/// Which Rosenbrock–W method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// ROS34PW2: 4 stages, order 3(2), L-stable, stiffly accurate
    #[default]
    Ros34pw2,
    /// ROS2: 2 stages, order 2(1), L-stable
    Ros2,
    /// ROS3PW: 3 stages, order 3(2), strongly A-stable, W-method of order 2
    Ros3pw,
}

/// Largest number of stages.
const MAX_STAGES: usize = 4;

/// A method in transformed form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    /// stages
    pub s: usize,
    /// diagonal γ
    pub gamma: f64,
    /// a_ij (j < i)
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// c_ij (j < i)
    pub c: [[f64; MAX_STAGES]; MAX_STAGES],
    /// stage times α_i
    pub alpha: [f64; MAX_STAGES],
    /// γ_i = Σ_{j ≤ i} γ_ij (the f_t weights)
    pub gamma_i: [f64; MAX_STAGES],
    /// solution weights
    pub m: [f64; MAX_STAGES],
    /// embedded solution weights
    pub m_hat: [f64; MAX_STAGES],
    /// order of the embedded solution + 1 (step-size exponent)
    pub err_order: f64,
}

impl Tableau {
    /// Transforms a method given by α (strictly lower), Γ (lower with diagonal γ), b and b̂.
    fn from_butcher(
        s: usize,
        alpha: &[[f64; MAX_STAGES]; MAX_STAGES],
        g: &[[f64; MAX_STAGES]; MAX_STAGES],
        b: &[f64; MAX_STAGES],
        bh: &[f64; MAX_STAGES],
        err_order: f64,
    ) -> Self {
        // inverse of the lower-triangular Γ
        let mut gi = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            gi[i][i] = 1.0 / g[i][i];
            for j in 0..i {
                let mut acc = 0.0;
                for k in j..i {
                    acc += g[i][k] * gi[k][j];
                }
                gi[i][j] = -acc / g[i][i];
            }
        }
        let mut t = Tableau {
            s,
            gamma: g[0][0],
            a: [[0.0; MAX_STAGES]; MAX_STAGES],
            c: [[0.0; MAX_STAGES]; MAX_STAGES],
            alpha: [0.0; MAX_STAGES],
            gamma_i: [0.0; MAX_STAGES],
            m: [0.0; MAX_STAGES],
            m_hat: [0.0; MAX_STAGES],
            err_order,
        };
        for i in 0..s {
            for j in 0..i {
                t.a[i][j] = (j..i).map(|k| alpha[i][k] * gi[k][j]).sum();
                t.c[i][j] = -gi[i][j];
            }
            t.alpha[i] = (0..i).map(|j| alpha[i][j]).sum();
            t.gamma_i[i] = (0..=i).map(|j| g[i][j]).sum();
            t.m[i] = (i..s).map(|k| b[k] * gi[k][i]).sum();
            t.m_hat[i] = (i..s).map(|k| bh[k] * gi[k][i]).sum();
        }
        t
    }

    /// The tableau of `method`.
    // coefficients are quoted digit for digit from their sources
    #[allow(clippy::excessive_precision)]
    pub fn of(method: Method) -> Self {
        let z = [0.0; MAX_STAGES];
        match method {
            Method::Ros34pw2 => {
                // Rang & Angermann (2005), ROS34PW2
                let g0 = 4.3586652150845900e-01;
                let alpha = [
                    z,
                    [8.7173304301691801e-01, 0.0, 0.0, 0.0],
                    [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
                    [0.0, 0.0, 1.0, 0.0],
                ];
                let g = [
                    [g0, 0.0, 0.0, 0.0],
                    [-8.7173304301691801e-01, g0, 0.0, 0.0],
                    [-9.0338057013044082e-01, 5.4180672388095326e-02, g0, 0.0],
                    [2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, g0],
                ];
                let b =
                    [2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, 4.3586652150845900e-01];
                let bh =
                    [3.7810903145819369e-01, -9.6042292212423178e-02, 5.0000000000000000e-01, 2.1793326075422950e-01];
                Self::from_butcher(4, &alpha, &g, &b, &bh, 3.0)
            }
            Method::Ros3pw => {
                // Rang & Angermann (2005), ROS3PW (γ = 1/2 + √3/6)
                let g0 = 7.8867513459481287e-01;
                let alpha = [z, [1.5773502691896257e+00, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], z];
                let g = [
                    [g0, 0.0, 0.0, 0.0],
                    [-1.5773502691896257e+00, g0, 0.0, 0.0],
                    [-6.7075317547305480e-01, -1.7075317547305482e-01, g0, 0.0],
                    z,
                ];
                let b = [1.0566243270259355e-01, 4.9038105676657971e-02, 8.4529946162074843e-01, 0.0];
                let bh = [-1.7863279495408180e-01, 1.0 / 3.0, 8.4529946162074843e-01, 0.0];
                Self::from_butcher(3, &alpha, &g, &b, &bh, 3.0)
            }
            Method::Ros2 => {
                // Verwer et al. (1999): (I − γhJ)k1 = f, (I − γhJ)k2 = f(y + h k1) − 2k1,
                // y_new = y + h(3/2 k1 + 1/2 k2); embedded y + h k1; in transformed form:
                let g = 1.0 + std::f64::consts::FRAC_1_SQRT_2;
                let mut t = Tableau {
                    s: 2,
                    gamma: g,
                    a: [[0.0; MAX_STAGES]; MAX_STAGES],
                    c: [[0.0; MAX_STAGES]; MAX_STAGES],
                    alpha: [0.0, 1.0, 0.0, 0.0],
                    gamma_i: [g, -g, 0.0, 0.0],
                    m: [1.5 / g, 0.5 / g, 0.0, 0.0],
                    m_hat: [1.0 / g, 0.0, 0.0, 0.0],
                    err_order: 2.0,
                };
                t.a[1][0] = 1.0 / g;
                t.c[1][0] = -2.0 / g;
                t
            }
        }
    }
}

/// Tolerances and limits of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RosOptions {
    /// the method
    pub method: Method,
    /// relative tolerance \[-\]
    pub rtol: f64,
    /// multiplies every state's absolute tolerance \[-\]
    pub atol_scale: f64,
    /// first step \[s\]
    pub h_init: f64,
    /// largest step \[s\]
    pub h_max: f64,
    /// smallest step before giving up \[s\]
    pub h_min: f64,
    /// accepted steps after which the Jacobian is re-evaluated
    pub jacobian_max_age: usize,
    /// relative tolerance of the running integrals (energies) over `rtol` \[-\]: a step's
    /// share of an integral is held to `integral_rtol_factor · rtol` of itself, and as an
    /// integral's own local errors add up without damping or growth, its total then errs by
    /// at most that fraction (plus what the states it reads carry in)
    pub integral_rtol_factor: f64,
}

impl Default for RosOptions {
    fn default() -> Self {
        Self {
            method: Method::Ros34pw2,
            rtol: 1e-4,
            atol_scale: 1.0,
            h_init: 1e-2,
            h_max: 60.0,
            h_min: 1e-9,
            jacobian_max_age: 20,
            integral_rtol_factor: 1.0,
        }
    }
}

/// Why integration stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The step size fell below the minimum.
    #[error("step size {h:e} s fell below the minimum at t = {t} s (last error ratio {err:.3e})")]
    StepTooSmall {
        /// time \[s\]
        t: f64,
        /// step \[s\]
        h: f64,
        /// last error norm
        err: f64,
    },
    /// The Newton matrix could not be factorised even at the minimum step.
    #[error("linear solve failed at t = {t} s: {source}")]
    Singular {
        /// time \[s\]
        t: f64,
        /// the pivot
        source: crate::sparse::SingularPivot,
    },
}

/// Counters of an integration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RosStats {
    /// accepted steps
    pub steps: usize,
    /// rejected steps
    pub rejected: usize,
    /// right-hand-side evaluations (stages and Jacobians)
    pub rhs_evals: usize,
    /// Jacobian evaluations
    pub jacobians: usize,
    /// iteration matrices I − γhJ set up for a new step size or Jacobian: numeric
    /// factorisations, and the matrices taken from the second slot instead ([`RosStats::reused`];
    /// the numeric factorisations are `factorizations − reused`). The count depends on the
    /// steps only, not on how the factors are kept.
    pub factorizations: usize,
    /// of `factorizations`, the matrices taken from the second slot (factorised one
    /// factorisation earlier for the same Jacobian and γh) instead of factorised again
    pub reused: usize,
    /// singular factorisations (fixed-step use: the previous factors were kept)
    pub singular: usize,
    /// analyses of the factors' structure after the first ([`Rosenbrock::advance`]: the
    /// Jacobian's exact zeros left out, and an entry taken in again when it turns non-zero)
    pub reanalyses: usize,
}

/// The integrator with all its work space (allocated once).
#[derive(Debug, Clone)]
pub struct Rosenbrock {
    n: usize,
    opts: RosOptions,
    atol: Vec<f64>,
    /// dynamic states in the error norm, weighted by their value
    controlled: Vec<usize>,
    /// running integrals (quadratures, read by no equation): in the error norm too, weighted
    /// by their increment over the step, so each step's share of an energy is as accurate
    /// as `integral_rtol_factor · rtol` asks whatever the total grown so far
    quadratures: Vec<usize>,
    jac: FdJacobian,
    /// two factorisations of I − γhJ for the current Jacobian: steps alternate between a
    /// few step sizes (whole and halved input intervals), and a matrix factorised one
    /// factorisation earlier is taken from the other slot instead of being factorised again
    lu: [SparseLu; 2],
    /// the iteration matrix's pattern: the model's Jacobian pattern and the diagonal
    kept: Pattern,
    /// which entries of `kept` (row-major) are on the diagonal
    diagonal: Vec<bool>,
    /// [`Rosenbrock::advance`]: the entries of `kept` the factors hold (every entry that
    /// was not an exact zero in some Jacobian so far, and the diagonal); `None` before the
    /// first of its Jacobians, the factors then holding all of `kept`
    held: Option<Vec<bool>>,
    /// whether `lu` holds factors without some entries of `kept` (`held`), the factors of all
    /// of `kept` then being set aside in `spare`
    reduced: bool,
    /// the factors not in use: those of all of `kept` while `lu` holds reduced ones
    spare: Option<[SparseLu; 2]>,
    /// the γh each slot holds (NaN: none)
    factored_gh: [f64; 2],
    /// the slot the stages solve with
    slot: usize,
    jac_age: usize,
    jac_valid: bool,
    h: f64,
    h_used: f64,
    tab: Tableau,
    f0: Vec<f64>,
    /// stage vectors u_i
    u: Vec<Vec<f64>>,
    /// error estimate vector
    err: Vec<f64>,
    ft: Vec<f64>,
    ystage: Vec<f64>,
    y_new: Vec<f64>,
    y_old: Vec<f64>,
    /// amortised Jacobian (fixed-step use): next colour to evaluate, `usize::MAX` when idle
    next_color: usize,
    /// counters
    pub stats: RosStats,
}

impl Rosenbrock {
    /// Sets up the integrator for `sys` (pattern analysis, colouring, buffers).
    pub fn new<S: OdeSystem + ?Sized>(sys: &S, opts: RosOptions) -> Self {
        let pattern = sys.pattern();
        let states = sys.states();
        let n = sys.len();
        assert_eq!(pattern.len(), n, "pattern size");
        assert_eq!(states.len(), n, "state descriptions");
        let atol = states.iter().map(|s| s.kind.atol() * opts.atol_scale).collect();
        let controlled =
            states.iter().enumerate().filter(|(_, s)| s.kind != StateKind::Integral).map(|(i, _)| i).collect();
        let scale = states.iter().map(|s| s.kind.scale()).collect();
        // integrals' rows stay zero: their iteration-matrix rows are the identity
        let zero: Vec<usize> =
            states.iter().enumerate().filter(|(_, s)| s.kind == StateKind::Integral).map(|(i, _)| i).collect();
        let kept = {
            let approx = sys.jacobian_pattern();
            assert_eq!(approx.len(), n, "Jacobian pattern size");
            let mut k = Pattern::new(n);
            for r in 0..n {
                k.add(r, r);
                if zero.binary_search(&r).is_err() {
                    k.add_all(r, approx.row(r).iter().copied());
                }
            }
            k
        };
        Self {
            n,
            opts,
            atol,
            controlled,
            quadratures: zero.clone(),
            jac: FdJacobian::approximate(&pattern, &kept, scale, &zero),
            lu: {
                let lu = SparseLu::new(&kept);
                [lu.clone(), lu]
            },
            diagonal: (0..n).flat_map(|r| kept.row(r).iter().map(move |&c| c == r)).collect(),
            kept,
            held: None,
            reduced: false,
            spare: None,
            factored_gh: [f64::NAN; 2],
            slot: 0,
            jac_age: 0,
            jac_valid: false,
            h: opts.h_init,
            h_used: 0.0,
            tab: Tableau::of(opts.method),
            f0: vec![0.0; n],
            u: vec![vec![0.0; n]; MAX_STAGES],
            err: vec![0.0; n],
            ft: vec![0.0; n],
            ystage: vec![0.0; n],
            y_new: vec![0.0; n],
            y_old: vec![0.0; n],
            next_color: usize::MAX,
            stats: RosStats::default(),
        }
    }

    /// Number of states the integrator was built for.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the system has no states.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Colours the finite-difference Jacobian needs (right-hand sides per Jacobian).
    pub fn jacobian_colors(&self) -> usize {
        self.jac.colors()
    }

    /// Entries of the LU factors (pattern plus fill).
    pub fn factor_nnz(&self) -> usize {
        self.lu[0].factor_nnz()
    }

    /// Forces a fresh Jacobian at the next step (after an input jump, say).
    pub fn invalidate_jacobian(&mut self) {
        self.jac_valid = false;
    }

    /// Current step-size proposal \[s\].
    pub fn step_size(&self) -> f64 {
        self.h
    }

    fn error_norm(&self, y: &[f64]) -> f64 {
        // every vector cut to the same length: one bounds check per index, not four
        let n = self.n;
        let (y, y_new, err, atol) = (&y[..n], &self.y_new[..n], &self.err[..n], &self.atol[..n]);
        let mut s = 0.0;
        for &i in &self.controlled {
            let w = atol[i] + self.opts.rtol * y[i].abs().max(y_new[i].abs());
            let e = err[i] / w;
            s += e * e;
        }
        for &i in &self.quadratures {
            let w = atol[i] + self.opts.rtol * self.opts.integral_rtol_factor * (y_new[i] - y[i]).abs();
            let e = err[i] / w;
            s += e * e;
        }
        (s / (self.controlled.len() + self.quadratures.len()).max(1) as f64).sqrt()
    }

    fn refresh_jacobian<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, x: &[f64]) {
        self.jac.eval(sys, t, x, &self.f0);
        self.stats.rhs_evals += self.jac.colors();
        self.stats.jacobians += 1;
        self.jac_valid = true;
        self.jac_age = 0;
        self.factored_gh = [f64::NAN; 2];
    }

    /// After a fresh Jacobian (offline: [`Rosenbrock::advance`]): the factors leave out the
    /// entries that were exact zeros in every Jacobian so far, so that they and their fill
    /// cost nothing in the factorisations and solves (a coolant cell's dependence on its
    /// downstream neighbour, declared for reversed flow, is one while the flow runs forward).
    /// The matrices are the same, so are the results up to rounding. An entry that turns
    /// non-zero is taken in for good, with a new analysis of the structure (an allocation:
    /// not in the real-time steps, whose factors keep the whole pattern; after an offline
    /// run they swap its factors back in, [`Rosenbrock::whole_pattern`]).
    fn hold_nonzeros(&mut self) {
        let vals = self.jac.values();
        let grows = match &self.held {
            None => vals.iter().zip(&self.diagonal).any(|(&v, &d)| v == 0.0 && !d),
            Some(h) => h.iter().zip(vals).any(|(&on, &v)| !on && v != 0.0),
        };
        if !grows {
            // the factors hold every non-zero already (allocated once, at the first Jacobian)
            if self.held.is_none() {
                self.held = Some(vec![true; vals.len()]);
            }
            return;
        }
        let prev = self.held.take();
        let held: Vec<bool> = vals
            .iter()
            .zip(&self.diagonal)
            .enumerate()
            .map(|(k, (&v, &d))| d || v != 0.0 || prev.as_ref().is_some_and(|h| h[k]))
            .collect();
        let lu = SparseLu::with_entries(&self.kept, &held);
        let before = std::mem::replace(&mut self.lu, [lu.clone(), lu]);
        if !self.reduced {
            // the factors of the whole pattern, set aside for the other paths
            self.spare = Some(before);
        }
        self.reduced = true;
        self.factored_gh = [f64::NAN; 2];
        self.stats.reanalyses += 1;
        self.held = Some(held);
    }

    /// The factors of the whole pattern back in use (a swap, no allocation) before a path
    /// other than [`Rosenbrock::advance`] loads a Jacobian: those paths do not check the
    /// values for zeros, so their factors must hold every entry.
    #[inline]
    fn whole_pattern(&mut self) {
        if self.reduced {
            let spare = self.spare.as_mut().expect("reduced factors keep the whole ones aside");
            std::mem::swap(&mut self.lu, spare);
            self.reduced = false;
            self.held = None;
            self.factored_gh = [f64::NAN; 2];
        }
    }

    /// Makes I − γhJ the matrix the stages solve with: the slot that holds it already, or
    /// a factorisation into the other slot (the older one, or one without a matrix). The
    /// two matrices are the same to the bit as one factorised anew, so the results do not
    /// depend on which slot a step takes; [`RosStats::reused`] counts the matrices taken
    /// from the other slot.
    fn factor_for(&mut self, gh: f64) -> Result<(), crate::sparse::SingularPivot> {
        let other = 1 - self.slot;
        if gh == self.factored_gh[self.slot] {
            return Ok(());
        }
        self.stats.factorizations += 1;
        if gh == self.factored_gh[other] {
            self.slot = other;
            self.stats.reused += 1;
            return Ok(());
        }
        self.lu[other].load(self.jac.values(), -gh, 1.0);
        if let Err(p) = self.lu[other].factor() {
            // as without the second slot: the next matrix is set up anew whatever its γh
            self.factored_gh = [f64::NAN; 2];
            return Err(p);
        }
        self.factored_gh[other] = gh;
        self.slot = other;
        Ok(())
    }

    /// The stages from (t, x) with step h (f0, ft and the factors set): fills the stage
    /// vectors, y_new and the error vector; returns whether y_new is finite. Each vector is
    /// formed in one pass over its entries, the terms of an entry added in the order of the
    /// stages (as separate passes per term would add them, so the results are the same to
    /// the bit).
    fn stages<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, x: &[f64], h: f64) -> bool {
        let tab = self.tab;
        let gh = tab.gamma * h;
        for i in 0..tab.s {
            let (done, rest) = self.u.split_at_mut(i);
            let ui = &mut rest[0];
            // the terms after f_i: γ_i h f_t, then (c_ij/h) u_j for j < i
            let mut terms: [&[f64]; MAX_STAGES] = [&self.ft; MAX_STAGES];
            let mut coef = [tab.gamma_i[i] * h; MAX_STAGES];
            for (j, uj) in done.iter().enumerate() {
                terms[j + 1] = uj;
                coef[j + 1] = tab.c[i][j] / h;
            }
            if i == 0 {
                ui.copy_from_slice(&self.f0);
            } else {
                // y + Σ_j a_ij u_j
                self.ystage.copy_from_slice(x);
                combine_in_place(&mut self.ystage, &terms[1..=i], &tab.a[i][..i]);
                sys.rhs(t + tab.alpha[i] * h, &self.ystage, ui);
                self.stats.rhs_evals += 1;
            }
            combine_in_place(ui, &terms[..=i], &coef[..=i]);
            // (I/(γh) − J) u = rhs  ⇔  (I − γhJ) u = γh rhs
            self.lu[self.slot].solve(ui);
            for v in ui.iter_mut() {
                *v *= gh;
            }
        }
        let mut m = [0.0; MAX_STAGES];
        let mut d = [0.0; MAX_STAGES];
        for i in 0..tab.s {
            (m[i], d[i]) = (tab.m[i], tab.m[i] - tab.m_hat[i]);
        }
        // y_new = y + Σ m_i u_i, err = Σ (m_i − m̂_i) u_i (from 0, as before)
        let u: [&[f64]; MAX_STAGES] = std::array::from_fn(|i| &self.u[i][..]);
        self.y_new.copy_from_slice(x);
        combine_in_place(&mut self.y_new, &u[..tab.s], &m[..tab.s]);
        self.err.iter_mut().for_each(|e| *e = 0.0);
        combine_in_place(&mut self.err, &u[..tab.s], &d[..tab.s]);
        self.h_used = h;
        self.y_new.iter().all(|v| v.is_finite())
    }

    /// One step of size `h` from (t, x) for real-time use: bounded cost, no allocation, no
    /// failure. The Jacobian is refreshed by pieces: while a refresh is under way (see
    /// [`Rosenbrock::begin_jacobian_refresh`]) each step evaluates one colour of the
    /// finite-difference Jacobian at its own state, and the step after the last colour loads
    /// and factorises I − γhJ; the stages meanwhile use the previous factorisation (a W-method
    /// keeps its order with any matrix). With `with_ft` the model's ∂f/∂t enters the stages
    /// (inputs that vary within the step: a cycle); without, the inputs are held over the
    /// step. Returns whether the step was taken: `false` (and `x` unchanged) when the matrix
    /// was singular (a fresh Jacobian is then started) or the new state not finite; the
    /// caller decides what that means.
    pub fn step_realtime<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
        with_ft: bool,
    ) -> bool {
        self.whole_pattern();
        sys.rhs(t, x, &mut self.f0);
        self.stats.rhs_evals += 1;
        if with_ft {
            sys.time_derivative(t, x, &self.f0, &mut self.ft);
        } else {
            self.ft.iter_mut().for_each(|v| *v = 0.0);
        }
        let gh = self.tab.gamma * h;
        if self.next_color != usize::MAX {
            if self.next_color < self.jac.colors() {
                self.jac.eval_color(sys, self.next_color, t, x, &self.f0);
                self.stats.rhs_evals += 1;
                self.next_color += 1;
                // the Jacobian's values are changing: the other slot's factors are of an
                // older matrix, so a new γh is factorised from the values as they stand (as
                // with one slot), and only the current factors are kept meanwhile
                self.factored_gh[1 - self.slot] = f64::NAN;
            } else {
                // every colour is in: the new matrix
                self.next_color = usize::MAX;
                self.stats.jacobians += 1;
                self.jac_valid = true;
                self.jac_age = 0;
                self.factored_gh = [f64::NAN; 2];
            }
        }
        if self.factor_for(gh).is_err() {
            // no usable matrix: this step is skipped and a fresh Jacobian started
            self.stats.singular += 1;
            self.begin_jacobian_refresh();
            return false;
        }
        let finite = self.stages(sys, t, x, h);
        if finite {
            x.copy_from_slice(&self.y_new);
            self.stats.steps += 1;
            self.jac_age += 1;
        } else {
            self.stats.rejected += 1;
        }
        finite
    }

    /// Starts a piecewise Jacobian refresh for [`Rosenbrock::step_realtime`] (one colour per
    /// step from the next step on); no effect while one is under way.
    pub fn begin_jacobian_refresh(&mut self) {
        if self.next_color == usize::MAX {
            self.next_color = 0;
        }
    }

    /// Whether a piecewise Jacobian refresh is under way.
    pub fn refreshing(&self) -> bool {
        self.next_color != usize::MAX
    }

    /// Evaluates the whole Jacobian at (t, x) and factorises I − γhJ now (setup, outside a
    /// real-time loop).
    pub fn prepare<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, x: &[f64], h: f64) -> Result<(), SolveError> {
        self.whole_pattern();
        sys.rhs(t, x, &mut self.f0);
        self.stats.rhs_evals += 1;
        self.refresh_jacobian(sys, t, x);
        self.next_color = usize::MAX;
        self.factor_for(self.tab.gamma * h).map_err(|p| SolveError::Singular { t, source: p })
    }

    /// One ROS2 step of size `h` from (t, x), without error control (pseudo-transient
    /// continuation, fixed-step use); `fresh_jacobian` re-evaluates J at (t, x) first.
    /// Returns the scaled error estimate of the step.
    pub fn step_fixed<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
        fresh_jacobian: bool,
    ) -> Result<f64, SolveError> {
        self.whole_pattern();
        sys.rhs(t, x, &mut self.f0);
        self.stats.rhs_evals += 1;
        // autonomous use: no f_t (the steady-state and fixed-step users hold their inputs)
        self.ft.iter_mut().for_each(|v| *v = 0.0);
        if fresh_jacobian || !self.jac_valid {
            self.refresh_jacobian(sys, t, x);
        }
        self.factor_for(self.tab.gamma * h).map_err(|p| SolveError::Singular { t, source: p })?;
        self.stages(sys, t, x, h);
        let err = self.error_norm(x);
        x.copy_from_slice(&self.y_new);
        self.stats.steps += 1;
        self.jac_age += 1;
        Ok(err)
    }

    /// Integrates `x` from `t` to `t_end` exactly; `on_step(t_old, x_old, t_new, x_new)` is
    /// called after every accepted step. Returns the new time (= `t_end`).
    pub fn advance<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        x: &mut [f64],
        t_end: f64,
        mut on_step: impl FnMut(f64, &[f64], f64, &[f64]),
    ) -> Result<f64, SolveError> {
        let mut t = t;
        let mut last_err;
        let mut need_f0 = true;
        let mut need_ft = true;
        let mut rejected_here = 0;
        while t < t_end {
            let remaining = t_end - t;
            let h_target = self.h.min(self.opts.h_max);
            let mut h = h_target;
            if h >= remaining * (1.0 - 1e-12) {
                h = remaining;
            } else if 2.0 * h > remaining {
                h = 0.5 * remaining;
            }
            if need_f0 {
                sys.rhs(t, x, &mut self.f0);
                self.stats.rhs_evals += 1;
                need_f0 = false;
            }
            if need_ft {
                // ∂f/∂t within this input interval
                sys.time_derivative(t, x, &self.f0, &mut self.ft);
                self.stats.rhs_evals += 1;
                need_ft = false;
            }
            if !self.jac_valid || self.jac_age >= self.opts.jacobian_max_age {
                self.refresh_jacobian(sys, t, x);
                self.hold_nonzeros();
            }
            if let Err(p) = self.factor_for(self.tab.gamma * h) {
                if h * 0.25 < self.opts.h_min {
                    return Err(SolveError::Singular { t, source: p });
                }
                self.h = h * 0.25;
                continue;
            }
            let finite = self.stages(sys, t, x, h);
            let err = if finite { self.error_norm(x) } else { f64::INFINITY };
            last_err = err;
            if err <= 1.0 {
                self.y_old.copy_from_slice(x);
                x.copy_from_slice(&self.y_new);
                let t_old = t;
                t = if h == remaining { t_end } else { t + h };
                self.stats.steps += 1;
                self.jac_age += 1;
                need_f0 = true;
                rejected_here = 0;
                on_step(t_old, &self.y_old, t, x);
                let fac = if err > 0.0 { (0.9 * err.powf(-1.0 / self.tab.err_order)).clamp(0.2, 4.0) } else { 4.0 };
                self.h = if h < h_target {
                    // shortened to land on t_end: a good step does not shrink the proposal
                    if fac >= 1.0 { h_target.max(h * fac) } else { h * fac }
                } else if (1.0..1.5).contains(&fac) {
                    // keep h, and with it the factorisation, unless the change is worth it
                    h
                } else {
                    h * fac
                };
            } else {
                self.stats.rejected += 1;
                let fac =
                    if err.is_finite() { (0.9 * err.powf(-1.0 / self.tab.err_order)).clamp(0.1, 0.9) } else { 0.25 };
                self.h = h * fac;
                // a W-method tolerates an old Jacobian: re-evaluate it only when a second
                // attempt fails too (or the step failed outright)
                rejected_here += 1;
                if self.jac_age > 0 && (rejected_here >= 2 || !err.is_finite()) {
                    self.jac_valid = false;
                }
                if self.h < self.opts.h_min {
                    return Err(SolveError::StepTooSmall { t, h: self.h, err: last_err });
                }
            }
        }
        Ok(t)
    }
}

/// `out += Σ_j coef[j] · terms[j]` (at most four terms), entry by entry in one pass, the
/// terms added in order (`((out + c_0 t_0) + c_1 t_1) + …`, as one pass per term would add
/// them). Specialised by the number of terms, so each entry stays in a register across its
/// terms. No allocation.
#[inline]
fn combine_in_place(out: &mut [f64], terms: &[&[f64]], coef: &[f64]) {
    let n = out.len();
    match (terms, coef) {
        ([], _) => {}
        ([t0], &[c0, ..]) => {
            for (o, &a) in out.iter_mut().zip(&t0[..n]) {
                *o += c0 * a;
            }
        }
        ([t0, t1], &[c0, c1, ..]) => {
            for ((o, &a), &b) in out.iter_mut().zip(&t0[..n]).zip(&t1[..n]) {
                *o = *o + c0 * a + c1 * b;
            }
        }
        ([t0, t1, t2], &[c0, c1, c2, ..]) => {
            for (((o, &a), &b), &c) in out.iter_mut().zip(&t0[..n]).zip(&t1[..n]).zip(&t2[..n]) {
                *o = *o + c0 * a + c1 * b + c2 * c;
            }
        }
        ([t0, t1, t2, t3], &[c0, c1, c2, c3, ..]) => {
            for ((((o, &a), &b), &c), &d) in out.iter_mut().zip(&t0[..n]).zip(&t1[..n]).zip(&t2[..n]).zip(&t3[..n]) {
                *o = *o + c0 * a + c1 * b + c2 * c + c3 * d;
            }
        }
        _ => {
            for (t, &c) in terms.iter().zip(coef) {
                for (o, &a) in out.iter_mut().zip(&t[..n]) {
                    *o += c * a;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_models::ThermalLadder;
    use evtms_core::system::StateInfo;

    /// A stiff five-mass ladder away from equilibrium, with its integrator.
    fn stiff_ladder() -> (ThermalLadder, Rosenbrock, Vec<f64>) {
        let m = ThermalLadder { capacity: vec![5.0, 1.0, 200.0, 0.5, 30.0], g: 4.0, g0: 2.0, t_env: 300.0 };
        let s = Rosenbrock::new(&m, RosOptions::default());
        (m, s, vec![350.0, 320.0, 310.0, 305.0, 301.0])
    }

    /// Two perfectly mixed cells in series whose flow can reverse (upwind, as the coolant
    /// cells): each cell reads its upstream neighbour only, so the pattern declares both
    /// neighbours and the Jacobian holds an exact zero on the downstream side.
    struct ReversingCells {
        /// 1 / residence time \[1/s\]
        k: f64,
        /// inflow temperature \[K\]
        inflow: f64,
        /// the flow runs from cell 1 to cell 0 (set between intervals)
        reversed: std::cell::Cell<bool>,
    }

    impl OdeSystem for ReversingCells {
        fn len(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            let (k, u) = (self.k, self.inflow);
            if !self.reversed.get() {
                dx[0] = k * (u - x[0]);
                dx[1] = k * (x[0] - x[1]);
            } else {
                dx[1] = k * (u - x[1]);
                dx[0] = k * (x[1] - x[0]);
            }
        }
        fn pattern(&self) -> Pattern {
            let mut p = Pattern::new(2);
            p.add(0, 1);
            p.add(1, 0);
            p
        }
        fn states(&self) -> Vec<StateInfo> {
            vec![StateInfo::new("a", StateKind::Temperature), StateInfo::new("b", StateKind::Temperature)]
        }
    }

    /// The factors leave out the downstream entry while it is zero and take the other one in
    /// when the flow reverses (one new analysis each), and the solution stays the analytic
    /// one of both phases.
    #[test]
    fn exact_zeros_are_left_out_of_the_factors_and_taken_in_when_they_turn_non_zero() {
        let m = ReversingCells { k: 2.0, inflow: 300.0, reversed: false.into() };
        let opts = RosOptions { rtol: 1e-9, atol_scale: 1e-6, jacobian_max_age: 1, ..RosOptions::default() };
        let mut s = Rosenbrock::new(&m, opts);
        let (x0, u, k) = ([340.0, 320.0], 300.0, 2.0);
        let mut x = x0.to_vec();
        s.advance(&m, 0.0, &mut x, 1.0, |_, _, _, _| {}).unwrap();
        assert_eq!(s.stats.reanalyses, 1, "the downstream entry left out");
        assert_eq!(s.held.as_deref(), Some(&[true, false, true, true][..]), "row 0 reads cell 1 nowhere");
        let e = (-k * 1.0f64).exp();
        let a1 = u + (x0[0] - u) * e;
        let b1 = u + e * ((x0[1] - u) + k * (x0[0] - u) * 1.0);
        assert!((x[0] - a1).abs() < 1e-6 && (x[1] - b1).abs() < 1e-6, "{x:?} vs {a1} {b1}");
        m.reversed.set(true);
        s.advance(&m, 1.0, &mut x, 2.0, |_, _, _, _| {}).unwrap();
        assert_eq!(s.stats.reanalyses, 2, "taken in when the flow reversed");
        assert_eq!(s.held.as_deref(), Some(&[true; 4][..]), "once in, never out again");
        let b2 = u + (b1 - u) * e;
        let a2 = u + e * ((a1 - u) + k * (b1 - u) * 1.0);
        assert!((x[0] - a2).abs() < 1e-6 && (x[1] - b2).abs() < 1e-6, "{x:?} vs {a2} {b2}");
    }

    /// A fixed step after an offline run whose factors left an entry out: the step takes the
    /// whole pattern's factors, and so the result of a fresh integrator, to the bit, even
    /// when the entry left out has turned non-zero meanwhile.
    #[test]
    fn a_fixed_step_after_an_offline_run_factorises_the_whole_pattern() {
        let m = ReversingCells { k: 2.0, inflow: 300.0, reversed: false.into() };
        let mut s = Rosenbrock::new(&m, RosOptions { jacobian_max_age: 1, ..RosOptions::default() });
        let mut x = vec![340.0, 320.0];
        s.advance(&m, 0.0, &mut x, 1.0, |_, _, _, _| {}).unwrap();
        assert!(s.reduced, "the downstream entry was left out");
        m.reversed.set(true);
        let mut fresh = Rosenbrock::new(&m, RosOptions::default());
        let mut y = x.clone();
        s.step_fixed(&m, 1.0, &mut x, 5.0, true).unwrap();
        fresh.step_fixed(&m, 1.0, &mut y, 5.0, true).unwrap();
        assert!(!s.reduced && s.held.is_none());
        for (a, b) in x.iter().zip(&y) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
        }
        // and back offline: the zeros are decided anew (now the other neighbour's)
        s.advance(&m, 6.0, &mut x, 7.0, |_, _, _, _| {}).unwrap();
        assert_eq!(s.held.as_deref(), Some(&[true, true, false, true][..]));
    }

    /// Steps of alternating size with one Jacobian: the third step's γh was factorised two
    /// factorisations ago and is now taken from the other slot; its result must be the one
    /// a fresh factorisation of the same matrix gives, to the bit.
    #[test]
    fn a_step_size_met_again_takes_the_kept_factors_with_the_same_result() {
        let (m, mut s, mut x) = stiff_ladder();
        let (h1, h2) = (0.4, 0.2);
        s.step_fixed(&m, 0.0, &mut x, h1, true).unwrap();
        s.step_fixed(&m, h1, &mut x, h2, false).unwrap();
        assert_eq!((s.stats.factorizations, s.stats.reused), (2, 0));
        let mut fresh = s.clone();
        fresh.factored_gh = [f64::NAN; 2];
        let mut y = x.clone();
        s.step_fixed(&m, h1 + h2, &mut x, h1, false).unwrap();
        fresh.step_fixed(&m, h1 + h2, &mut y, h1, false).unwrap();
        assert_eq!((s.stats.factorizations, s.stats.reused), (3, 1), "the γh of the first step was kept");
        assert_eq!((fresh.stats.factorizations, fresh.stats.reused), (3, 0));
        for (a, b) in x.iter().zip(&y) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
        }
        // a third γh replaces the older of the two, and a new Jacobian drops both
        s.step_fixed(&m, 2.0 * h1 + h2, &mut x, 0.1, false).unwrap();
        s.step_fixed(&m, 2.0 * h1 + h2 + 0.1, &mut x, h2, false).unwrap();
        assert_eq!((s.stats.factorizations, s.stats.reused), (5, 1), "h2's factors were replaced by 0.1's");
        s.step_fixed(&m, 2.0 * h1 + 2.0 * h2 + 0.1, &mut x, 0.1, true).unwrap();
        assert_eq!((s.stats.factorizations, s.stats.reused), (6, 1), "a new Jacobian keeps no factors");
    }

    /// While a real-time step refreshes the Jacobian colour by colour, the other slot's
    /// factors are of the older matrix: a γh met again is factorised from the values as they
    /// stand, as with one slot, not taken from the other slot.
    #[test]
    fn no_factors_are_reused_while_the_jacobian_is_refreshed_piecewise() {
        let (m, mut s, mut x) = stiff_ladder();
        let (h1, h2) = (0.01, 0.02);
        let mut t = 0.0;
        // a first Jacobian, then two step sizes met again and again: reused from the other slot
        s.begin_jacobian_refresh();
        while s.refreshing() {
            assert!(s.step_realtime(&m, t, &mut x, h1, false));
            t += h1;
        }
        assert!(s.jac_valid);
        for h in [h1, h2, h1, h2] {
            assert!(s.step_realtime(&m, t, &mut x, h, false));
            t += h;
        }
        let reused = s.stats.reused;
        assert!(reused >= 2, "the two step sizes alternate on kept factors ({reused})");
        s.begin_jacobian_refresh();
        let mut k = 0;
        while s.refreshing() {
            let h = if k % 2 == 0 { h1 } else { h2 };
            assert!(s.step_realtime(&m, t, &mut x, h, false));
            t += h;
            k += 1;
        }
        assert!(k >= 2, "the refresh took several steps ({k})");
        assert_eq!(s.stats.reused, reused, "no factors of the older matrix were taken during the refresh");
    }
}
