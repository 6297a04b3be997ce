//! Particle to grid (seed "The material-point method", step 1): per node
//! `m_i = sum_p N_ip m_p`, `(m v)_i = sum_p N_ip m_p v_p`, `a_i = sum_p N_ip A_p` (the area the
//! surface stresses act on; `sum_p N_ip (A_p c_p)` with the points' concentrations `c_p` under
//! `forcing.stress_weight = "concentration"`) and the internal force
//! `f_i = -sum_p sigma_p . gradN_ip A_p h_p` (N; the discrete `div(sigma h)` of seed eq 1).
//!
//! One kernel for every shape and vector level ([`P2g`]): the per-point terms (weights, momenta,
//! the stress terms and each stencil node's force increment) are formed `L::N` points at a time,
//! one point per lane, then scattered point by point in order, each node as one 4-wide
//! `[m, a, px, py]` and one 2-wide `[fx, fy]` update. The nodes of a stencil that consecutive
//! points share (points sorted by stencil: one run per cell) are loaded once, take the run's terms
//! in registers and are stored once. Every nodal sum takes the terms of the plain loop
//! ([`super::reference`]) in its order, with its roundings: the results are bit for bit the same at
//! every level.

use super::grid::{Grid, Node};
use super::points::{BandOut, Fault, PView};
use super::shape::Shape;
use super::simd::{Kernel, Lanes, MAX_LANES, Pair, Quad};
use super::team::Ptr;
use std::marker::PhantomData;

/// P2G of the points `lo..hi` into `nodes`: mass, momentum and area (`MOM`) and internal force
/// (`FORCE`). The shape reads each point's half-widths (GIMP) from the points' streams.
///
/// Safety contract of [`Kernel::run`]: no other thread writes the nodes these points touch, the
/// points lie in the grid domain, and the particle arrays are not resized meanwhile.
pub(crate) struct P2g<'a, S, const MOM: bool, const FORCE: bool> {
    pub grid: &'a Grid,
    pub nodes: Ptr<Node>,
    pub pv: PView,
    pub lo: usize,
    pub hi: usize,
    /// The node area weighted by the points' concentrations (`a_p c_p`).
    pub wet: bool,
    pub shape: PhantomData<S>,
}

impl<S: Shape, const MOM: bool, const FORCE: bool> Kernel for P2g<'_, S, MOM, FORCE> {
    type Output = BandOut;
    #[inline(always)]
    fn run<L: Lanes>(self) -> BandOut {
        let mut out = BandOut::ID;
        let mut buf = Terms::default();
        let nv = self.lo + (self.hi - self.lo) / L::N * L::N;
        for p in (self.lo..nv).step_by(L::N) {
            // SAFETY: the points p..p + N exist (the struct's contract)
            unsafe { self.group::<L>(p, &mut out, &mut buf) };
        }
        for p in nv..self.hi {
            // SAFETY: as above
            unsafe { self.group::<f64>(p, &mut out, &mut buf) };
        }
        out
    }
}

/// The terms of one group of points, lane by lane, in the order the scatter reads them: the weight
/// of each stencil node, its force increment `[fx, fy]`, and `[m, area, m vx, m vy]` (allocated once
/// per task: a zeroed buffer per group would cost a `memset` of 2 KiB).
struct Terms {
    w: [[f64; MAX_LANES]; 9],
    df: [[f64; 2 * MAX_LANES]; 9],
    mam: [f64; 4 * MAX_LANES],
}

impl Default for Terms {
    fn default() -> Self {
        Terms {
            w: [[0.0; MAX_LANES]; 9],
            df: [[0.0; 2 * MAX_LANES]; 9],
            mam: [0.0; 4 * MAX_LANES],
        }
    }
}

