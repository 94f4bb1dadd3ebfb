//! Sparse LU factorisation with a fixed pattern, for the Newton matrices `I − γhJ`.
//!
//! The pattern is analysed once: a minimum-degree ordering of the symmetrised pattern, then
//! the symbolic fill of an LU factorisation without pivoting. The numeric factorisation and
//! the solves then run on preallocated arrays: no allocation, a fixed operation count, so the
//! cost per step is bounded (as real time requires).
//!
//! Why by hand: the matrices here are small (10–300 states), very sparse, and must be
//! refactorised inside real-time steps without allocating. General sparse LU crates pivot
//! dynamically and allocate; dense LU costs O(n³). No pivoting is safe for these matrices:
//! `I − γhJ` of the thermal network is an M-matrix, and the hydraulic saddle structure
//! (flows and node pressures) gives positive Schur complements; a pivot that is not finite
//! or that vanishes is reported and the step is retried with a smaller step size.

use evtms_core::system::Pattern;
use std::collections::BTreeSet;

/// A numerically singular pivot.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("singular or non-finite pivot at elimination step {step} (state {state})")]
pub struct SingularPivot {
    /// elimination step
    pub step: usize,
    /// original state index
    pub state: usize,
}

/// LU factors of a sparse matrix with the structure of a [`Pattern`] (plus fill).
#[derive(Debug, Clone)]
pub struct SparseLu {
    n: usize,
    /// perm[k] = original index eliminated at step k
    perm: Vec<usize>,
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
    /// `cols` as u32, for the solves
    cols32: Vec<u32>,
    diag: Vec<usize>,
    vals: Vec<f64>,
    /// 1 / pivot of each row (solves multiply)
    inv_diag: Vec<f64>,
    work: Vec<f64>,
    /// for each entry of the source pattern (row-major), its position in `vals`
    map: Vec<usize>,
    /// the positions in `vals` no entry of the source pattern maps to (the fill, and
    /// diagonal entries outside the pattern): [`SparseLu::load`] zeroes only these
    fill: Vec<usize>,
    /// positions of the diagonal entries in `vals`, by original index
    diag_orig: Vec<usize>,
    /// the strictly lower factor L for the forward solve: its rows with entries, in
    /// elimination order, rows and columns by original index
    lower: Triangle,
    /// the strictly upper factor U for the back substitution: its rows with entries, last
    /// row first, rows and columns by original index
    upper: Triangle,
    /// rows without entries in U, by original index (their back substitution is a division
    /// by the pivot)
    upper_free: Vec<u32>,
    /// 1 / pivot by original index (the solves')
    inv_pivot: Vec<f64>,
}

/// One triangular factor (L or U without the diagonal) as flat arrays in the order a solve
/// reads them: row `rows[r].0`'s entries end at `rows[r].1` and start where the previous
/// row's end; `vals` is copied from the factorisation's `vals` (positions `src`). Rows and
/// columns are original indices (the elimination's mapped back through its ordering), so a
/// solve works on the right-hand side in place, without permuting it there and back.
#[derive(Debug, Clone, Default)]
struct Triangle {
    /// (row, end of its entries)
    rows: Vec<(u32, u32)>,
    /// column of each entry
    cols: Vec<u32>,
    /// value of each entry
    vals: Vec<f64>,
    /// position of each entry in the factorisation's `vals`
    src: Vec<u32>,
}

impl Triangle {
    /// The entries at `positions(i)` (in `vals` of the factorisation, columns `cols`) of the
    /// rows `order` that have any, rows and columns mapped to original indices by `perm`.
    fn new(
        order: impl Iterator<Item = usize>,
        positions: impl Fn(usize) -> std::ops::Range<usize>,
        cols: &[u32],
        perm: &[usize],
    ) -> Self {
        let mut t = Triangle::default();
        for i in order {
            let r = positions(i);
            if r.is_empty() {
                continue;
            }
            for p in r {
                t.cols.push(perm[cols[p] as usize] as u32);
                t.src.push(p as u32);
            }
            t.rows.push((perm[i] as u32, t.cols.len() as u32));
        }
        t.vals = vec![0.0; t.cols.len()];
        t
    }
    /// Copies its values from the factorisation's `vals`.
    fn gather(&mut self, vals: &[f64]) {
        for (v, &p) in self.vals.iter_mut().zip(&self.src) {
            *v = vals[p as usize];
        }
    }
}

