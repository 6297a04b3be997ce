//! Shape functions of the background grid, as tensor products of 1D weights.
//!
//! Positions are taken in cell units relative to the grid origin, `X = (x - x0) / dx`. Each kind
//! returns the first node index of its 1D stencil (`base`, may be -1: the grid has one ghost node
//! layer on each side) and the weights `w[a]` and derivatives `dw[a]` (per cell: multiply by
//! `1/dx` for 1/m) of the nodes `base + a`, `a < N`. Both kinds are partitions of unity
//! (`sum_a w[a] = 1`, `sum_a dw[a] = 0`) and reproduce linear fields exactly
//! (`sum_a (base + a) w[a] = X`, `sum_a (base + a) dw[a] = 1`).

/// A 1D shape-function family (the 2D shape is `N_i(x) N_j(y)`).
pub trait Shape: Copy + Send + Sync + 'static {
    /// Nodes per dimension in the stencil.
    const N: usize;
    /// Linear hats: `dw = [-1, 1]`, so gradients are differences of nodal values.
    const LINEAR: bool = false;
    /// `(base, w, dw)` at `X` (cell units); entries `>= N` are zero.
    ///
    /// # Safety
    /// `x` must be finite and in `[-0.5, 2^30]`: the stencil base is found by an unchecked float to
    /// integer truncation. Every material point lies in the grid domain, `0 <= X <= nx`.
    unsafe fn eval(x: f64) -> (i32, [f64; 3], [f64; 3]);
}

/// Linear hat functions (the seed's bilinear elements; Sulsky et al. 1995): `N(X) = 1 - |X - i|`
/// on `|X - i| < 1`. C0: the gradient jumps when a point crosses a cell edge (cell-crossing error).
#[derive(Copy, Clone, Debug)]
pub struct Linear;

impl Shape for Linear {
    const N: usize = 2;
    const LINEAR: bool = true;
    #[inline(always)]
    unsafe fn eval(x: f64) -> (i32, [f64; 3], [f64; 3]) {
        // truncation of x + 1 is floor for x >= -1 (every point lies in the domain, x >= 0) and
        // avoids a libm call
        let i = unsafe { (x + 1.0).to_int_unchecked::<i32>() } - 1;
        let f = x - i as f64;
        (i, [1.0 - f, f, 0.0], [-1.0, 1.0, 0.0])
    }
}

/// Quadratic B-spline (C1; Steffen, Kirby & Berzins 2008): with `f = X - base` in [0.5, 1.5),
/// `w = [(1.5 - f)^2 / 2, 3/4 - (f - 1)^2, (f - 0.5)^2 / 2]`. The gradient is continuous, which
/// removes the cell-crossing error of [`Linear`].
#[derive(Copy, Clone, Debug)]
pub struct Bspline2;

impl Shape for Bspline2 {
    const N: usize = 3;
    #[inline(always)]
    unsafe fn eval(x: f64) -> (i32, [f64; 3], [f64; 3]) {
        // floor(x - 0.5) by truncation, valid for x >= -0.5
        let b = unsafe { (x + 0.5).to_int_unchecked::<i32>() } - 1;
        let f = x - b as f64;
        let (a0, a1, a2) = (1.5 - f, f - 1.0, f - 0.5);
        (
            b,
            [0.5 * a0 * a0, 0.75 - a1 * a1, 0.5 * a2 * a2],
            [-a0, -2.0 * a1, a2],
        )
    }
}

/// Uniform GIMP (Bardenhagen & Kober 2004): the linear hat convolved with a particle
/// characteristic function of half-width `lp = dx / (2 Q)`, the size of a point at `Q x Q` points per
/// cell (`Q = 2`, 4 points per cell: `lp = dx/4`), kept fixed over the run. With `xi = X - i` (cell
/// units) and `l = lp/dx = 1/(2Q)`:
/// `S = 1 - (xi^2 + l^2)/(2l)` for `|xi| < l`, `1 - |xi|` for `l <= |xi| <= 1 - l`,
/// `(1 + l - |xi|)^2/(4l)` for `1 - l < |xi| < 1 + l`. C1 in the point position: the gradient
/// changes continuously when a point crosses a cell edge. The support is at most 3 nodes per axis
/// (`l <= 1/2`). A scene with GIMP needs the same points per cell in every region ([`GIMP_SIDES`]).
#[derive(Copy, Clone, Debug)]
pub struct GimpN<const Q: usize>;

