//! Shape functions of the background grid, as tensor products of 1D weights.
//!
//! Positions are taken in cell units relative to the grid origin, `X = (x - x0) / dx`. Each kind
//! returns the first node index of its 1D stencil (`base`, may be -1: the grid has one ghost node
//! layer on each side) and the weights `w[a]` and derivatives `dw[a]` (per cell: multiply by
//! `1/dx` for 1/m) of the nodes `base + a`, `a < N`. Both kinds are partitions of unity
//! (`sum_a w[a] = 1`, `sum_a dw[a] = 0`) and reproduce linear fields exactly
//! (`sum_a (base + a) w[a] = X`, `sum_a (base + a) dw[a] = 1`).

use super::simd::Lanes;

/// A 1D shape-function family (the 2D shape is `N_i(x) N_j(y)`), in two forms: [`Shape::eval`]
/// for one point (the reference step, the sort) and [`Shape::coord`] with [`Shape::weights`] for
/// `L::N` points at once (the kernels, `mpm::simd`); the two give the same bits
/// (`lanes_match_the_scalar_form_bitwise`).
///
/// `hw` is the particle half-width in cell units that GIMP reads ([`HalfWidth`] over lanes; the
/// others ignore it).
pub trait Shape: Copy + Send + Sync + 'static {
    /// Nodes per dimension in the stencil.
    const N: usize;
    /// Linear hats: `dw = [-1, 1]`, so gradients are differences of nodal values.
    const LINEAR: bool = false;
    /// The stencil reaches the ghost layer, whose velocities the walls then set
    /// (`mpm::grid_update::mirror_ghosts`); the grid update then writes along whole walls.
    const MIRRORS_GHOSTS: bool = false;
    /// `(base, w, dw)` at `X` (cell units); entries `>= N` are zero.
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
}

/// GIMP's particle half-width `l` (cell units) over lanes, with the values its weights take from
/// it. `uniform`: one width for every point (today's `1 / (2 sqrt(ppc))`); `lanes`: a width per
/// point (read from a point stream).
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
        HalfWidth {
            inv: [L::splat(1.0 / l), L::splat(0.5 / l), L::splat(0.25 / l)],
            ..Self::lanes(L::splat(l))
        }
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
/// removes the cell-crossing error of [`Linear`].
#[derive(Copy, Clone, Debug)]
pub struct Bspline2;

impl Shape for Bspline2 {
    const N: usize = 3;
    const MIRRORS_GHOSTS: bool = true;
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

/// Uniform GIMP (Bardenhagen & Kober 2004): the linear hat convolved with a particle
/// characteristic function of half-width `lp` (m), `l = lp/dx` in cell units (`hw`): at `Q x Q`
/// points per cell `lp = dx / (2 Q)` (`Q = 2`, 4 points per cell: `l = 1/4`,
/// [`SolverConfig::gimp_half_width`](super::SolverConfig::gimp_half_width)). With `xi = X - i`:
/// `S = 1 - (xi^2 + l^2)/(2l)` for `|xi| < l`, `1 - |xi|` for `l <= |xi| <= 1 - l`,
/// `(1 + l - |xi|)^2/(4l)` for `1 - l < |xi| < 1 + l`. C1 in the point position: the gradient
/// changes continuously when a point crosses a cell edge. The support is at most 3 nodes per axis
/// (`l <= 1/2`). A scene with GIMP needs the same points per cell in every region ([`GIMP_SIDES`]).
///
/// `EXACT`: the kernels multiply by the reciprocals of `l`, `2l`, `4l` instead of dividing, which
/// gives the same bits when `l` is a power of two ([`power_of_two`]: 1, 4 and 16 points per cell;
/// [`GimpExact`]); the scalar [`Shape::eval`] always divides.
#[derive(Copy, Clone, Debug)]
pub struct GimpShape<const EXACT: bool>;

/// GIMP, dividing by the half-width (any width).
pub type Gimp = GimpShape<false>;
/// GIMP for a power-of-two half-width, multiplying by its exact reciprocals (the same bits).
pub type GimpExact = GimpShape<true>;

/// Points per cell per axis for which a scene may ask GIMP (1, 4, 9 or 16 points per cell).
pub const GIMP_SIDES: [usize; 4] = [1, 2, 3, 4];

impl<const EXACT: bool> GimpShape<EXACT> {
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

impl<const EXACT: bool> Shape for GimpShape<EXACT> {
    const N: usize = 3;
    #[inline(always)]
    unsafe fn eval(x: f64, l: f64) -> (i32, [f64; 3], [f64; 3]) {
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
        for q in GIMP_SIDES {
            check::<Gimp>(0.5 / q as f64);
        }
        check::<GimpExact>(0.25);
    }

    /// `(base, w, dw)` of `xs` through the lanes at one level, as bits.
    struct Eval<S>(Vec<f64>, f64, S);

    impl<S: Shape> Kernel for Eval<S> {
        type Output = Vec<[u64; 7]>;
        #[inline(always)]
        fn run<L: Lanes>(self) -> Self::Output {
            let (xs, hw) = (&self.0, HalfWidth::<L>::uniform(self.1));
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
        for q in GIMP_SIDES {
            lanes_match(GimpShape::<false>, 0.5 / q as f64);
        }
        for q in [1, 2, 4] {
            lanes_match(GimpShape::<true>, 0.5 / q as f64);
        }
        lanes_match(GimpShape::<false>, 0.3);
    }
}
