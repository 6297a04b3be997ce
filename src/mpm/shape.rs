//! Shape functions of the background grid, as tensor products of 1D weights.
//!
//! Positions are taken in cell units relative to the grid origin, `X = (x - x0) / dx`. Each kind
//! returns the first node index of its 1D stencil (`base`, may be -1: the grid has one ghost node
//! layer on each side) and the weights `w[a]` and derivatives `dw[a]` (per cell: multiply by
//! `1/dx` for 1/m) of the nodes `base + a`, `a < N`. Both kinds are partitions of unity
//! (`sum_a w[a] = 1`, `sum_a dw[a] = 0`) and reproduce linear fields exactly
//! (`sum_a (base + a) w[a] = X`, `sum_a (base + a) dw[a] = 1`).

use super::grid::Grid;
use super::simd::Lanes;

/// A 1D shape-function family (the 2D shape is `N_i(x) N_j(y)`), in two forms: [`Shape::eval`]
/// for one point (the reference step, the sort) and [`Shape::coord`] with [`Shape::weights`] for
/// `L::N` points at once (the kernels, `mpm::simd`); the two give the same bits
/// (`lanes_match_the_scalar_form_bitwise`).
///
/// `hw` is the point's half-width along the axis in cell units that GIMP reads ([`HalfWidth`]
/// over lanes, from the points' [`crate::mpm::Particles::half_width_x`] and `_y` by
/// [`Shape::half_width`]; the others ignore it).
pub trait Shape: Copy + Send + Sync + 'static {
    /// Nodes per dimension in the stencil.
    const N: usize;
    /// Linear hats: `dw = [-1, 1]`, so gradients are differences of nodal values.
    const LINEAR: bool = false;
    /// The weights depend on the point's half-width (GIMP); the other shapes read none.
    const HALF_WIDTH: bool = false;
    /// With [`Shape::HALF_WIDTH`]: the kernels load each point's widths from the points' streams
    /// ([`Shape::half_width`]); otherwise every point has the same widths, which the kernels take
    /// as constants (`mpm::points::PView::half_widths`).
    const PER_POINT: bool = false;
    /// The stencil reaches the ghost layer beyond the grid sides, where the basis is boundary
    /// modified ([`Bspline2::fold_edge`]: `mpm::grid_update::fold_edges` before the solve,
    /// `extrapolate_edges` after it); the grid update then writes along whole sides.
    const BOUNDARY_MODIFIED: bool = false;
    /// `(base, w, dw)` at `X` (cell units) of a point of half-width `hw` (cell units, in
    /// `(0, 1/2]`; read by GIMP only); entries `>= N` are zero.
    ///
    /// # Safety
    /// `x` must be finite and in `[-0.5, 2^30]`: the stencil base is found by an unchecked float to
    /// integer truncation. Every material point lies in the grid domain, `0 <= X <= nx`.
    unsafe fn eval(x: f64, hw: f64) -> (i32, [f64; 3], [f64; 3]);
    /// The coordinate whose truncation is `base + 1` (the storage column or row of the stencil's
    /// first node), at `X` (cell units, in the domain).
    fn coord<L: Lanes>(x: L, hw: &HalfWidth<L>) -> L;
    /// `(w, dw)` at `X` (cell units) with the stencil's first node `base` (as `f64`: `trunc(coord) -
    /// 1`), as [`Shape::eval`] computes them.
    fn weights<L: Lanes>(x: L, base: L, hw: &HalfWidth<L>) -> ([L; 3], [L; 3]);
    /// The half-widths of points whose half-widths along the axis are `h` (m) on a grid of
    /// spacing `dx` (m): `l = h / dx` (a division, so that a width of `dx / 4` is `1/4` exactly, as
    /// [`Shape::eval`] takes it from the reference step). Only called when [`Shape::PER_POINT`].
    #[inline(always)]
    fn half_width<L: Lanes>(h: L, dx: L) -> HalfWidth<L> {
        HalfWidth::lanes(h.div(dx))
    }
}