/// GIMP at 4 points per cell (`lp = dx/4`).
pub type Gimp = GimpN<2>;

/// Points per cell per axis for which GIMP is built (1, 4, 9 or 16 points per cell).
pub const GIMP_SIDES: [usize; 4] = [1, 2, 3, 4];

impl<const Q: usize> GimpN<Q> {
    /// Particle half-width in cell units, `1/(2Q)`.
    pub const L: f64 = 0.5 / Q as f64;
    #[inline(always)]
    fn s(xi: f64) -> (f64, f64) {
        let l = Self::L;
        let a = xi.abs();
        let sg = if xi < 0.0 { -1.0 } else { 1.0 };
        if a < l {
            (1.0 - (xi * xi + l * l) / (2.0 * l), -xi / l)
        } else if a <= 1.0 - l {
            (1.0 - a, -sg)
        } else if a < 1.0 + l {
            let r = 1.0 + l - a;
            (r * r / (4.0 * l), -sg * r / (2.0 * l))
        } else {
            (0.0, 0.0)
        }
    }
}

impl<const Q: usize> Shape for GimpN<Q> {
    const N: usize = 3;
    #[inline(always)]
    unsafe fn eval(x: f64) -> (i32, [f64; 3], [f64; 3]) {
        // floor(x - l) by truncation, valid for x >= l - 1
        let b = unsafe { (x - Self::L + 1.0).to_int_unchecked::<i32>() } - 1;
        let xi = x - b as f64;
        let (w0, d0) = Self::s(xi);
        let (w1, d1) = Self::s(xi - 1.0);
        let (w2, d2) = Self::s(xi - 2.0);
        (b, [w0, w1, w2], [d0, d1, d2])
    }
}

/// The shape-function kind a scene selects.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    Linear,
    Gimp,
    Bspline2,
}

impl ShapeKind {
    pub const NAMES: &'static [&'static str] = &["linear", "gimp", "bspline2"];
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "linear" => Some(ShapeKind::Linear),
            "gimp" => Some(ShapeKind::Gimp),
            "bspline2" | "quadratic" => Some(ShapeKind::Bspline2),
            _ => None,
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            ShapeKind::Linear => "linear",
            ShapeKind::Gimp => "gimp",
            ShapeKind::Bspline2 => "bspline2",
        }
    }
    /// Nodes per dimension of the stencil.
    pub fn width(&self) -> usize {
        match self {
            ShapeKind::Linear => Linear::N,
            ShapeKind::Gimp => Gimp::N,
            ShapeKind::Bspline2 => Bspline2::N,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<S: Shape>() {
        for k in 0..1000 {
            let x = 3.0 + k as f64 * 0.001_7;
            let (b, w, dw) = unsafe { S::eval(x) };
            let (mut sw, mut sdw, mut sx, mut sdx) = (0.0, 0.0, 0.0, 0.0);
            for a in 0..S::N {
                assert!(w[a] >= 0.0);
                sw += w[a];
                sdw += dw[a];
                sx += (b + a as i32) as f64 * w[a];
                sdx += (b + a as i32) as f64 * dw[a];
            }
            for a in S::N..3 {
                assert_eq!(w[a], 0.0);
            }
            assert!(
                (sw - 1.0).abs() < 1e-14 && sdw.abs() < 1e-14,
                "partition of unity at {x}"
            );
            assert!(
                (sx - x).abs() < 1e-12 && (sdx - 1.0).abs() < 1e-12,
                "linear reproduction at {x}"
            );
            // derivative is the derivative of the weights (central difference)
            let h = 1e-6;
            let (bp, wp, _) = unsafe { S::eval(x + h) };
            let (bm, wm, _) = unsafe { S::eval(x - h) };
            if bp == b && bm == b {
                for a in 0..S::N {
                    assert!(((wp[a] - wm[a]) / (2.0 * h) - dw[a]).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn partition_of_unity_and_linear_reproduction() {
        check::<Linear>();
        check::<Bspline2>();
        check::<Gimp>();
        check::<GimpN<1>>();
        check::<GimpN<3>>();
        check::<GimpN<4>>();
    }
}