fn min_degree_order(p: &Pattern) -> Vec<usize> {
    let n = p.len();
    let mut adj: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
    for i in 0..n {
        for &j in p.row(i) {
            if i != j {
                adj[i].insert(j);
                adj[j].insert(i);
            }
        }
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    for _ in 0..n {
        let v = (0..n).filter(|&v| !done[v]).min_by_key(|&v| (adj[v].len(), v)).expect("node left");
        let nb: Vec<usize> = adj[v].iter().copied().collect();
        for &a in &nb {
            adj[a].remove(&v);
            for &b in &nb {
                if a != b {
                    adj[a].insert(b);
                }
            }
        }
        adj[v].clear();
        done[v] = true;
        order.push(v);
    }
    order
}

impl SparseLu {
    /// Analyses `pattern` (ordering and symbolic fill); values start at zero.
    pub fn new(pattern: &Pattern) -> Self {
        Self::with_entries(pattern, &vec![true; pattern.nnz()])
    }

    /// As [`SparseLu::new`] with only the entries of `pattern` that `keep` flags (one flag
    /// per entry, row-major) in the ordering, the fill and the factors; [`SparseLu::load`]
    /// still takes the values of all of `pattern` and leaves the others out. For a matrix
    /// known to be zero there (the factors are then those of the whole matrix, up to
    /// rounding), or an approximation of it. The diagonal is always in the factors, its
    /// values loaded, whatever its flag.
    pub fn with_entries(pattern: &Pattern, keep: &[bool]) -> Self {
        assert_eq!(keep.len(), pattern.nnz(), "one flag per entry");
        let n = pattern.len();
        // the entries the factors hold, and each entry's flag by (row, column)
        let mut sub = Pattern::new(n);
        let mut held = Vec::with_capacity(keep.len());
        let mut k = 0;
        for r in 0..n {
            for &c in pattern.row(r) {
                held.push(keep[k] || r == c);
                if held[k] {
                    sub.add(r, c);
                }
                k += 1;
            }
        }
        let perm = min_degree_order(&sub);
        let mut iperm = vec![0; n];
        for (k, &o) in perm.iter().enumerate() {
            iperm[o] = k;
        }
        // symbolic factorisation of the permuted matrix, row by row
        let mut u_pat: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut row_ptr = vec![0];
        let mut cols = Vec::new();
        let mut diag = Vec::with_capacity(n);
        for i in 0..n {
            let mut row: BTreeSet<usize> = sub.row(perm[i]).iter().map(|&c| iperm[c]).collect();
            row.insert(i);
            let mut start = 0;
            while let Some(&k) = row.range(start..i).next() {
                for &j in &u_pat[k] {
                    row.insert(j);
                }
                start = k + 1;
            }
            for &c in &row {
                if c == i {
                    diag.push(cols.len());
                }
                cols.push(c);
            }
            row_ptr.push(cols.len());
            u_pat[i] = row.range(i + 1..).copied().collect();
        }
        let find = |r: usize, c: usize, row_ptr: &[usize], cols: &[usize]| -> usize {
            let s = &cols[row_ptr[r]..row_ptr[r + 1]];
            row_ptr[r] + s.binary_search(&c).expect("entry in filled pattern")
        };
        let nnz = cols.len();
        // the map over all of `pattern`: an entry left out goes to the slot past the factors
        // (written by `load`, read by nothing), so that `load` stays one pass without a branch
        let mut map = Vec::with_capacity(pattern.nnz());
        let mut k = 0;
        for r in 0..n {
            for &c in pattern.row(r) {
                map.push(if held[k] { find(iperm[r], iperm[c], &row_ptr, &cols) } else { nnz });
                k += 1;
            }
        }
        let diag_orig = (0..n).map(|o| diag[iperm[o]]).collect();
        assert!(n < u32::MAX as usize && nnz < u32::MAX as usize, "dimension");
        let mut mapped = vec![false; nnz];
        for &p in map.iter().filter(|&&p| p < nnz) {
            assert!(!mapped[p], "a pattern entry twice");
            mapped[p] = true;
        }
        let fill = (0..nnz).filter(|&p| !mapped[p]).collect();
        let cols32: Vec<u32> = cols.iter().map(|&c| c as u32).collect();
        let lower = Triangle::new(0..n, |i| row_ptr[i]..diag[i], &cols32, &perm);
        let upper = Triangle::new((0..n).rev(), |i| diag[i] + 1..row_ptr[i + 1], &cols32, &perm);
        let upper_free = (0..n).filter(|&i| diag[i] + 1 == row_ptr[i + 1]).map(|i| perm[i] as u32).collect();
        Self {
            n,
            perm,
            row_ptr,
            cols,
            cols32,
            diag,
            vals: vec![0.0; nnz + 1],
            inv_diag: vec![0.0; n],
            work: vec![0.0; n],
            map,
            fill,
            diag_orig,
            lower,
            upper,
            upper_free,
            inv_pivot: vec![0.0; n],
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Stored entries of the factors (pattern plus fill).
    pub fn factor_nnz(&self) -> usize {
        self.cols.len()
    }

    /// Multiply–adds of one numeric factorisation (fixed by the pattern).
    pub fn factor_flops(&self) -> usize {
        let mut f = 0;
        for i in 0..self.n {
            for p in self.row_ptr[i]..self.diag[i] {
                let k = self.cols[p];
                f += 1 + self.row_ptr[k + 1] - self.diag[k] - 1;
            }
        }
        f
    }

    /// Loads `diag_shift · I + scale · J`, where `jac` holds the values of the source pattern
    /// in row-major order.
    pub fn load(&mut self, jac: &[f64], scale: f64, diag_shift: f64) {
        // every position is written: the pattern's entries, and zero at the others
        for &p in &self.fill {
            self.vals[p] = 0.0;
        }
        for (&p, &j) in self.map.iter().zip(jac) {
            self.vals[p] = scale * j;
        }
        for &d in &self.diag_orig {
            self.vals[d] += diag_shift;
        }
    }

    /// Factorises in place (no pivoting). On a singular pivot the solves keep the factors of
    /// the last successful factorisation.
    pub fn factor(&mut self) -> Result<(), SingularPivot> {
        let (rp, cols, diag) = (&self.row_ptr, &self.cols32, &self.diag);
        let vals = &mut self.vals;
        let w = &mut self.work;
        // `vals` ends with the slot of the entries left out (`with_entries`)
        debug_assert!(cols.iter().all(|&c| (c as usize) < self.n) && vals.len() == rp[self.n] + 1);
        for i in 0..self.n {
            let (a, b, d) = (rp[i], rp[i + 1], diag[i]);
            // SAFETY: the symbolic factorisation built `rp`, `diag` and `cols` so that every
            // position lies in `vals` and every column index below `n` (asserted above).
            unsafe {
                for p in a..b {
                    *w.get_unchecked_mut(*cols.get_unchecked(p) as usize) = *vals.get_unchecked(p);
                }
                for p in a..d {
                    let k = *cols.get_unchecked(p) as usize;
                    let lik = *w.get_unchecked(k) * *self.inv_diag.get_unchecked(k);
                    *w.get_unchecked_mut(k) = lik;
                    for q in *diag.get_unchecked(k) + 1..*rp.get_unchecked(k + 1) {
                        *w.get_unchecked_mut(*cols.get_unchecked(q) as usize) -= lik * *vals.get_unchecked(q);
                    }
                }
                for p in a..b {
                    let c = *cols.get_unchecked(p) as usize;
                    *vals.get_unchecked_mut(p) = *w.get_unchecked(c);
                    *w.get_unchecked_mut(c) = 0.0;
                }
            }
            let piv = vals[d];
            if !piv.is_finite() || piv.abs() < 1e-300 {
                return Err(SingularPivot { step: i, state: self.perm[i] });
            }
            self.inv_diag[i] = 1.0 / piv;
        }
        self.lower.gather(&self.vals);
        self.upper.gather(&self.vals);
        for (&o, &d) in self.perm.iter().zip(&self.inv_diag) {
            self.inv_pivot[o] = d;
        }
        Ok(())
    }

    /// Solves `A x = b` in place (`b` becomes `x`) with the current factors: forward
    /// substitution over the rows of L with entries in elimination order, the rows without
    /// entries in U divided by their pivots (they depend on no other), back substitution over
    /// the others from the last row up. The factors hold original indices, so `b` itself is
    /// the working vector (what `P b`, a solve of the permuted factors and `Pᵀ y` compute,
    /// operation for operation). Each row subtracts its entries in column order, as a
    /// row-by-row solve of the whole CSR factors would.
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = self.n;
        assert_eq!(b.len(), n, "right-hand side length");
        let (lo, up, inv) = (&self.lower, &self.upper, &self.inv_pivot);
        debug_assert!(lo.rows.last().is_none_or(|r| r.1 as usize == lo.vals.len()));
        debug_assert!(up.rows.last().is_none_or(|r| r.1 as usize == up.vals.len()));
        debug_assert_eq!(inv.len(), n);
        // SAFETY: the symbolic factorisation built every row and column index below `n`
        // (original indices: `perm` is a permutation of 0..n), every row's end within its
        // triangle's arrays (increasing, the last at their length); `b` and `inv` have
        // length n (asserted).
        unsafe {
            let mut p = 0;
            for &(i, end) in &lo.rows {
                let (i, end) = (i as usize, end as usize);
                let mut s = *b.get_unchecked(i);
                while p < end {
                    s -= *lo.vals.get_unchecked(p) * *b.get_unchecked(*lo.cols.get_unchecked(p) as usize);
                    p += 1;
                }
                *b.get_unchecked_mut(i) = s;
            }
            for &i in &self.upper_free {
                let i = i as usize;
                *b.get_unchecked_mut(i) *= *inv.get_unchecked(i);
            }
            let mut p = 0;
            for &(i, end) in &up.rows {
                let (i, end) = (i as usize, end as usize);
                let mut s = *b.get_unchecked(i);
                while p < end {
                    s -= *up.vals.get_unchecked(p) * *b.get_unchecked(*up.cols.get_unchecked(p) as usize);
                    p += 1;
                }
                *b.get_unchecked_mut(i) = s * *inv.get_unchecked(i);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_mul(n: usize, pat: &Pattern, vals: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; n];
        let mut p = 0;
        for r in 0..n {
            for &c in pat.row(r) {
                y[r] += vals[p] * x[c];
                p += 1;
            }
        }
        y
    }

    #[test]
    fn entries_left_out_are_zeros_of_the_matrix_or_an_approximation_of_it() {
        // a ring in both directions with a spoke: the backward ring entries carry zeros
        let n = 8;
        let mut pat = Pattern::new(n);
        for i in 0..n {
            pat.add(i, (i + 1) % n);
            pat.add(i, (i + n - 1) % n);
            pat.add(i, 0);
        }
        let backward = |r: usize, c: usize| c == (r + n - 1) % n && c != 0;
        let (mut vals, mut keep) = (Vec::new(), Vec::new());
        for r in 0..n {
            for &c in pat.row(r) {
                let zero = backward(r, c);
                vals.push(if r == c {
                    6.0 + r as f64
                } else if zero {
                    0.0
                } else {
                    -1.0 - 0.1 * (r + c) as f64
                });
                keep.push(!zero);
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos() + 2.0).collect();
        // factors of `loaded` solve the matrix `vals` for x
        let solves = |lu: &mut SparseLu, loaded: &[f64]| {
            lu.load(loaded, 1.0, 0.0);
            lu.factor().unwrap();
            let mut b = dense_mul(n, &pat, &vals, &x);
            lu.solve(&mut b);
            (0..n).all(|i| (b[i] - x[i]).abs() < 1e-13)
        };
        let mut full = SparseLu::new(&pat);
        let mut part = SparseLu::with_entries(&pat, &keep);
        assert!(part.factor_nnz() < full.factor_nnz(), "{} vs {}", part.factor_nnz(), full.factor_nnz());
        assert!(solves(&mut full, &vals) && solves(&mut part, &vals));
        // the diagonal is loaded whatever its flag (each load replaces the last)
        let mut k = 0;
        let mut no_diag = keep.clone();
        for r in 0..n {
            for &c in pat.row(r) {
                no_diag[k] &= r != c;
                k += 1;
            }
        }
        let mut d = SparseLu::with_entries(&pat, &no_diag);
        assert!((0..3).all(|_| solves(&mut d, &vals)), "a diagonal left out by its flag");
        // a value left out that is not zero: the factors are of the matrix without it (the
        // value goes nowhere), so they solve that matrix and not the full one
        let k = vals.iter().position(|&v| v == 0.0).unwrap();
        let mut with = vals.clone();
        with[k] = 0.5;
        assert!(solves(&mut part, &with), "the value left out changed the factors");
        assert!(!solves(&mut full, &with), "the full factors take it in");
    }

    #[test]
    fn solves_a_nonsymmetric_sparse_system() {
        // an arrow + cycle pattern with fill
        let n = 7;
        let mut pat = Pattern::new(n);
        for i in 0..n {
            pat.add(i, (i + 1) % n);
            pat.add(0, i);
            pat.add(i, 0);
        }
        let mut vals = Vec::new();
        for r in 0..n {
            for &c in pat.row(r) {
                vals.push(if r == c { 10.0 + r as f64 } else { 1.0 + 0.1 * (r * 7 + c) as f64 });
            }
        }
        let mut lu = SparseLu::new(&pat);
        lu.load(&vals, 1.0, 0.0);
        lu.factor().unwrap();
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 1.0).collect();
        let mut b = dense_mul(n, &pat, &vals, &x);
        lu.solve(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{i}: {} vs {}", b[i], x[i]);
        }
        assert!(lu.factor_flops() > 0);
    }

    #[test]
    fn solves_with_rows_that_have_no_lower_or_no_upper_entries() {
        // a tridiagonal chain, a 2 × 2 block, lone diagonal entries and one row coupling the
        // chain's end to a lone state: rows with only L, only U, neither and both
        let n = 12;
        let mut pat = Pattern::new(n);
        for i in 0..n {
            pat.add(i, i);
        }
        for i in 0..5 {
            pat.add(i, i + 1);
            pat.add(i + 1, i);
        }
        pat.add(7, 8);
        pat.add(8, 7);
        pat.add(5, 10);
        pat.add(11, 3);
        let mut vals = Vec::new();
        for r in 0..n {
            for &c in pat.row(r) {
                vals.push(if r == c { 4.0 + 0.3 * r as f64 } else { -1.0 + 0.05 * (r + 2 * c) as f64 });
            }
        }
        let mut lu = SparseLu::new(&pat);
        assert!(lu.lower.rows.len() < n && lu.upper.rows.len() < n && !lu.upper_free.is_empty());
        lu.load(&vals, 1.0, 0.0);
        lu.factor().unwrap();
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).cos() - 0.2).collect();
        for _ in 0..2 {
            // twice: the solve leaves nothing behind that changes the next one
            let mut b = dense_mul(n, &pat, &vals, &x);
            lu.solve(&mut b);
            for i in 0..n {
                assert!((b[i] - x[i]).abs() < 1e-13, "{i}: {} vs {}", b[i], x[i]);
            }
        }
        // loaded again with a scale and a shift: diag_shift · I + scale · A
        lu.load(&vals, 2.0, 1.0);
        lu.factor().unwrap();
        let mut b = dense_mul(n, &pat, &vals, &x);
        for (bi, xi) in b.iter_mut().zip(&x) {
            *bi = 2.0 * *bi + xi;
        }
        lu.solve(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-13, "{i}: {} vs {}", b[i], x[i]);
        }
    }

    #[test]
    fn reports_a_singular_pivot() {
        let mut pat = Pattern::new(2);
        pat.add(0, 1);
        pat.add(1, 0);
        let mut lu = SparseLu::new(&pat);
        // [[1, 1], [1, 1]] is singular
        lu.load(&[1.0, 1.0, 1.0, 1.0], 1.0, 0.0);
        assert!(lu.factor().is_err());
    }
}