/// GIMP's particle half-width `l` (cell units) over lanes, with the values its weights take from
/// it: a width per point ([`HalfWidth::lanes`], read from the points' half-width streams) or one
/// for every lane ([`HalfWidth::uniform`], [`HalfWidth::splat`]).
#[derive(Copy, Clone)]
pub struct HalfWidth<L> {
    pub l: L,
    l2: L,
    /// `[l, 2l, 4l]`, the divisors of the weights, and their reciprocals (exact for a power of two
    /// `l`: then dividing is multiplying by them, with the same bits: [`GimpExact`]).
    div: [L; 3],
    inv: [L; 3],
    one_minus: L,
    one_plus: L,
}

/// Whether `l` is a power of two (GIMP's divisions by `l`, `2l`, `4l` are then exact products).
pub fn power_of_two(l: f64) -> bool {
    l.is_normal() && l > 0.0 && l.to_bits() & ((1 << 52) - 1) == 0
}

impl<L: Lanes> HalfWidth<L> {
    /// The width `l` (cell units) for every lane.
    #[inline(always)]
    pub fn uniform(l: f64) -> Self {
        Self::splat(l, reciprocals(l))
    }

    /// The width `l` for every lane with its [`reciprocals`], taken once per model, so that a
    /// kernel only broadcasts them.
    #[inline(always)]
    pub fn splat(l: f64, inv: [f64; 3]) -> Self {
        HalfWidth {
            inv: inv.map(L::splat),
            ..Self::lanes(L::splat(l))
        }
    }

    /// No width (a shape that reads none).
    #[inline(always)]
    pub fn none() -> Self {
        Self::lanes(L::splat(0.0))
    }

    /// A width per lane (the reciprocals left at 1: for [`Gimp`], which divides).
    #[inline(always)]
    pub fn lanes(l: L) -> Self {
        let one = L::splat(1.0);
        HalfWidth {
            l,
            l2: l.mul(l),
            div: [l, L::splat(2.0).mul(l), L::splat(4.0).mul(l)],
            inv: [one; 3],
            one_minus: one.sub(l),
            one_plus: one.add(l),
        }
    }
}

/// `[1/l, 1/(2l), 1/(4l)]`, the reciprocals of GIMP's divisors (exact for a power of two `l`).
pub fn reciprocals(l: f64) -> [f64; 3] {
    [1.0 / l, 0.5 / l, 0.25 / l]
}

/// Linear hat functions (the seed's bilinear elements; Sulsky et al. 1995): `N(X) = 1 - |X - i|`
/// on `|X - i| < 1`. C0: the gradient jumps when a point crosses a cell edge (cell-crossing error).
#[derive(Copy, Clone, Debug)]
pub struct Linear;

impl Shape for Linear {
    const N: usize = 2;
    const LINEAR: bool = true;
    #[inline(always)]
    unsafe fn eval(x: f64, _hw: f64) -> (i32, [f64; 3], [f64; 3]) {
        // truncation of x + 1 is floor for x >= -1 (every point lies in the domain, x >= 0) and
        // avoids a libm call
        let i = unsafe { (x + 1.0).to_int_unchecked::<i32>() } - 1;
        let f = x - i as f64;
        (i, [1.0 - f, f, 0.0], [-1.0, 1.0, 0.0])
    }
    #[inline(always)]
    fn coord<L: Lanes>(x: L, _hw: &HalfWidth<L>) -> L {
        x.add(L::splat(1.0))
    }
    #[inline(always)]
    fn weights<L: Lanes>(x: L, base: L, _hw: &HalfWidth<L>) -> ([L; 3], [L; 3]) {
        let (one, zero) = (L::splat(1.0), L::splat(0.0));
        let f = x.sub(base);
        ([one.sub(f), f, zero], [one.neg(), one, zero])
    }
}

