//! Grid to particle with the constitutive update, USL (seed "The material-point method", step 3):
//! `v_p += sum_i N_ip (v_i^{n+1} - v_i^n)` (FLIP; blended with the PIC value
//! `sum_i N_ip v_i^{n+1}` by `1 - flip`), `x_p += dt sum_i N_ip v_i^{n+1}`, velocity gradient
//! `L_p = sum_i v_i^{n+1} (x) gradN_ip`, then the point's constitutive step
//! ([`super::constitutive`]) and `A_p *= 1 + tr(de)`.
//!
//! One kernel for every shape and vector level ([`G2pUsl`]), over chunks of [`CHUNK`] points in
//! two passes. The first is branch-free, `L::N` points at a time: it interpolates the velocity,
//! FLIP increment and velocity gradient (bilinear: the gradient as weighted differences of the
//! nodal values, as the C reference loop; else the sums over the stencil), moves the point, and
//! takes the constitutive step of every point that needs no more than the elastic one
//! ([`IntactStep`]), checking the points it finishes. The second is scalar: the other points take
//! [`point_update`] from the velocity gradient the first pass kept, then the full
//! [`check_point`]. Every value is formed by the plain loop's operations in its order
//! ([`super::reference`]), whichever pass and width form it: the results are bit for bit the same.

use super::config::{ExitPolicy, SolverConfig};
use super::constitutive::{IntactStep, Stiff, point_update};
use super::grid::{Grid, Node};
use super::points::{BandOut, Fault, PView, PointLimits, Reach, check_point};
use super::shape::{HalfWidth, Shape};
use super::simd::{Kernel, Lanes, MAX_LANES};
use super::team::Ptr;
use crate::material::{Material, MaterialError};
use std::marker::PhantomData;

/// Points per chunk: the chunk's scratch (its velocity gradients, 2 KiB) stays in L1. At most 64
/// (the chunk's points are bits of a `u64`) and a multiple of every lane count.
pub const CHUNK: usize = 64;
const _: () = assert!(CHUNK <= 64 && CHUNK.is_multiple_of(MAX_LANES));

/// USL G2P fused with the constitutive update for the points `lo..hi` of band `reach.band`, model
/// `M` ([`super::constitutive::MODEL_ELASTIC`], ...): the lanes pass updates the intact points of
/// that model itself.
///
/// Safety contract of [`Kernel::run`]: the points lie in the grid domain, no other thread touches
/// them, and the nodes are only read meanwhile.
pub(crate) struct G2pUsl<'a, S, const M: u8> {
    pub grid: &'a Grid,
    pub nodes: Ptr<Node>,
    pub pv: PView,
    pub lo: usize,
    pub hi: usize,
    pub reach: Reach,
    pub dt: f64,
    pub cfg: &'a SolverConfig,
    pub mats: &'a [Material],
    pub stiff: &'a [Stiff],
    pub shape: PhantomData<S>,
}

impl<S: Shape, const M: u8> Kernel for G2pUsl<'_, S, M> {
    type Output = BandOut;
    #[inline(always)]
    fn run<L: Lanes>(self) -> BandOut {
        let lim = PointLimits::new::<S>(
            self.grid,
            self.reach,
            self.cfg.on_exit == ExitPolicy::Remove,
        );
        let mut out = BandOut::ID;
        // the velocity gradient [dvx/dx, dvx/dy, dvy/dx, dvy/dy] of a chunk's points
        let mut lg = [[0.0f64; CHUNK]; 4];
        let nv = self.lo + (self.hi - self.lo) / L::N * L::N;
        let mut c0 = self.lo;
        while c0 < nv {
            let c1 = (c0 + CHUNK).min(nv);
            // SAFETY: the points c0..c1 exist (the struct's contract)
            unsafe { self.chunk::<L>((c0, c1), &lim, &mut out, &mut lg) };
            c0 = c1;
        }
        if nv < self.hi {
            // the last points, fewer than the lanes
            // SAFETY: as above
            unsafe { self.chunk::<f64>((nv, self.hi), &lim, &mut out, &mut lg) };
        }
        out
    }
}

