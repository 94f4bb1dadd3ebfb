//! Interpolation tables: 1-D piecewise linear and 2-D bilinear grids, clamped at the edges.
//!
//! Tables are validated once when built (monotonic axes, finite values); lookups are
//! allocation-free and infallible so they can be used inside right-hand sides.

use thiserror::Error;

/// Why a table was refused.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TableError {
    /// An axis has fewer than two points.
    #[error("axis `{axis}` needs at least 2 points, found {found}")]
    TooShort {
        /// axis name
        axis: String,
        /// number of points found
        found: usize,
    },
    /// An axis has more points than a table look-up indexes.
    #[error("axis `{axis}` has {found} points, at most {MAX_AXIS_POINTS} are allowed")]
    TooLong {
        /// axis name
        axis: String,
        /// number of points found
        found: usize,
    },
    /// Axis values are not strictly increasing.
    #[error("axis `{axis}` is not strictly increasing at index {index} ({prev} then {next})")]
    NotIncreasing {
        /// axis name
        axis: String,
        /// index of the offending point
        index: usize,
        /// previous value
        prev: f64,
        /// offending value
        next: f64,
    },
    /// Two neighbouring axis points too close (or too far apart) for the width of their cell
    /// and its inverse to be finite, non-zero numbers: a look-up could not place a value in it.
    #[error(
        "axis `{axis}`: the cell from {prev} to {next} (index {index}) is too narrow or too wide to interpolate in"
    )]
    CellWidth {
        /// axis name
        axis: String,
        /// index of the cell's upper point
        index: usize,
        /// lower point
        prev: f64,
        /// upper point
        next: f64,
    },
    /// Value array does not match the axes.
    #[error("table has {found} values, expected {expected} ({rows} × {cols})")]
    Shape {
        /// values found
        found: usize,
        /// values expected
        expected: usize,
        /// rows (first axis)
        rows: usize,
        /// columns (second axis)
        cols: usize,
    },
    /// A value is not finite or out of its admissible range.
    #[error("value at row {row}, column {col} is {value}: {reason}")]
    BadValue {
        /// row index
        row: usize,
        /// column index
        col: usize,
        /// the value
        value: f64,
        /// what is wrong
        reason: String,
    },
}

/// Most points an axis may have (the look-ups index cells and buckets with 32 bits).
pub const MAX_AXIS_POINTS: usize = 1 << 24;

fn check_axis(name: &str, axis: &[f64]) -> Result<(), TableError> {
    if axis.len() < 2 {
        return Err(TableError::TooShort { axis: name.to_string(), found: axis.len() });
    }
    if axis.len() > MAX_AXIS_POINTS {
        return Err(TableError::TooLong { axis: name.to_string(), found: axis.len() });
    }
    for i in 1..axis.len() {
        if !axis[i].is_finite() || !axis[i - 1].is_finite() || axis[i] <= axis[i - 1] {
            return Err(TableError::NotIncreasing {
                axis: name.to_string(),
                index: i,
                prev: axis[i - 1],
                next: axis[i],
            });
        }
        // the look-ups multiply by 1 / width (a subnormal width has an infinite inverse)
        let w = axis[i] - axis[i - 1];
        if !w.is_finite() || !(1.0 / w).is_normal() {
            return Err(TableError::CellWidth { axis: name.to_string(), index: i, prev: axis[i - 1], next: axis[i] });
        }
    }
    Ok(())
}

/// Where a value falls on an [`Axis`]: the cell `[axis[i], axis[i+1]]` and the fraction
/// within it, clamped to the edges. Located once where several look-ups share the value (the
/// vehicle speed of every surface table, a radiator's face velocity in all its cells), then
/// passed to [`Grid2::eval_at`], which interpolates exactly as [`Grid2::eval`] does.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisPos {
    i: usize,
    f: f64,
}

/// A validated axis; equally spaced axes are located in O(1), others through a bucket index
/// (a uniform map from x to the few cells it may fall in) and a short binary search.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    v: Vec<f64>,
    /// (first value, 1 / spacing) when equally spaced
    uniform: Option<(f64, f64)>,
    /// 1 / bucket width of the bucket index (non-uniform axes)
    bucket_inv: f64,
    /// first cell of each bucket (the cell holding the bucket's lower edge); one extra entry
    bucket_first: Vec<u32>,
    /// 1 / (v[i+1] − v[i]) of each cell (non-uniform axes): the fraction within a cell by a
    /// multiplication (a division per look-up was a tenth of the look-ups' time)
    inv_width: Vec<f64>,
    /// n − 1 as a float: where a uniform axis's scaled position leaves the last cell
    last_cell_end: f64,
}

/// Buckets per axis point of non-uniform axes.
const BUCKETS_PER_POINT: usize = 4;