/// Quadratic B-spline (C1; Steffen, Kirby & Berzins 2008): with `f = X - base` in [0.5, 1.5),
/// `w = [(1.5 - f)^2 / 2, 3/4 - (f - 1)^2, (f - 0.5)^2 / 2]`. The gradient is continuous, which
/// removes the cell-crossing error of [`Linear`]. At the grid sides the basis is boundary
/// modified ([`Bspline2::fold_edge`]).
#[derive(Copy, Clone, Debug)]
pub struct Bspline2;

impl Shape for Bspline2 {
    const N: usize = 3;
    const BOUNDARY_MODIFIED: bool = true;
    #[inline(always)]
    unsafe fn eval(x: f64, _hw: f64) -> (i32, [f64; 3], [f64; 3]) {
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
    #[inline(always)]
    fn coord<L: Lanes>(x: L, _hw: &HalfWidth<L>) -> L {
        x.add(L::splat(0.5))
    }
    #[inline(always)]
    fn weights<L: Lanes>(x: L, base: L, _hw: &HalfWidth<L>) -> ([L; 3], [L; 3]) {
        let f = x.sub(base);
        let half = L::splat(0.5);
        let (a0, a1, a2) = (L::splat(1.5).sub(f), f.sub(L::splat(1.0)), f.sub(half));
        (
            [
                half.mul(a0).mul(a0),
                L::splat(0.75).sub(a1.mul(a1)),
                half.mul(a2).mul(a2),
            ],
            [a0.neg(), L::splat(-2.0).mul(a1), a2],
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
/// with the point's characteristic function of half-width `l_p` per axis, half the point's
/// initial size (uGIMP: the domain keeps its initial size,
/// [`crate::mpm::Particles::half_width_x`]). With `xi = X - i` and `l = l_p/dx` (cell units, `hw`):
/// `S = 1 - (xi^2 + l^2)/(2l)` for `|xi| < l`, `1 - |xi|` for `l <= |xi| <= 1 - l`,
/// `(1 + l - |xi|)^2/(4l)` for `1 - l < |xi| < 1 + l`. C1 in the point position: the gradient
/// changes continuously when a point crosses a cell edge. `l <= 1/2` (a point of at most a
/// cell: at least one point per cell), so the support spans at most 3 nodes per axis; at
/// `l = 1/2` (one point per cell) `S` is the uniform quadratic B-spline. Any number of points per
/// cell, and regions with different numbers, since the width is the point's.
///
/// Three forms of one shape, the same bits: `PER_POINT` reads each point's widths from the
/// points' streams ([`Gimp`], any widths: regions of different points per cell); otherwise every
/// point has the same width per axis, which the kernels take as constants ([`GimpUniform`]; the
/// model checks its points, `Mpm::gimp_widths`). `EXACT` (with one width): the kernels multiply by
/// the reciprocals of `l`, `2l`, `4l` instead of dividing by them (twelve divisions per axis and
/// point), which gives the same bits when `l` is a power of two ([`power_of_two`]: 1, 4 and 16
/// points per cell; [`GimpExact`]); the scalar [`Shape::eval`] always divides.
#[derive(Copy, Clone, Debug)]
pub struct GimpShape<const EXACT: bool, const PER_POINT: bool>;

/// GIMP with each point's half-widths, dividing by them (any widths).
pub type Gimp = GimpShape<false, true>;
/// GIMP with one half-width per axis for every point, dividing by it.
pub type GimpUniform = GimpShape<false, false>;
/// GIMP with one power-of-two half-width per axis, multiplying by its exact reciprocals (the same
/// bits).
pub type GimpExact = GimpShape<true, false>;

impl<const EXACT: bool, const PER_POINT: bool> GimpShape<EXACT, PER_POINT> {
    /// `x / hw.div[k]`.
    #[inline(always)]
    fn div<L: Lanes>(x: L, hw: &HalfWidth<L>, k: usize) -> L {
        if EXACT {
            x.mul(hw.inv[k])
        } else {
            x.div(hw.div[k])
        }
    }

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

    /// [`Gimp::s`] over lanes: every branch, then the one that holds (the same tests in the same
    /// order, so the same bits).
    #[inline(always)]
    fn s_lanes<L: Lanes>(xi: L, hw: &HalfWidth<L>) -> (L, L) {
        let (one, zero) = (L::splat(1.0), L::splat(0.0));
        let a = xi.abs();
        let below = xi.lt(zero);
        let msg = L::select(below, one, one.neg()); // -sg
        let w1 = one.sub(Self::div(xi.mul(xi).add(hw.l2), hw, 1));
        let d1 = Self::div(xi.neg(), hw, 0);
        let w2 = one.sub(a);
        let r = hw.one_plus.sub(a);
        let w3 = Self::div(r.mul(r), hw, 2);
        let d3 = Self::div(msg.mul(r), hw, 1);
        let (c1, c2, c3) = (a.lt(hw.l), a.le(hw.one_minus), a.lt(hw.one_plus));
        (
            L::select(c1, w1, L::select(c2, w2, L::select(c3, w3, zero))),
            L::select(c1, d1, L::select(c2, msg, L::select(c3, d3, zero))),
        )
    }
}

impl<const EXACT: bool, const PER_POINT: bool> Shape for GimpShape<EXACT, PER_POINT> {
    const N: usize = 3;
    const HALF_WIDTH: bool = true;
    const PER_POINT: bool = PER_POINT;
    #[inline(always)]
    unsafe fn eval(x: f64, l: f64) -> (i32, [f64; 3], [f64; 3]) {
        debug_assert!(l > 0.0 && l <= 0.5, "GIMP half-width {l} cells");
        // floor(x - l) by truncation, valid for x >= l - 1
        let b = unsafe { (x - l + 1.0).to_int_unchecked::<i32>() } - 1;
        let xi = x - b as f64;
        let (w0, d0) = Self::s(xi, l);
        let (w1, d1) = Self::s(xi - 1.0, l);
        let (w2, d2) = Self::s(xi - 2.0, l);
        (b, [w0, w1, w2], [d0, d1, d2])
    }
    #[inline(always)]
    fn coord<L: Lanes>(x: L, hw: &HalfWidth<L>) -> L {
        x.sub(hw.l).add(L::splat(1.0))
    }
    #[inline(always)]
    fn weights<L: Lanes>(x: L, base: L, hw: &HalfWidth<L>) -> ([L; 3], [L; 3]) {
        let xi = x.sub(base);
        let (w0, d0) = Self::s_lanes(xi, hw);
        let (w1, d1) = Self::s_lanes(xi.sub(L::splat(1.0)), hw);
        let (w2, d2) = Self::s_lanes(xi.sub(L::splat(2.0)), hw);
        ([w0, w1, w2], [d0, d1, d2])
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
    use super::super::simd::{Kernel, Simd, dispatch, simd_level};
    use super::*;

    fn check<S: Shape>(hw: f64) {
        for k in 0..1000 {
            let x = 3.0 + k as f64 * 0.001_7;
            let (b, w, dw) = unsafe { S::eval(x, hw) };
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
            let (bp, wp, _) = unsafe { S::eval(x + h, hw) };
            let (bm, wm, _) = unsafe { S::eval(x - h, hw) };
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
        check::<GimpExact>(0.25);
        check::<GimpUniform>(0.3);
    }

    /// `(base, w, dw)` of `xs` through the lanes at one level, as bits.
    struct Eval<S>(Vec<f64>, f64, S);

    impl<S: Shape> Kernel for Eval<S> {
        type Output = Vec<[u64; 7]>;
        #[inline(always)]
        fn run<L: Lanes>(self) -> Self::Output {
            // the kernels' form: the width per lane from a point stream (m) over dx (here 1 m)
            let hw = if S::PER_POINT {
                S::half_width(L::splat(self.1), L::splat(1.0))
            } else if S::HALF_WIDTH {
                HalfWidth::<L>::splat(self.1, reciprocals(self.1))
            } else {
                HalfWidth::<L>::none()
            };
            let xs = &self.0;
            let mut out = Vec::new();
            for c in xs.chunks_exact(L::N) {
                // SAFETY: N values
                let x = unsafe { L::load(c.as_ptr()) };
                let base = S::coord(x, &hw).trunc().sub(L::splat(1.0));
                let (w, dw) = S::weights(x, base, &hw);
                let mut v = [[0.0f64; 8]; 7];
                for (k, q) in [base, w[0], w[1], w[2], dw[0], dw[1], dw[2]]
                    .into_iter()
                    .enumerate()
                {
                    // SAFETY: N <= 8
                    unsafe { q.store(v[k].as_mut_ptr()) };
                }
                for l in 0..L::N {
                    out.push(v.map(|r| r[l].to_bits()));
                }
            }
            out
        }
    }

    fn lanes_match<S: Shape>(s: S, hw: f64) {
        // points on and next to cell edges and centres, and on both sides of GIMP's branch ends
        let mut xs = vec![0.0, 1.0, 7.0, 0.5, 2.5];
        for c in [0.0, 1.0, 3.0, 40.0] {
            for d in [0.0, hw, 0.5, 1.0 - hw, 1.0, 0.25, 0.75] {
                let x: f64 = c + d;
                xs.extend([x, x.next_up(), x.next_down().max(0.0)]);
            }
        }
        let mut u = 0x2545_f491_4f6c_dd1du64;
        while xs.len() % 8 != 0 || xs.len() < 200 {
            u ^= u << 13;
            u ^= u >> 7;
            u ^= u << 17;
            xs.push(50.0 * (u >> 11) as f64 / (1u64 << 53) as f64);
        }
        let want: Vec<[u64; 7]> = xs
            .iter()
            .map(|&x| {
                let (b, w, dw) = unsafe { S::eval(x, hw) };
                let mut r = [(b as f64).to_bits(), 0, 0, 0, 0, 0, 0];
                for a in 0..3 {
                    r[1 + a] = w[a].to_bits();
                    r[4 + a] = dw[a].to_bits();
                }
                r
            })
            .collect();
        for level in [Simd::Off, Simd::Avx2, Simd::Avx512] {
            if level <= simd_level() {
                let got = dispatch(level, Eval(xs.clone(), hw, s));
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(g, w, "{level:?} at x = {:e} (hw {hw})", xs[k]);
                }
            }
        }
    }

    #[test]
    fn lanes_match_the_scalar_form_bitwise() {
        lanes_match(Linear, 0.0);
        lanes_match(Bspline2, 0.0);
        for l in [0.5, 0.25, 1.0 / 6.0, 0.125, 0.1, 0.45, 0.3] {
            lanes_match(GimpShape::<false, true>, l);
            lanes_match(GimpShape::<false, false>, l);
        }
        for q in [1, 2, 4] {
            lanes_match(GimpShape::<true, false>, 0.5 / q as f64);
        }
    }

    /// The boundary-modified basis ([`Bspline2::fold_edge`]) evaluated directly from the uniform
    /// weights: `S_0 = 1 - X`, `S_1 = X` on `[0, 1/2]`, a partition of unity that reproduces
    /// linear fields on `X >= 0`, non-negative, with `S_1(0) = 0`.
    #[test]
    fn the_boundary_modified_bspline_is_a_partition_of_unity_on_the_domain() {
        for k in 0..=400 {
            let x = k as f64 * 0.01; // 0 ..= 4 cells from the side
            let (b, w, dw) = unsafe { Bspline2::eval(x, 0.0) };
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
                let (b, w, dw) = unsafe { Bspline2::eval(x, 0.0) };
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
