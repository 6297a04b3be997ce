//! Shape functions of the background grid, as tensor products of 1D weights.
//!
//! Positions are taken in cell units relative to the grid origin, `X = (x - x0) / dx`. Each kind
//! returns the first node index of its 1D stencil (`base`, may be -1: the grid has one ghost node
//! layer on each side) and the weights `w[a]` and derivatives `dw[a]` (per cell: multiply by
//! `1/dx` for 1/m) of the nodes `base + a`, `a < N`. Both kinds are partitions of unity
//! (`sum_a w[a] = 1`, `sum_a dw[a] = 0`) and reproduce linear fields exactly
//! (`sum_a (base + a) w[a] = X`, `sum_a (base + a) dw[a] = 1`).

use super::grid::Grid;

/// A 1D shape-function family (the 2D shape is `N_i(x) N_j(y)`).
pub trait Shape: Copy + Send + Sync + 'static {
    /// Nodes per dimension in the stencil.
    const N: usize;
    /// Linear hats: `dw = [-1, 1]`, so gradients are differences of nodal values.
    const LINEAR: bool = false;
    /// The weights depend on the point's half-width (GIMP): the kernels read the points'
    /// `half_width` stream and pass it to [`Shape::eval_l`]; the other shapes ignore it.
    const HALF_WIDTH: bool = false;
    /// `(base, w, dw)` at `X` (cell units) of a point of half-width `l` (cell units, in
    /// `(0, 1/2]`; read by GIMP only); entries `>= N` are zero.
    ///
    /// # Safety
    /// `x` must be finite and in `[-0.5, 2^30]`: the stencil base is found by an unchecked float to
    /// integer truncation. Every material point lies in the grid domain, `0 <= X <= nx`.
    unsafe fn eval_l(x: f64, l: f64) -> (i32, [f64; 3], [f64; 3]);
    /// [`Shape::eval_l`] of a shape without a half-width ([`Linear`], [`Bspline2`]).
    ///
    /// # Safety
    /// As [`Shape::eval_l`].
    #[inline(always)]
    unsafe fn eval(x: f64) -> (i32, [f64; 3], [f64; 3]) {
        unsafe { Self::eval_l(x, 0.0) }
    }
}

/// Linear hat functions (the seed's bilinear elements; Sulsky et al. 1995): `N(X) = 1 - |X - i|`
/// on `|X - i| < 1`. C0: the gradient jumps when a point crosses a cell edge (cell-crossing error).
#[derive(Copy, Clone, Debug)]
pub struct Linear;