impl<S: Shape, const M: u8> G2pUsl<'_, S, M> {
    /// The points `c0..c1` (a multiple of `L::N`, at most [`CHUNK`]). The shape reads each point's
    /// half-widths (GIMP) from the points' streams.
    #[inline(always)]
    unsafe fn chunk<L: Lanes>(
        &self,
        (c0, c1): (usize, usize),
        lim: &PointLimits,
        out: &mut BandOut,
        lg: &mut [[f64; CHUNK]; 4],
    ) {
        let (g, pv, cfg) = (self.grid, self.pv, self.cfg);
        let m = c1 - c0;
        debug_assert!(m.is_multiple_of(L::N) && m <= CHUNK);
        let (one, zero) = (L::splat(1.0), L::splat(0.0));
        let inv_dx = 1.0 / g.dx;
        let inv = L::splat(inv_dx);
        let (vx0, vy0) = (L::splat(g.x0), L::splat(g.y0));
        let (dt, alpha, pic) = (
            L::splat(self.dt),
            L::splat(cfg.flip),
            L::splat(1.0 - cfg.flip),
        );
        let all = (1u64 << L::N) - 1;
        let at = |s: Ptr<f64>, p: usize| unsafe { PView::at(s, p) };
        // pass 1a: kinematics
        for j in (0..m).step_by(L::N) {
            let p = c0 + j;
            // SAFETY: points p..p + N exist and are this call's; their stencils are in storage
            unsafe {
                let (x, y) = (L::load(at(pv.x, p)), L::load(at(pv.y, p)));
                let hw = pv.half_widths::<S, L>(p, g.dx);
                let (ux, uy, dux, duy, gr) = self.interpolate::<L>(x, y, &hw, inv);
                for (r, v) in gr.into_iter().enumerate() {
                    v.store(lg[r].as_mut_ptr().add(j));
                }
                let (vx, vy) = (L::load(at(pv.vx, p)), L::load(at(pv.vy, p)));
                vx.add(dux).mul(alpha).add(ux.mul(pic)).store(at(pv.vx, p));
                vy.add(duy).mul(alpha).add(uy.mul(pic)).store(at(pv.vy, p));
                x.add(dt.mul(ux)).store(at(pv.x, p));
                y.add(dt.mul(uy)).store(at(pv.y, p));
            }
        }
        // pass 1b: the constitutive step of the points that need no more than the elastic one,
        // and the checks of the points it finishes (a second loop over the chunk, in L1: fewer
        // values live at once than in one loop)
        let step = IntactStep::<L>::new(&self.mats[0], &self.stiff[0], self.dt, cfg.objective);
        let (x1, y1, maxf) = (L::splat(lim.x1), L::splat(lim.y1), L::splat(f64::MAX));
        let (zlo, zhi, clo, chi) = (
            L::splat(lim.zlo),
            L::splat(lim.zhi),
            L::splat(lim.clo),
            L::splat(lim.chi),
        );
        let (mut check, mut slow, mut moved, mut vmax) = (0u64, 0u64, 0u64, zero);
        for j in (0..m).step_by(L::N) {
            let p = c0 + j;
            // SAFETY: as above
            unsafe {
                let gr = [
                    L::load(lg[0].as_ptr().add(j)),
                    L::load(lg[1].as_ptr().add(j)),
                    L::load(lg[2].as_ptr().add(j)),
                    L::load(lg[3].as_ptr().add(j)),
                ];
                let sp_ = pv.stress.get().add(p) as *mut f64;
                let s = L::load_sym(sp_);
                let st = step.run::<M>(gr, s);
                let fast = L::and(L::zero_bytes(pv.ncr.get().add(p)), st.ok);
                let ns = [
                    L::select(fast, st.stress[0], s[0]),
                    L::select(fast, st.stress[1], s[1]),
                    L::select(fast, st.stress[2], s[2]),
                ];
                L::store_sym(sp_, ns);
                let (x, y) = (L::load(at(pv.x, p)), L::load(at(pv.y, p)));
                let (vx, vy) = (L::load(at(pv.vx, p)), L::load(at(pv.vy, p)));
                let sp = vx.mul(vx).add(vy.mul(vy));
                let tot = sp.add(ns[0].add(ns[1]).add(ns[2]));
                let finite = tot.abs().le(maxf);
                let inside = L::and(L::and(x.ge(vx0), x.le(x1)), L::and(y.ge(vy0), y.le(y1)));
                let done = L::and(fast, L::and(finite, inside));
                vmax = vmax.max(L::select(done, sp, zero));
                // the band's rows and the window's columns, in the stencil coordinate
                let [hx, hy] = pv.half_widths::<S, L>(p, g.dx);
                let z = S::coord(y.sub(vy0).mul(inv), &hy);
                let zc = S::coord(x.sub(vx0).mul(inv), &hx);
                let in_band = L::and(L::and(z.ge(zlo), z.lt(zhi)), L::and(zc.ge(clo), zc.lt(chi)));
                moved |= L::bits(L::and_not(done, in_band));
                check |= (!L::bits(done) & all) << j;
                slow |= (!L::bits(fast) & all) << j;
                let a = L::load(at(pv.area, p));
                L::select(fast, a.mul(one.add(st.trace)), a).store(at(pv.area, p));
            }
        }
        out.vmax = out.vmax.max(vmax.reduce_max());
        out.moved |= moved != 0;
        // pass 2, over the points the first did not finish: the full update where needed, then
        // the checks
        while check != 0 {
            let j = check.trailing_zeros() as usize;
            check &= check - 1;
            let p = c0 + j;
            // SAFETY: point p exists and is this call's
            unsafe {
                if slow & (1 << j) != 0 {
                    let l = [lg[0][j], lg[1][j], lg[2][j], lg[3][j]];
                    match self.update(p, l) {
                        Ok(tr) => *at(pv.area, p) *= 1.0 + tr,
                        Err(e) => out.fail(p, Fault::Material(e)),
                    }
                }
                let xv = [pv.x, pv.y, pv.vx, pv.vy].map(|s| *at(s, p));
                let hw = pv.half_widths::<S, f64>(p, g.dx);
                check_point::<S>(out, lim, p, xv, *pv.stress.get().add(p), &hw);
            }
        }
    }

    /// The velocity `u = sum_i N_i v_i^{n+1}`, FLIP increment `du = sum_i N_i (v_i^{n+1} - v_i^n)`
    /// and velocity gradient `[dvx/dx, dvx/dy, dvy/dx, dvy/dy]` (1/s) at the points `(x, y)` (m).
    ///
    /// # Safety
    /// The points lie in the domain (their stencils are in storage).
    #[inline(always)]
    unsafe fn interpolate<L: Lanes>(
        &self,
        x: L,
        y: L,
        [hx, hy]: &[HalfWidth<L>; 2],
        inv: L,
    ) -> (L, L, L, L, [L; 4]) {
        let g = self.grid;
        let rl = g.row_len();
        let one = L::splat(1.0);
        let bx = x.sub(L::splat(g.x0)).mul(inv);
        let by = y.sub(L::splat(g.y0)).mul(inv);
        let (tx, ty) = (S::coord(bx, hx).trunc(), S::coord(by, hy).trunc());
        let (wx, dwx) = S::weights(bx, tx.sub(one), hx);
        let (wy, dwy) = S::weights(by, ty.sub(one), hy);
        let mut idx = [0u32; MAX_LANES];
        let base = ty.mul(L::splat(rl as f64)).add(tx);
        // SAFETY: N indices below 2^31 (the caller checks the grid's size)
        unsafe { base.store_index(idx.as_mut_ptr()) };
        // [px, py, fx, fy] of stencil node k = jb N + ia over the lanes; when the points share
        // their stencil (points sorted by stencil: the common case), each field is a broadcast
        let same = base.all_equal();
        let n = S::N;
        // SAFETY: (caller) the stencil nodes are in storage
        let node = |k: usize| unsafe { self.node::<L>(&idx, same, (k / n) * rl + k % n) };
        if S::LINEAR {
            let ([px00, py00, fx00, fy00], [px10, py10, fx10, fy10]) = (node(0), node(1));
            let ([px01, py01, fx01, fy01], [px11, py11, fx11, fy11]) = (node(2), node(3));
            let (wx0, wx1, wy0, wy1) = (wx[0], wx[1], wy[0], wy[1]);
            let (w00, w10, w01, w11) = (wx0.mul(wy0), wx1.mul(wy0), wx0.mul(wy1), wx1.mul(wy1));
            let sum4 =
                |a: L, b: L, c: L, d: L| a.mul(w00).add(b.mul(w10)).add(c.mul(w01)).add(d.mul(w11));
            // weighted differences over the cell
            let diff = |a0: L, a1: L, b0: L, b1: L, u0: L, u1: L| {
                a1.sub(a0).mul(u0).add(b1.sub(b0).mul(u1)).mul(inv)
            };
            (
                sum4(px00, px10, px01, px11),
                sum4(py00, py10, py01, py11),
                sum4(fx00, fx10, fx01, fx11),
                sum4(fy00, fy10, fy01, fy11),
                [
                    diff(px00, px10, px01, px11, wy0, wy1),
                    diff(px00, px01, px10, px11, wx0, wx1),
                    diff(py00, py10, py01, py11, wy0, wy1),
                    diff(py00, py01, py10, py11, wx0, wx1),
                ],
            )
        } else {
            let zero = L::splat(0.0);
            let (mut ux, mut uy, mut dux, mut duy) = (zero, zero, zero, zero);
            let mut l = [zero; 4];
            for jb in 0..n {
                for ia in 0..n {
                    let [px, py, fx, fy] = node(jb * n + ia);
                    let w = wx[ia].mul(wy[jb]);
                    let gx = dwx[ia].mul(wy[jb]);
                    let gy = wx[ia].mul(dwy[jb]);
                    ux = ux.add(w.mul(px));
                    uy = uy.add(w.mul(py));
                    dux = dux.add(w.mul(fx));
                    duy = duy.add(w.mul(fy));
                    l[0] = l[0].add(px.mul(gx));
                    l[1] = l[1].add(px.mul(gy));
                    l[2] = l[2].add(py.mul(gx));
                    l[3] = l[3].add(py.mul(gy));
                }
            }
            (
                ux,
                uy,
                dux,
                duy,
                [l[0].mul(inv), l[1].mul(inv), l[2].mul(inv), l[3].mul(inv)],
            )
        }
    }

    /// `[px, py, fx, fy]` over the lanes of the node `off` past each lane's stencil base `idx[l]`
    /// (`same`: one base for all lanes, a broadcast).
    ///
    /// # Safety
    /// The nodes are in storage.
    #[inline(always)]
    unsafe fn node<L: Lanes>(&self, idx: &[u32; MAX_LANES], same: bool, off: usize) -> [L; 4] {
        let np = self.nodes.get() as *const f64;
        // SAFETY: (caller)
        unsafe {
            if same {
                L::splat_quad(np.add(6 * (idx[0] as usize + off) + 2))
            } else {
                let mut q = [np; MAX_LANES];
                for l in 0..L::N {
                    q[l] = np.add(6 * (idx[l] as usize + off) + 2);
                }
                L::gather_quads(&q)
            }
        }
    }

    /// [`point_update`] of point `p` with the velocity gradient `l`, out of line (the slow path:
    /// cracked points, the crack test, other models), which keeps only the streams of the common
    /// path live in the chunk's loops. Returns `tr(de)`.
    ///
    /// # Safety
    /// Point `p` exists and is this call's.
    #[inline(never)]
    unsafe fn update(&self, p: usize, l: [f64; 4]) -> Result<f64, MaterialError> {
        let pv = self.pv;
        // SAFETY: (caller)
        unsafe {
            let k = *pv.mat.get().add(p) as usize;
            point_update(
                &self.mats[k],
                &self.stiff[k],
                &mut *pv.stress.get().add(p),
                &mut *pv.ncr.get().add(p),
                &mut *pv.cracks.get().add(p),
                &*pv.len.get().add(p),
                &*pv.conc.get().add(p),
                &*pv.thick.get().add(p),
                l,
                self.dt,
                self.cfg.objective,
            )
        }
    }
}