impl Axis {
    /// Builds an axis named `name` (for the error) from strictly increasing points.
    pub fn new(name: &str, v: Vec<f64>) -> Result<Self, TableError> {
        check_axis(name, &v)?;
        let n = v.len();
        let dx = (v[n - 1] - v[0]) / (n - 1) as f64;
        let uniform = v
            .iter()
            .enumerate()
            .all(|(i, &x)| (x - (v[0] + dx * i as f64)).abs() <= 1e-9 * dx)
            .then(|| (v[0], 1.0 / dx));
        let (mut bucket_inv, mut bucket_first, mut inv_width) = (0.0, Vec::new(), Vec::new());
        if uniform.is_none() {
            let nb = BUCKETS_PER_POINT * n;
            bucket_inv = nb as f64 / (v[n - 1] - v[0]);
            bucket_first = (0..=nb)
                .map(|b| {
                    let x = v[0] + b as f64 / bucket_inv;
                    locate(&v, x).0 as u32
                })
                .collect();
            inv_width = v.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        }
        let last_cell_end = (n - 1) as f64;
        Ok(Self { v, uniform, bucket_inv, bucket_first, inv_width, last_cell_end })
    }
    /// Its points.
    pub fn values(&self) -> &[f64] {
        &self.v
    }
    /// Where `x` falls on it (clamped; NaN: the first point).
    #[inline(always)]
    pub fn position(&self, x: f64) -> AxisPos {
        let (i, f) = self.locate(x);
        AxisPos { i, f }
    }
    #[inline(always)]
    fn locate(&self, x: f64) -> (usize, f64) {
        match self.uniform {
            Some((x0, inv)) => {
                let n = self.v.len();
                let u = (x - x0) * inv;
                // also catches NaN: clamp to the first cell
                if u.is_nan() || u <= 0.0 {
                    return (0, 0.0);
                }
                // at or past the last point: the last cell's end (what `min(n − 2)` and
                // `min(1)` gave); below it 0 < u < n − 1 < 2²⁴, so the conversion is exact
                // truncation and needs none of `as`'s saturation (a few instructions a look-up)
                if u >= self.last_cell_end {
                    return (n - 2, 1.0);
                }
                // SAFETY: u is finite (not NaN, below n − 1) and 0 < u < 2²⁴ ≤ u32::MAX
                let i = unsafe { u.to_int_unchecked::<u32>() } as usize;
                (i, u - i as f64)
            }
            None => {
                let n = self.v.len();
                let u = (x - self.v[0]) * self.bucket_inv;
                if u.is_nan() || u <= 0.0 {
                    return (0, 0.0);
                }
                if x >= self.v[n - 1] {
                    return (n - 2, 1.0);
                }
                // 0 < u ≤ bucket count (< 2³²): exact truncation without the saturation
                // SAFETY: u is finite (x is below the last point, not NaN) and
                // 0 < u ≤ 4 · 2²⁴ < u32::MAX
                let b = (unsafe { u.to_int_unchecked::<u32>() } as usize).min(self.bucket_first.len() - 2);
                // the cell lies between the first cells of this bucket and of the next
                let (mut lo, mut hi) = (self.bucket_first[b] as usize, self.bucket_first[b + 1] as usize + 1);
                while hi - lo > 1 {
                    let mid = (lo + hi) / 2;
                    if self.v[mid] <= x {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                (lo, (x - self.v[lo]) * self.inv_width[lo])
            }
        }
    }
}

/// Index `i` of the cell `[axis[i], axis[i+1]]` holding `x` and the fraction within it,
/// clamped to the table edges.
#[inline]
pub fn locate(axis: &[f64], x: f64) -> (usize, f64) {
    let n = axis.len();
    if x <= axis[0] {
        return (0, 0.0);
    }
    if x >= axis[n - 1] {
        return (n - 2, 1.0);
    }
    // binary search for the last index with axis[i] <= x
    let mut lo = 0;
    let mut hi = n - 1;
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if axis[mid] <= x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let f = (x - axis[lo]) / (axis[lo + 1] - axis[lo]);
    (lo, f)
}

/// Piecewise-linear function y(x), clamped outside the axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1 {
    x: Axis,
    y: Vec<f64>,
}

impl Table1 {
    /// Builds a table; `x` strictly increasing, `y` finite and of the same length.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, TableError> {
        let x = Axis::new("x", x)?;
        if y.len() != x.v.len() {
            return Err(TableError::Shape { found: y.len(), expected: x.v.len(), rows: x.v.len(), cols: 1 });
        }
        for (i, v) in y.iter().enumerate() {
            if !v.is_finite() {
                return Err(TableError::BadValue { row: i, col: 0, value: *v, reason: "not finite".into() });
            }
        }
        Ok(Self { x, y })
    }
    /// Value at `x` (linear inside, clamped outside).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, f) = self.x.locate(x);
        self.y[i] + f * (self.y[i + 1] - self.y[i])
    }
    /// Axis points.
    pub fn x(&self) -> &[f64] {
        &self.x.v
    }
    /// Values.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

