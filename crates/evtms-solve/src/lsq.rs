//! Linear least squares, min ‖A c − b‖₂, by nalgebra's SVD (robust to near-collinear
//! columns), for fitting component curves to measured points. Offline only.

use nalgebra::{DMatrix, DVector};

/// A least-squares fit.
#[derive(Debug, Clone, PartialEq)]
pub struct LsqFit {
    /// coefficients
    pub coef: Vec<f64>,
    /// root-mean-square residual, in the unit of b
    pub rms: f64,
    /// largest |residual|
    pub max_abs: f64,
    /// coefficient of determination R² \[-\]
    pub r2: f64,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LsqError {
    /// Fewer points than coefficients.
    #[error("{points} point(s) cannot determine {coefs} coefficients")]
    TooFewPoints {
        /// points
        points: usize,
        /// coefficients
        coefs: usize,
    },
    /// A matrix entry or a right-hand side value is not finite (or overflows when scaled).
    #[error("point {row}: a value is not finite or too large to fit")]
    NotFinite {
        /// 0-based row of the point
        row: usize,
    },
    /// The columns are linearly dependent (the points do not determine the curve).
    #[error("the points do not determine the coefficients (rank {rank} < {coefs})")]
    RankDeficient {
        /// numerical rank
        rank: usize,
        /// coefficients
        coefs: usize,
    },
}

/// Fits `b ≈ Σ_j c_j rows[i][j]`.
pub fn least_squares(rows: &[Vec<f64>], b: &[f64]) -> Result<LsqFit, LsqError> {
    let m = rows.len();
    let n = rows.first().map(Vec::len).unwrap_or(0);
    if m < n || n == 0 {
        return Err(LsqError::TooFewPoints { points: m, coefs: n });
    }
    if let Some(row) =
        (0..m).find(|&i| rows[i].len() != n || !b[i].is_finite() || rows[i].iter().any(|v| !v.is_finite()))
    {
        return Err(LsqError::NotFinite { row });
    }
    // scale columns (and b) for conditioning: by their largest magnitude first, so squares
    // of values near 1e200 do not overflow, then by their norm
    let max_abs = |f: &dyn Fn(usize) -> f64| (0..m).map(f).fold(0.0f64, |a, v| a.max(v.abs()));
    let scale: Vec<f64> = (0..n)
        .map(|j| {
            let big = max_abs(&|i| rows[i][j]);
            if big > 0.0 { big * rows.iter().map(|r| (r[j] / big).powi(2)).sum::<f64>().sqrt() } else { 1.0 }
        })
        .collect();
    let b_scale = match max_abs(&|i| b[i]) {
        0.0 => 1.0,
        m => m,
    };
    let a = DMatrix::from_fn(m, n, |i, j| rows[i][j] / scale[j]);
    let bv = DVector::from_fn(m, |i, _| b[i] / b_scale);
    if a.iter().chain(bv.iter()).any(|v| !v.is_finite()) {
        return Err(LsqError::NotFinite { row: 0 });
    }
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.max();
    if !smax.is_finite() || smax <= 0.0 {
        return Err(LsqError::RankDeficient { rank: 0, coefs: n });
    }
    let rank = svd.singular_values.iter().filter(|s| **s > 1e-12 * smax).count();
    if rank < n {
        return Err(LsqError::RankDeficient { rank, coefs: n });
    }
    let c = svd.solve(&bv, 1e-12 * smax).map_err(|_| LsqError::RankDeficient { rank, coefs: n })?;
    let coef: Vec<f64> = (0..n).map(|j| c[j] * b_scale / scale[j]).collect();
    let res = (&a * &c - &bv) * b_scale;
    if coef.iter().chain(res.iter()).any(|v| !v.is_finite()) {
        return Err(LsqError::NotFinite { row: 0 });
    }
    let mean = b.iter().sum::<f64>() / m as f64;
    let ss_tot: f64 = b.iter().map(|v| (v - mean).powi(2)).sum();
    let ss_res: f64 = res.iter().map(|v| v * v).sum();
    Ok(LsqFit {
        coef,
        rms: (ss_res / m as f64).sqrt(),
        max_abs: res.iter().fold(0.0, |acc: f64, v| acc.max(v.abs())),
        r2: if ss_tot > 0.0 { 1.0 - ss_res / ss_tot } else { 1.0 },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_values_fit_or_fail_without_panic() {
        // values near 1e200: their squares overflow without the scaling
        let rows: Vec<Vec<f64>> = (1..8).map(|i| vec![i as f64 * 1e200, 1.0]).collect();
        let b: Vec<f64> = (1..8).map(|i| 3.0 * i as f64 * 1e200 + 1e200).collect();
        let f = least_squares(&rows, &b).unwrap();
        assert!((f.coef[0] - 3.0).abs() < 1e-9 && (f.coef[1] - 1e200).abs() < 1e191, "{:?}", f.coef);
        let rows = vec![vec![f64::INFINITY, 1.0], vec![1.0, 2.0], vec![3.0, 1.0]];
        assert_eq!(least_squares(&rows, &[1.0, 2.0, 3.0]), Err(LsqError::NotFinite { row: 0 }));
        let rows = vec![vec![0.0, 0.0]; 3];
        assert!(least_squares(&rows, &[1.0, 2.0, 3.0]).is_err());
    }

    #[test]
    fn recovers_exact_coefficients() {
        let rows: Vec<Vec<f64>> = (1..8).map(|i| vec![(i * i) as f64, i as f64]).collect();
        let b: Vec<f64> = (1..8).map(|i| 0.3 * (i * i) as f64 + 2.0 * i as f64).collect();
        let f = least_squares(&rows, &b).unwrap();
        assert!((f.coef[0] - 0.3).abs() < 1e-10 && (f.coef[1] - 2.0).abs() < 1e-10);
        assert!(f.rms < 1e-10 && (f.r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rejects_undetermined_fits() {
        assert!(matches!(least_squares(&[vec![1.0, 2.0]], &[1.0]), Err(LsqError::TooFewPoints { .. })));
        let rows = vec![vec![1.0, 2.0], vec![2.0, 4.0], vec![3.0, 6.0]];
        assert!(matches!(least_squares(&rows, &[1.0, 2.0, 3.0]), Err(LsqError::RankDeficient { .. })));
    }
}