impl<S: Shape, const MOM: bool, const FORCE: bool> P2g<'_, S, MOM, FORCE> {
    /// The points `p0..p0 + L::N`.
    #[inline(always)]
    unsafe fn group<L: Lanes>(&self, p0: usize, out: &mut BandOut, t: &mut Terms) {
        let (g, pv) = (self.grid, self.pv);
        let rl = g.row_len();
        let inv_dx = 1.0 / g.dx;
        let (one, inv) = (L::splat(1.0), L::splat(inv_dx));
        let ld = |s: Ptr<f64>| unsafe { L::load(PView::at(s, p0)) };
        let bx = ld(pv.x).sub(L::splat(g.x0)).mul(inv);
        let by = ld(pv.y).sub(L::splat(g.y0)).mul(inv);
        // SAFETY: the points p0..p0 + N exist
        let [hx, hy] = unsafe { pv.half_widths::<S, L>(p0, g.dx) };
        let (tx, ty) = (S::coord(bx, &hx).trunc(), S::coord(by, &hy).trunc());
        let (wx, dwx) = S::weights(bx, tx.sub(one), &hx);
        let (wy, dwy) = S::weights(by, ty.sub(one), &hy);
        let mut idx = [0u32; MAX_LANES];
        // SAFETY: N indices; (j + 1) rl + (i + 1) as `Grid::index`, below 2^31 (the caller
        // checks the grid's size)
        unsafe {
            ty.mul(L::splat(rl as f64))
                .add(tx)
                .store_index(idx.as_mut_ptr())
        };
        let m = ld(pv.mass);
        let (mvx, mvy) = (m.mul(ld(pv.vx)), m.mul(ld(pv.vy)));
        let area = ld(pv.area);
        let zero = L::splat(0.0);
        let (a, b, c) = if FORCE {
            let v = area.mul(ld(pv.thick)).mul(inv);
            // SAFETY: the stresses of the points p0..p0 + N
            let [sxx, syy, sxy] = unsafe { L::load_sym(pv.stress.get().add(p0) as *const f64) };
            (sxx.mul(v), syy.mul(v), sxy.mul(v))
        } else {
            (zero, zero, zero)
        };
        // a non-finite value entering the step is named here, at its point, before it spreads
        // through the nodes to the neighbours (one test per point: the sum of finite values is
        // finite)
        let tot = mvx.add(mvy).add(a).add(b).add(c);
        let all = (1u64 << L::N) - 1;
        let bad = !L::bits(tot.abs().le(L::splat(f64::MAX))) & all;
        if bad != 0 && out.err.is_none() {
            let p = p0 + bad.trailing_zeros() as usize;
            // SAFETY: point p exists
            let (m, vx, vy) = unsafe {
                (
                    *pv.mass.get().add(p),
                    *pv.vx.get().add(p),
                    *pv.vy.get().add(p),
                )
            };
            let q = if !(m * vx + m * vy).is_finite() {
                "velocity"
            } else {
                "stress"
            };
            out.fail(p, Fault::NonFinite(q));
        }
        // the terms of each stencil node k = jb N + ia, lane by lane: the weight `w`, and the
        // force increment `-(a gx + c gy, c gx + b gy)` with `gx = dwx wy`, `gy = wx dwy`
        let n = S::N;
        let Terms { w, df, mam } = t;
        for jb in 0..n {
            for ia in 0..n {
                let k = jb * n + ia;
                // SAFETY: N values into the buffer
                unsafe {
                    if MOM {
                        wx[ia].mul(wy[jb]).store(w[k].as_mut_ptr());
                    }
                    if FORCE && !S::LINEAR {
                        let (gx, gy) = (dwx[ia].mul(wy[jb]), wx[ia].mul(dwy[jb]));
                        let fx = a.mul(gx).add(c.mul(gy)).neg();
                        let fy = c.mul(gx).add(b.mul(gy)).neg();
                        L::store_pairs([fx, fy], df[k].as_mut_ptr());
                    }
                }
            }
        }
        if FORCE && S::LINEAR {
            // bilinear (`dw = -+1`, so `gx = -+wy`, `gy = -+wx`): the products shared by the four
            // nodes, and sign flips and `x - y = x + (-y)`, which are exact: the same bits
            let (pa, pc) = ([a.mul(wy[0]), a.mul(wy[1])], [c.mul(wy[0]), c.mul(wy[1])]);
            let (qc, qb) = ([c.mul(wx[0]), c.mul(wx[1])], [b.mul(wx[0]), b.mul(wx[1])]);
            let f = [
                [pa[0].add(qc[0]), pc[0].add(qb[0])],
                [qc[1].sub(pa[0]), qb[1].sub(pc[0])],
                [pa[1].sub(qc[0]), pc[1].sub(qb[0])],
                [pa[1].add(qc[1]).neg(), pc[1].add(qb[1]).neg()],
            ];
            for (k, f) in f.into_iter().enumerate() {
                // SAFETY: 2N values into the buffer
                unsafe { L::store_pairs(f, df[k].as_mut_ptr()) };
            }
        }
        if MOM {
            // the area of the surface stresses: the point's, or its ice-covered part
            let sa = if self.wet {
                area.mul(ld(pv.conc))
            } else {
                area
            };
            // SAFETY: 4N values
            unsafe { L::store_quads([m, sa, mvx, mvy], mam.as_mut_ptr()) };
        }
        // the scatter, point by point in order; a run of points with one stencil is summed in
        // registers
        let np = self.nodes.get() as *mut f64;
        let off = |k: usize| 6 * ((k / n) * rl + k % n);
        let mut l = 0;
        while l < L::N {
            let base = 6 * idx[l] as usize;
            // SAFETY: the stencil of a point in the domain is in storage; no other thread writes
            // it (the struct's contract)
            unsafe {
                let mut acc: [L::Quad; 9] = std::array::from_fn(|k| {
                    if MOM && k < n * n {
                        L::Quad::load(np.add(base + off(k)))
                    } else {
                        L::Quad::zero()
                    }
                });
                let mut accf: [L::Pair; 9] = std::array::from_fn(|k| {
                    if FORCE && k < n * n {
                        L::Pair::load(np.add(base + off(k) + 4))
                    } else {
                        L::Pair::zero()
                    }
                });
                loop {
                    for k in 0..n * n {
                        if MOM {
                            let q = L::Quad::load(mam.as_ptr().add(4 * l));
                            acc[k] = acc[k].add(q.scale(w[k][l]));
                        }
                        if FORCE {
                            accf[k] = accf[k].add(L::Pair::load(df[k].as_ptr().add(2 * l)));
                        }
                    }
                    l += 1;
                    if l == L::N || idx[l] != idx[l - 1] {
                        break;
                    }
                }
                for k in 0..n * n {
                    if MOM {
                        acc[k].store(np.add(base + off(k)));
                    }
                    if FORCE {
                        accf[k].store(np.add(base + off(k) + 4));
                    }
                }
            }
        }
    }
}