/// Bilinear table z(x, y) on a rectangular grid, clamped at the edges.
/// Values are stored row-major: `z[i * ny + j]` is z(x_i, y_j), shared between clones (an
/// efficiency map is hundreds of kilobytes, and every run's model holds a copy of its
/// vehicle's).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid2 {
    x: Axis,
    y: Axis,
    z: std::sync::Arc<[f64]>,
}

impl Grid2 {
    /// Builds a grid; both axes strictly increasing, `z.len() == x.len() * y.len()`, all finite.
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: Vec<f64>) -> Result<Self, TableError> {
        Self::with_axis_names(x, y, z, "x", "y")
    }
    /// As [`Grid2::new`], with axis names for the error messages.
    pub fn with_axis_names(
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<f64>,
        x_name: &str,
        y_name: &str,
    ) -> Result<Self, TableError> {
        let x = Axis::new(x_name, x)?;
        let y = Axis::new(y_name, y)?;
        let expected = x.v.len() * y.v.len();
        if z.len() != expected {
            return Err(TableError::Shape { found: z.len(), expected, rows: x.v.len(), cols: y.v.len() });
        }
        for (k, v) in z.iter().enumerate() {
            if !v.is_finite() {
                return Err(TableError::BadValue {
                    row: k / y.v.len(),
                    col: k % y.v.len(),
                    value: *v,
                    reason: "not finite".into(),
                });
            }
        }
        Ok(Self { x, y, z: z.into() })
    }
    /// Checks every value against `ok`, naming the first offender.
    pub fn check_values(&self, ok: impl Fn(f64) -> bool, reason: &str) -> Result<(), TableError> {
        let ny = self.y.v.len();
        for (k, v) in self.z.iter().enumerate() {
            if !ok(*v) {
                return Err(TableError::BadValue { row: k / ny, col: k % ny, value: *v, reason: reason.into() });
            }
        }
        Ok(())
    }
    /// Value at (x, y), bilinear inside, clamped outside.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.eval_at(self.x.position(x), y)
    }
    /// The first axis (its [`Axis::position`] of a value feeds [`Grid2::eval_at`]).
    #[inline]
    pub fn x_axis(&self) -> &Axis {
        &self.x
    }
    /// [`Grid2::eval`] at the first-axis position `px` of x, located on this grid's first
    /// axis or one equal to it (the same arithmetic: bit for bit `eval(x, y)`).
    #[inline(always)]
    pub fn eval_at(&self, px: AxisPos, y: f64) -> f64 {
        let (i, fx) = (px.i, px.f);
        debug_assert!(i + 1 < self.x.v.len(), "an axis position from a longer axis");
        let (j, fy) = self.y.locate(y);
        let ny = self.y.v.len();
        let k = i * ny + j;
        // two-element slices: one bounds check per row pair instead of one per corner
        let (r0, r1) = (&self.z[k..k + 2], &self.z[k + ny..k + ny + 2]);
        let (z00, z01, z10, z11) = (r0[0], r0[1], r1[0], r1[1]);
        let a = z00 + fy * (z01 - z00);
        let b = z10 + fy * (z11 - z10);
        a + fx * (b - a)
    }
    /// First axis.
    pub fn x(&self) -> &[f64] {
        &self.x.v
    }
    /// Second axis.
    pub fn y(&self) -> &[f64] {
        &self.y.v
    }
    /// Values, row-major.
    pub fn z(&self) -> &[f64] {
        &self.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_interpolates_and_clamps() {
        let t = Table1::new(vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 6.0]).unwrap();
        assert_eq!(t.eval(-1.0), 0.0);
        assert_eq!(t.eval(0.5), 1.0);
        assert_eq!(t.eval(2.0), 4.0);
        assert_eq!(t.eval(10.0), 6.0);
    }

    #[test]
    fn grid2_reproduces_bilinear_functions_exactly() {
        let x = vec![0.0, 1.0, 2.5];
        let y = vec![-1.0, 0.0, 4.0];
        let f = |x: f64, y: f64| 1.0 + 2.0 * x - 3.0 * y + 0.5 * x * y;
        let z: Vec<f64> = x.iter().flat_map(|&xi| y.iter().map(move |&yj| f(xi, yj))).collect();
        let g = Grid2::new(x, y, z).unwrap();
        for &(a, b) in &[(0.3, -0.2), (1.7, 3.1), (2.4, 0.0)] {
            assert!((g.eval(a, b) - f(a, b)).abs() < 1e-12);
        }
        // clamped
        assert!((g.eval(5.0, 10.0) - f(2.5, 4.0)).abs() < 1e-12);
    }

    #[test]
    fn uniform_and_general_axes_agree() {
        let u = Axis::new("u", vec![0.0, 0.5, 1.0, 1.5]).unwrap();
        assert!(u.uniform.is_some());
        for &x in &[-1.0, 0.0, 0.2, 0.5, 0.99, 1.0, 1.2, 1.5, 2.0] {
            let (i, f) = u.locate(x);
            let (j, g) = locate(&u.v, x);
            assert_eq!(i, j, "{x}");
            assert!((f - g).abs() < 1e-12, "{x}");
        }
        assert!(Axis::new("n", vec![0.0, 0.5, 2.0]).unwrap().uniform.is_none());
        // a strongly non-uniform (geometric) axis: the bucket index agrees with binary search
        let g: Vec<f64> = std::iter::once(0.0).chain((0..40).map(|i| 1.3f64.powi(i))).collect();
        let a = Axis::new("g", g.clone()).unwrap();
        for k in 0..5000 {
            let x = -1.0 + (k as f64 * 0.7548776662) % 1.0 * 1.3f64.powi(40);
            let x = if k % 3 == 0 { x * 1e-4 } else { x };
            let (i, f) = a.locate(x);
            let (j, h) = locate(&g, x);
            assert_eq!(i, j, "{x}");
            assert!((f - h).abs() < 1e-12, "{x}");
        }
    }

    #[test]
    fn grid2_rejects_bad_axes_and_shapes() {
        assert!(matches!(Grid2::new(vec![0.0], vec![0.0, 1.0], vec![0.0, 0.0]), Err(TableError::TooShort { .. })));
        // cells a look-up cannot divide: a subnormal width (infinite inverse), an infinite one
        for axis in [vec![0.0, 1e-320, 1.0], vec![-1e308, 1e308]] {
            assert!(matches!(
                Table1::new(axis.clone(), vec![0.0; axis.len()]),
                Err(TableError::CellWidth { index: 1, .. })
            ));
        }
        assert!(Table1::new(vec![0.0, 1e-300, 1.0], vec![0.0; 3]).is_ok(), "narrow but normal");
        assert!(matches!(
            Grid2::new(vec![0.0, 0.0], vec![0.0, 1.0], vec![0.0; 4]),
            Err(TableError::NotIncreasing { .. })
        ));
        assert!(matches!(Grid2::new(vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0; 3]), Err(TableError::Shape { .. })));
        assert!(matches!(
            Grid2::new(vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0, f64::NAN, 0.0, 0.0]),
            Err(TableError::BadValue { .. })
        ));
        let long: Vec<f64> = (0..=MAX_AXIS_POINTS).map(|i| i as f64).collect();
        let y = vec![0.0; long.len()];
        assert!(matches!(Table1::new(long, y), Err(TableError::TooLong { .. })));
    }

    #[test]
    fn a_located_first_axis_interpolates_bit_for_bit_as_eval() {
        // a non-uniform first axis (bucket index) and a uniform second one
        let x = vec![0.0, 0.3, 1.0, 2.5, 7.0];
        let y = vec![-1.0, 0.0, 1.0, 2.0];
        let z: Vec<f64> = (0..x.len() * y.len()).map(|k| ((k * 37) % 11) as f64 * 0.37 - 1.1).collect();
        let g = Grid2::new(x.clone(), y, z.clone()).unwrap();
        let h = Grid2::new(x, vec![0.0, 5.0, 9.0, 10.0], z).unwrap();
        assert_eq!(g.x_axis(), h.x_axis());
        for k in 0..400 {
            let (a, b) = (-1.0 + k as f64 * 0.0213, -1.5 + (k as f64 * 0.618) % 4.0);
            let p = g.x_axis().position(a);
            assert_eq!(g.eval_at(p, b).to_bits(), g.eval(a, b).to_bits(), "{a} {b}");
            assert_eq!(h.eval_at(p, 3.0 * b).to_bits(), h.eval(a, 3.0 * b).to_bits(), "{a} {b}");
        }
    }

    #[test]
    fn the_last_cell_ends_at_the_last_point() {
        // the uniform look-up's exit for u ≥ n − 1 and its fraction just below it
        let t = Table1::new(vec![0.0, 1.0, 2.0, 3.0], vec![0.0, 10.0, 30.0, 60.0]).unwrap();
        assert_eq!(t.eval(3.0), 60.0);
        assert_eq!(t.eval(1e300), 60.0);
        assert_eq!(t.eval(2.5), 45.0);
        assert_eq!(t.eval(f64::NAN), 0.0);
    }
}