impl Shape for Linear {
    const N: usize = 2;
    const LINEAR: bool = true;
    #[inline(always)]
    unsafe fn eval_l(x: f64, _l: f64) -> (i32, [f64; 3], [f64; 3]) {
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
    unsafe fn eval_l(x: f64, _l: f64) -> (i32, [f64; 3], [f64; 3]) {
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

impl Bspline2 {
    /// Boundary modification (Steffen, Kirby & Berzins 2008), applied to nodal sums. The
    /// uniform spline of the ghost node `-1` reaches beyond a grid side; on the domain `X >= 0`
    /// the modified basis replaces the three functions of the slots `(-1, 0, 1)` by
    /// `S_-1 = 0`, `S_0 = N_0 + 2 N_-1` (`1 - X` on `[0, 1/2]`: the side's node interpolates the
    /// field there) and `S_1 = N_1 - N_-1` (`X` on `[0, 1/2]`), each non-negative, the set still a
    /// partition of unity that reproduces linear fields (and the same at the far side). Every
    /// nodal sum of the P2G is linear in the basis (`q_k = sum_p N_k(x_p) q_p`: mass, momentum,
    /// area, internal force), so the sums of the modified basis follow from those of the uniform
    /// one: `(q_-1, q_0, q_1) -> (0, q_0 + 2 q_-1, q_1 - q_-1)`. Trial and test functions are
    /// then the same: the side node's equation is that of a function that is 1 on the side and
    /// the next node's that of one that vanishes there, as Galerkin requires for a condition
    /// held at the side node. Returns the new `(q_0, q_1)`; the ghost's sum becomes 0.
    #[inline(always)]
    pub fn fold_edge(ghost: f64, edge: f64, inner: f64) -> (f64, f64) {
        (edge + 2.0 * ghost, inner - ghost)
    }

    /// The coefficient of the ghost's uniform spline that, with the side and next node's
    /// coefficients `c_0, c_1` of the modified basis, reproduces the modified field with the
    /// uniform weights: `sum_k c_k S_k = c_0 N_0 + c_1 N_1 + (2 c_0 - c_1) N_-1`, so the G2P
    /// reads the nodes with the uniform stencil, unchanged.
    #[inline(always)]
    pub fn ghost_coefficient(edge: f64, inner: f64) -> f64 {
        2.0 * edge - inner
    }

    /// Calls `f(ghost, edge, inner)` with the storage indices of the slots `(-1, 0, 1)` of every
    /// side, along every node line across it (the ghost lines included): first the left and
    /// right sides on every row, then the bottom and top sides on every column. Folding in this
    /// order applies the 2D tensor product of the 1D modification (the corners included), and so
    /// does the ghost extrapolation.
    pub fn for_each_edge(grid: &Grid, mut f: impl FnMut(usize, usize, usize)) {
        let (nx, ny) = (grid.nx as i32, grid.ny as i32);
        for j in -1..=ny + 1 {
            f(grid.index(-1, j), grid.index(0, j), grid.index(1, j));
            f(
                grid.index(nx + 1, j),
                grid.index(nx, j),
                grid.index(nx - 1, j),
            );
        }
        for i in -1..=nx + 1 {
            f(grid.index(i, -1), grid.index(i, 0), grid.index(i, 1));
            f(
                grid.index(i, ny + 1),
                grid.index(i, ny),
                grid.index(i, ny - 1),
            );
        }
    }
}

/// GIMP (Bardenhagen & Kober 2004) with each point's own half-width: the linear hat convolved
/// with the point's characteristic function of half-width `l_p` per axis, the half of the point's
/// initial size (uGIMP: the domain keeps its initial size, [`crate::mpm::Particles::half_width`]).
/// With `xi = X - i` and `l = l_p/dx` (cell units):
/// `S = 1 - (xi^2 + l^2)/(2l)` for `|xi| < l`, `1 - |xi|` for `l <= |xi| <= 1 - l`,
/// `(1 + l - |xi|)^2/(4l)` for `1 - l < |xi| < 1 + l`. C1 in the point position: the gradient
/// changes continuously when a point crosses a cell edge. `l <= 1/2` (a point of at most a
/// cell: at least one point per cell), so the support spans at most 3 nodes per axis; at
/// `l = 1/2` (one point per cell) `S` is the uniform quadratic B-spline. Any number of points per
/// cell, and regions with different numbers, since the width is the point's.
#[derive(Copy, Clone, Debug)]
pub struct Gimp;

impl Gimp {
    #[inline(always)]
    fn s(xi: f64, l: f64) -> (f64, f64) {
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

impl Shape for Gimp {
    const N: usize = 3;
    const HALF_WIDTH: bool = true;
    #[inline(always)]
    unsafe fn eval_l(x: f64, l: f64) -> (i32, [f64; 3], [f64; 3]) {
        debug_assert!(l > 0.0 && l <= 0.5, "GIMP half-width {l} cells");
        // floor(x - l) by truncation, valid for x >= l - 1
        let b = unsafe { (x - l + 1.0).to_int_unchecked::<i32>() } - 1;
        let xi = x - b as f64;
        let (w0, d0) = Self::s(xi, l);
        let (w1, d1) = Self::s(xi - 1.0, l);
        let (w2, d2) = Self::s(xi - 2.0, l);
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

    fn check<S: Shape>(l: f64) {
        for k in 0..1000 {
            let x = 3.0 + k as f64 * 0.001_7;
            let (b, w, dw) = unsafe { S::eval_l(x, l) };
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
            let (bp, wp, _) = unsafe { S::eval_l(x + h, l) };
            let (bm, wm, _) = unsafe { S::eval_l(x - h, l) };
            if bp == b && bm == b {
                for a in 0..S::N {
                    assert!(((wp[a] - wm[a]) / (2.0 * h) - dw[a]).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn partition_of_unity_and_linear_reproduction() {
        check::<Linear>(0.0);
        check::<Bspline2>(0.0);
        for l in [0.5, 0.25, 1.0 / 6.0, 0.125, 0.1, 0.3, 0.45] {
            check::<Gimp>(l);
        }
    }

    /// The boundary-modified basis ([`Bspline2::fold_edge`]) evaluated directly from the uniform
    /// weights: `S_0 = 1 - X`, `S_1 = X` on `[0, 1/2]`, a partition of unity that reproduces
    /// linear fields on `X >= 0`, non-negative, with `S_1(0) = 0`.
    #[test]
    fn the_boundary_modified_bspline_is_a_partition_of_unity_on_the_domain() {
        for k in 0..=400 {
            let x = k as f64 * 0.01; // 0 ..= 4 cells from the side
            let (b, w, dw) = unsafe { Bspline2::eval(x) };
            let mut n = [[0.0; 2]; 7]; // slots -1 ..= 5
            for a in 0..3 {
                n[(b + 1) as usize + a] = [w[a], dw[a]];
            }
            let (w0, w1) = Bspline2::fold_edge(n[0][0], n[1][0], n[2][0]);
            let (d0, d1) = Bspline2::fold_edge(n[0][1], n[1][1], n[2][1]);
            let (ws, ds) = ([w0, w1], [d0, d1]);
            let (mut sw, mut sx, mut sd, mut sdx) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..6 {
                let (wi, di) = if i < 2 {
                    (ws[i], ds[i])
                } else {
                    (n[i + 1][0], n[i + 1][1])
                };
                assert!(wi >= -1e-15, "S_{i}({x}) = {wi}");
                sw += wi;
                sd += di;
                sx += i as f64 * wi;
                sdx += i as f64 * di;
            }
            assert!((sw - 1.0).abs() < 1e-14 && sd.abs() < 1e-13, "unity at {x}");
            assert!(
                (sx - x).abs() < 1e-13 && (sdx - 1.0).abs() < 1e-13,
                "linear at {x}"
            );
            if x <= 0.5 {
                assert!(
                    (w0 - (1.0 - x)).abs() < 1e-14 && (w1 - x).abs() < 1e-14,
                    "at {x}"
                );
            }
            // the ghost coefficient reproduces the modified field with the uniform weights
            let c = [0.3, -1.7, 2.2];
            let field: f64 =
                w0 * c[0] + w1 * c[1] + (2..6).map(|i| n[i + 1][0] * c[2] * i as f64).sum::<f64>();
            let uniform = n[0][0] * Bspline2::ghost_coefficient(c[0], c[1])
                + n[1][0] * c[0]
                + n[2][0] * c[1]
                + (2..6).map(|i| n[i + 1][0] * c[2] * i as f64).sum::<f64>();
            assert!((field - uniform).abs() < 1e-13, "ghost coefficient at {x}");
        }
    }

    /// A 1D reduction of calc 1 with nu = 0 (a column on a shore at `X = 0`, free at `L`, body
    /// force `-beta`, exact `sigma = beta (y - L)`), solved statically with the MPM's particle
    /// quadrature (`K c = F`, `K = sum_p E V S'(y_p) S'(y_p)^T`, `F = -sum_p beta V S(y_p)`) in the
    /// boundary-modified basis, the shore node held: exact to round-off at one point per cell
    /// (points on the knots), and at 4 and 9 points per cell converging at order 1.5, the order
    /// of the layer of a cell at the shore (and, at 4, at the free edge) where the first half-cell's
    /// linear field and the particle quadrature leave an error of O(dx).
    #[test]
    fn a_1d_static_column_converges_at_order_one_and_a_half() {
        let solve1d = |ncell: usize, q: usize| -> f64 {
            let (l, beta, e) = (50e3, 0.02575, 1e6);
            let dx = l / ncell as f64;
            let v = dx / q as f64;
            // dofs: slots 1 ..= ncell + 1 (slot 0 held, the ghost folded away)
            let n = ncell + 1;
            let mut k = vec![vec![0.0; n]; n];
            let mut f = vec![0.0; n];
            let basis = |x: f64| {
                let (b, w, dw) = unsafe { Bspline2::eval(x) };
                let mut s = vec![(0.0, 0.0); ncell + 4]; // slots -1 ..= ncell + 2
                for a in 0..3 {
                    s[(b + 1) as usize + a] = (w[a], dw[a]);
                }
                let (w0, w1) = Bspline2::fold_edge(s[0].0, s[1].0, s[2].0);
                let (d0, d1) = Bspline2::fold_edge(s[0].1, s[1].1, s[2].1);
                s[1] = (w0, d0);
                s[2] = (w1, d1);
                s
            };
            let pts: Vec<f64> = (0..ncell * q)
                .map(|i| (i as f64 + 0.5) / q as f64)
                .collect();
            for &x in &pts {
                let s = basis(x);
                for i in 0..n {
                    let (wi, di) = s[i + 2];
                    f[i] -= beta * v * wi;
                    for j in 0..n {
                        k[i][j] += e * v * di * s[j + 2].1 / (dx * dx);
                    }
                }
            }
            // a node no point reaches (the one beyond the free edge at 1 ppc) is not a dof
            for i in 0..n {
                if k[i][i] == 0.0 {
                    k[i][i] = 1.0;
                }
            }
            // Gaussian elimination (K is symmetric positive definite)
            for c in 0..n {
                for r in c + 1..n {
                    let m = k[r][c] / k[c][c];
                    if m != 0.0 {
                        for j in c..n {
                            k[r][j] -= m * k[c][j];
                        }
                        f[r] -= m * f[c];
                    }
                }
            }
            let mut u = vec![0.0; n];
            for r in (0..n).rev() {
                u[r] = (f[r] - (r + 1..n).map(|j| k[r][j] * u[j]).sum::<f64>()) / k[r][r];
            }
            let (mut e2, mut r2) = (0.0, 0.0);
            for &x in &pts {
                let s = basis(x);
                let sig = e * (0..n).map(|i| u[i] * s[i + 2].1).sum::<f64>() / dx;
                let exact = beta * (x * dx - l);
                e2 += (sig - exact).powi(2);
                r2 += exact * exact;
            }
            (e2 / r2).sqrt()
        };
        for ncell in [10, 20] {
            assert!(solve1d(ncell, 1) < 1e-10, "1 ppc: {}", solve1d(ncell, 1));
        }
        for q in [2, 3] {
            let (e1, e2) = (solve1d(20, q), solve1d(40, q));
            let order = (e1 / e2).log2();
            assert!(
                e1 < 0.004 && (order - 1.5).abs() < 0.02,
                "{q}: {e1} {e2} order {order}"
            );
        }
    }
}
