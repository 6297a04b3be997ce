//! The explicit MPM step (seed "The material-point method", steps 1-4; Sulsky et al. 1995, 2005).
//!
//! Per step of length `dt` (USL order, the default):
//! 1. P2G: `m_i = sum_p N_ip m_p`, `(m v)_i = sum_p N_ip m_p v_p`, `a_i = sum_p N_ip A_p`,
//!    internal force `f_i = -sum_p sigma_p . gradN_ip A_p h_p` (N; the discrete `div(sigma h)` of
//!    seed eq 1).
//! 2. Nodes: `v_i^n = (m v)_i / m_i`; `m_i (v_i^{n+1} - v_i^n)/dt = f_i + t_a a_i + ...` with the
//!    drag and Coriolis implicit ([`Forcing::solve_node`]); boundary conditions; nodes with less mass
//!    than the guard `mass_guard * min_p m_p` get no internal force (a node that just received a
//!    sliver of mass would otherwise get `f/m -> infinity`: the cell-crossing blow-up).
//! 3. G2P: `v_p += sum_i N_ip (v_i^{n+1} - v_i^n)` (FLIP; blended with the PIC value
//!    `sum_i N_ip v_i^{n+1}` by `1 - flip`), `x_p += dt sum_i N_ip v_i^{n+1}`,
//!    velocity gradient `L_p = sum_i v_i^{n+1} (x) gradN_ip`, strain increment `de = dt sym(L_p)`,
//!    spin increment `dtheta = dt (dvy/dx - dvx/dy) / 2`; the point's state is first rotated by
//!    `dtheta` ([`PointState::rotate`]: stress `R sigma R^T`, crack normals turned) and then advanced
//!    by [`Material::update`] (a Jaumann-type objective update with the exact rotation of the spin
//!    increment); `A_p *= 1 + tr(de)`.
//! 4. The same grid is kept (seed step 4).
//!
//! USF computes the stress from the nodal velocities of the mapped momentum before step 2; MUSL
//! (Sulsky et al. 1995) re-maps the updated point momentum to the nodes after step 3 and takes the
//! strain increment from that field.
//!
//! Parallel and deterministic: points are kept sorted by the node index of their stencil base, and
//! grouped into bands of `band_rows` node rows. Two bands two apart never touch the same node, so
//! P2G scatters the even bands in parallel, then the odd ones (each as soon as its two even
//! neighbours are done, `Mpm::over_bands_ordered`), straight into the one grid: every nodal sum
//! is taken in the same order whatever the number of threads (bitwise identical results on 1 and
//! N threads). G2P and the constitutive update run over pieces of at most [`PIECE`]
//! points in parallel (no writes to the grid). The threads are a [`Team`] that stays awake across
//! the phases of a step (a general pool's sleep and wake-up between phases cost 8 % of a 2-thread
//! step). Hot loops allocate nothing.
//!
//! Fast paths: bilinear shape functions have their own P2G (`p2g_linear`) and, in a scene of one
//! material, their own USL G2P (`g2p_usl_linear`, vectorised across points with AVX2 intrinsics
//! where the CPU has them, detected at run time; else one scalar loop), with the same sums in the
//! same order as the general code (bit for bit, on every CPU). The grid is cleared and solved only
//! over the node rows the points touch (all other nodes are zero) and, on the bilinear USL fast
//! path, the columns of the points' window (`Mpm::cols`: their stencils' columns and
//! [`WINDOW_MARGIN`] more on either side, set at each sort; the G2P checks every moved point
//! against it as it checks its band). Fused steps of points that share one mass and thickness read
//! these two values instead of their streams.
//!
//! Fused steps ([`Stepper`], which `seaice run`, `seaice bench` and `seaice validate` step
//! through): in a bilinear USL scene of one material, a step's G2P also sums the next step's P2G
//! into a second grid, run by run of points while their streams are in cache, band by band in the
//! P2G's coloured order, so the next step starts from it and the points' streams are read once
//! per step instead of twice (the step is bound by memory bandwidth once the points outgrow the
//! last-level cache). Every nodal sum takes the same terms in the same order: bit for bit the
//! results of [`Mpm::step`]. After a step in which a point leaves its band, the column window or
//! the grid, the next
//! step sorts and sums its own P2G (and, after several such steps in a row, a few steps run plain:
//! `fuse_wait`).

use super::forcing::Forcing;
use super::grid::{Grid, Node};
use super::particles::Particles;
use super::shape::{Bspline2, Gimp, Linear, Shape, ShapeKind};
use super::team::{Ptr, Team, chunks_mut, map_reduce};
use crate::material::{Crack, MAX_CRACKS, Material, MaterialError, PointState};
use crate::tensor::Sym2;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};

/// Order of the stress update in the step.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum UpdateOrder {
    /// Update stress last (the seed's cycle: stress from the nodal velocity after the momentum solve).
    Usl,
    /// Update stress first (from the velocity of the mapped momentum, before the forces).
    Usf,
    /// Modified USL: stress from the nodal velocity of the re-mapped, updated point momentum.
    Musl,
}

impl UpdateOrder {
    pub const NAMES: &'static [&'static str] = &["usl", "usf", "musl"];
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "usl" => Some(UpdateOrder::Usl),
            "usf" => Some(UpdateOrder::Usf),
            "musl" => Some(UpdateOrder::Musl),
            _ => None,
        }
    }
}

/// What happens to a point that leaves the grid.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExitPolicy {
    /// Stop with an error naming the point, its position and the step.
    Error,
    /// Remove it and count it.
    Remove,
}

/// Solver settings (validated).
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct SolverConfig {
    pub shape: ShapeKind,
    pub order: UpdateOrder,
    /// FLIP fraction of the velocity update, in [0, 1] (1 = pure FLIP, 0 = PIC).
    pub flip: f64,
    /// Courant factor: `dt = cfl dx / (c + max|v_p|)`, `c` the largest plane-stress wave speed.
    pub cfl: f64,
    /// Upper bound of dt (s), if any.
    pub dt_max: Option<f64>,
    /// Nodes with `m_i <= mass_guard * min_p m_p` get no internal force. Scene default: 0.5 for the
    /// linear shapes (whose gradient does not vanish with the weight), 0 for GIMP and the B-spline
    /// (C1: theirs does; a guard there only leaves the nodes beyond a free edge without their
    /// restoring force, driven by the wind alone).
    pub mass_guard: f64,
    /// Rotate the state by the spin increment before the constitutive update.
    pub objective: bool,
    /// 0 = automatic (all cores for the steps that gain from them: [`AUTO_PARALLEL_SECONDS`]),
    /// 1 = serial, n = n threads.
    pub threads: usize,
    pub on_exit: ExitPolicy,
}

impl Default for SolverConfig {
    fn default() -> Self {
        SolverConfig {
            shape: ShapeKind::Linear,
            order: UpdateOrder::Usl,
            flip: 1.0,
            cfl: 0.5,
            dt_max: None,
            mass_guard: 0.5,
            objective: true,
            threads: 0,
            on_exit: ExitPolicy::Error,
        }
    }
}

/// A run that cannot continue.
#[derive(Debug, Clone, thiserror::Error)]
pub enum MpmError {
    #[error(
        "material point {id} left the grid at step {step} (t = {time:.6e} s): position ({x:.6e}, {y:.6e}) m outside [{gx0}, {gx1}] x [{gy0}, {gy1}] m (enlarge the grid or set solver.on_exit = \"remove\")"
    )]
    LeftGrid {
        id: u32,
        x: f64,
        y: f64,
        step: u64,
        time: f64,
        gx0: f64,
        gx1: f64,
        gy0: f64,
        gy1: f64,
    },
    #[error("non-finite {quantity} of material point {id} at step {step} (t = {time:.6e} s)")]
    NonFinite {
        id: u32,
        quantity: &'static str,
        step: u64,
        time: f64,
    },
    #[error(
        "constitutive update of material point {id} failed at step {step} (t = {time:.6e} s): {source}"
    )]
    Material {
        id: u32,
        step: u64,
        time: f64,
        #[source]
        source: MaterialError,
    },
    #[error("invalid setup: {0}")]
    Setup(String),
}

/// Per-band result of a pass that moves points.
#[derive(Clone, Debug)]
struct BandOut {
    /// Largest squared point speed (m2/s2).
    vmax: f64,
    moved: bool,
    n_out: usize,
    err: Option<(usize, Fault)>,
    /// A fused step ([`Stepper`]) left some of its points out of the next step's P2G.
    unscattered: bool,
}

#[derive(Clone, Debug)]
enum Fault {
    NonFinite(&'static str),
    Left,
    Material(MaterialError),
}

impl BandOut {
    const ID: BandOut = BandOut {
        vmax: 0.0,
        moved: false,
        n_out: 0,
        err: None,
        unscattered: false,
    };
    fn merge(a: BandOut, b: BandOut) -> BandOut {
        let err = match (a.err, b.err) {
            (Some(x), Some(y)) => Some(if x.0 <= y.0 { x } else { y }),
            (x, None) => x,
            (None, y) => y,
        };
        BandOut {
            vmax: a.vmax.max(b.vmax),
            moved: a.moved || b.moved,
            n_out: a.n_out + b.n_out,
            err,
            unscattered: a.unscattered || b.unscattered,
        }
    }
    fn fail(&mut self, p: usize, f: Fault) {
        if self.err.is_none() {
            self.err = Some((p, f));
        }
    }
}

/// The half-width of point `p` in cell units `[l_x, l_y]` for a shape that reads it
/// ([`Shape::HALF_WIDTH`], GIMP), else zeros (not loaded).
///
/// # Safety
/// Point `p` exists and nothing writes its half-width meanwhile.
#[inline(always)]
unsafe fn half_width<S: Shape>(pv: &PView, p: usize, inv_dx: f64) -> [f64; 2] {
    if S::HALF_WIDTH {
        let h = unsafe { *pv.hw.get().add(p) };
        [h[0] * inv_dx, h[1] * inv_dx]
    } else {
        [0.0; 2]
    }
}

/// Raw views of the particle arrays, so that disjoint bands can be updated from several threads.
#[derive(Copy, Clone)]
struct PView {
    x: Ptr<f64>,
    y: Ptr<f64>,
    vx: Ptr<f64>,
    vy: Ptr<f64>,
    mass: Ptr<f64>,
    area: Ptr<f64>,
    thick: Ptr<f64>,
    conc: Ptr<f64>,
    len: Ptr<f64>,
    /// Half-widths `[l_x, l_y]` (m, GIMP only: [`Shape::HALF_WIDTH`]).
    hw: Ptr<[f64; 2]>,
    stress: Ptr<Sym2>,
    ncr: Ptr<u8>,
    cracks: Ptr<[Crack; MAX_CRACKS]>,
    mat: Ptr<u16>,
    gvx: Ptr<f64>,
    gvy: Ptr<f64>,
    /// Fused steps of points that all have one mass and one thickness ([`Mpm::uniform`]): two
    /// read-only runs of [`FUSED_RUN`] copies of them, which the P2G reads (from the first-level
    /// cache) instead of the `mass` and `thick` streams (16 bytes per point from memory).
    uniform: Option<(Ptr<f64>, Ptr<f64>)>,
}

/// The point streams P2G reads, as slices of the points `lo..lo + n`.
struct P2gIn<'a> {
    xs: &'a [f64],
    ys: &'a [f64],
    vxs: &'a [f64],
    vys: &'a [f64],
    ms: &'a [f64],
    areas: &'a [f64],
    th: &'a [f64],
    st: &'a [Sym2],
}

impl PView {
    /// The P2G input streams of the points `lo..lo + n`.
    ///
    /// # Safety
    /// The points exist, and nothing writes these streams while the slices live; with `uniform`,
    /// `n <= FUSED_RUN`.
    #[inline(always)]
    unsafe fn p2g_in<'a>(&self, lo: usize, n: usize) -> P2gIn<'a> {
        debug_assert!(self.uniform.is_none() || n <= FUSED_RUN);
        unsafe {
            P2gIn {
                xs: std::slice::from_raw_parts(self.x.get().add(lo), n),
                ys: std::slice::from_raw_parts(self.y.get().add(lo), n),
                vxs: std::slice::from_raw_parts(self.vx.get().add(lo), n),
                vys: std::slice::from_raw_parts(self.vy.get().add(lo), n),
                ms: match self.uniform {
                    Some((m, _)) => std::slice::from_raw_parts(m.get(), n),
                    None => std::slice::from_raw_parts(self.mass.get().add(lo), n),
                },
                areas: std::slice::from_raw_parts(self.area.get().add(lo), n),
                th: match self.uniform {
                    Some((_, h)) => std::slice::from_raw_parts(h.get(), n),
                    None => std::slice::from_raw_parts(self.thick.get().add(lo), n),
                },
                st: std::slice::from_raw_parts(self.stress.get().add(lo), n),
            }
        }
    }

    /// The streams the bilinear USL G2P reads and writes, as slices of the points `lo..lo + n`:
    /// `x, y, vx, vy, area, stress` (written) and the crack counts (read).
    ///
    /// # Safety
    /// The points exist, and nothing else reads or writes these streams while the slices live.
    #[allow(clippy::type_complexity)]
    #[inline(always)]
    unsafe fn linear_g2p_io<'a>(
        &self,
        lo: usize,
        n: usize,
    ) -> (
        &'a mut [f64],
        &'a mut [f64],
        &'a mut [f64],
        &'a mut [f64],
        &'a mut [f64],
        &'a mut [Sym2],
        &'a [u8],
    ) {
        let part = |q: Ptr<f64>| unsafe { std::slice::from_raw_parts_mut(q.get().add(lo), n) };
        unsafe {
            (
                part(self.x),
                part(self.y),
                part(self.vx),
                part(self.vy),
                part(self.area),
                std::slice::from_raw_parts_mut(self.stress.get().add(lo), n),
                std::slice::from_raw_parts(self.ncr.get().add(lo), n),
            )
        }
    }

    fn new(p: &mut Particles) -> Self {
        PView {
            x: Ptr(p.x.as_mut_ptr()),
            y: Ptr(p.y.as_mut_ptr()),
            vx: Ptr(p.vx.as_mut_ptr()),
            vy: Ptr(p.vy.as_mut_ptr()),
            mass: Ptr(p.mass.as_mut_ptr()),
            area: Ptr(p.area.as_mut_ptr()),
            thick: Ptr(p.thick.as_mut_ptr()),
            conc: Ptr(p.conc.as_mut_ptr()),
            len: Ptr(p.len.as_mut_ptr()),
            hw: Ptr(p.half_width.as_mut_ptr()),
            stress: Ptr(p.stress.as_mut_ptr()),
            ncr: Ptr(p.n_cracks.as_mut_ptr()),
            cracks: Ptr(p.cracks.as_mut_ptr()),
            mat: Ptr(p.mat.as_mut_ptr()),
            gvx: Ptr(p.gvx.as_mut_ptr()),
            gvy: Ptr(p.gvy.as_mut_ptr()),
            uniform: None,
        }
    }
}

/// Strain increment `de = dt sym(L)` (tensor components) and spin increment
/// `dtheta = dt (dvy/dx - dvx/dy) / 2` (rad, counter-clockwise) from the velocity gradient
/// `l = [dvx/dx, dvx/dy, dvy/dx, dvy/dy]` (1/s).
#[inline(always)]
pub fn strain_and_spin(l: [f64; 4], dt: f64) -> (Sym2, f64) {
    (
        Sym2::new(dt * l[0], dt * l[3], 0.5 * dt * (l[1] + l[2])),
        0.5 * dt * (l[2] - l[1]),
    )
}

/// Plane-stress stiffness coefficients of an [`crate::material::Elastic`], taken once per band
/// (the plate modulus costs a division): `stress(de)` is bit for bit `Elastic::stress(de)`.
#[derive(Copy, Clone)]
struct Stiff {
    /// `D (1 - nu)`, `D nu` with `D = E / (1 - nu^2)`.
    a: f64,
    dnu: f64,
}

impl Stiff {
    #[inline(always)]
    fn of(m: &Material) -> Stiff {
        let el = m.elastic();
        let d = el.plate_modulus();
        Stiff {
            a: d * (1.0 - el.nu),
            dnu: d * el.nu,
        }
    }
    #[inline(always)]
    fn stress(&self, e: Sym2) -> Sym2 {
        let tr = e.xx + e.yy;
        Sym2::new(
            self.a * e.xx + self.dnu * tr,
            self.a * e.yy + self.dnu * tr,
            self.a * e.xy,
        )
    }
}

/// The objective rotation `R sigma R^T` of an intact point's stress by the spin increment `dth`
/// (rad), in the double angle `phi = 2 dth` and written as an increment of the stress:
/// `sigma'_xx = sigma_xx + dxx`, `sigma'_yy = sigma_yy - dxx`, `sigma'_xy = sigma_xy + dxy` with
/// `d = (sigma_xx - sigma_yy) / 2`, `dxx = (cos phi - 1) d - sin phi sigma_xy`,
/// `dxy = sin phi d + (cos phi - 1) sigma_xy`. For `|phi| < 1e-4` (every CFL-limited step of a
/// sane run: [`rotate_small`]) `sin phi = phi - phi^3 / 6` and `cos phi - 1 = -phi^2 / 2`, whose
/// truncation errors (`phi^5 / 120 < 1e-22`, `phi^4 / 24 < 5e-18`) lie below the f64 round-off
/// of the stress, so the rotation is orthogonal to round-off; larger angles take `f64::sin_cos`.
/// A zero spin leaves the stress bit for bit (the increments are `+-0`), so no test of `dth` is
/// needed. A cracked point's state turns with [`PointState::rotate`], the same rotation to
/// round-off.
#[inline(always)]
fn rotate_intact(s: Sym2, dth: f64) -> Sym2 {
    let (small, r) = rotate_small(s, dth);
    if small {
        return r;
    }
    let (s2, c2) = (2.0 * dth).sin_cos();
    rotate_by(s, s2, c2 - 1.0)
}

/// [`rotate_intact`]'s small-angle branch, branch-free: whether `|2 dth| < 1e-4`, and the stress
/// turned by the polynomials (meaningful only then).
#[inline(always)]
fn rotate_small(s: Sym2, dth: f64) -> (bool, Sym2) {
    let phi = 2.0 * dth;
    let p2 = phi * phi;
    (
        phi.abs() < 1e-4,
        rotate_by(s, phi - phi * (p2 * (1.0 / 6.0)), -0.5 * p2),
    )
}

/// `R sigma R^T` from `sin phi` and `cos phi - 1` of the double angle ([`rotate_intact`]).
#[inline(always)]
fn rotate_by(s: Sym2, s2: f64, cm: f64) -> Sym2 {
    let d = 0.5 * (s.xx - s.yy);
    let dxx = cm * d - s2 * s.xy;
    let dxy = s2 * d + cm * s.xy;
    Sym2::new(s.xx + dxx, s.yy - dxx, s.xy + dxy)
}

/// The constitutive step of one point: rotate by the spin increment (if `objective`), then
/// [`Material::update`] with the strain increment over `dt`. Only the live cracks are read and
/// written; compactness `conc` and thickness `thick` are passed in (read by the viscous-plastic
/// model) and not written back (nothing evolves them yet).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn point_update(
    mat: &Material,
    k: &Stiff,
    stress: &mut Sym2,
    ncr: &mut u8,
    cracks: &mut [Crack; MAX_CRACKS],
    len: &f64,
    conc: &f64,
    thick: &f64,
    l: [f64; 4],
    dt: f64,
    objective: bool,
) -> Result<f64, MaterialError> {
    let (de, dth) = strain_and_spin(l, dt);
    let n0 = *ncr;
    if n0 == 0 {
        // intact point (the common case): no crack arrays touched; the elastic model and the
        // elastic check of an intact decohesive point inline, on the rotated stress
        let mut s = *stress;
        if objective {
            s = rotate_intact(s, dth);
        }
        match mat {
            Material::Elastic { .. } => {
                *stress = s + k.stress(de);
                return Ok(de.trace());
            }
            Material::Decohesive { params, .. } => {
                // the first test of `decohesive::update` on an intact point, bit for bit
                let trial = s + k.stress(de);
                if trial.is_finite()
                    && crate::material::failure::elastic_bound(params, trial, 1.0)
                        < crate::material::decohesive::TOL_F
                {
                    *stress = trial;
                    return Ok(de.trace());
                }
            }
            _ => {}
        }
        let mut st = PointState {
            stress: s,
            n_cracks: 0,
            cracks: Default::default(),
            compactness: *conc,
            thickness: *thick,
        };
        update_out_of_line(mat, &mut st, de, dt, *len)?;
        *stress = st.stress;
        *ncr = st.n_cracks;
        if st.n_cracks > 0 {
            *cracks = st.cracks;
        }
        return Ok(de.trace());
    }
    let mut st = PointState {
        stress: *stress,
        n_cracks: n0,
        cracks: *cracks,
        compactness: *conc,
        thickness: *thick,
    };
    if objective {
        st.rotate(dth);
    }
    update_out_of_line(mat, &mut st, de, dt, *len)?;
    *stress = st.stress;
    *ncr = st.n_cracks;
    *cracks = st.cracks;
    Ok(de.trace())
}

#[inline(never)]
fn update_out_of_line(
    mat: &Material,
    st: &mut PointState,
    de: Sym2,
    dt: f64,
    len: f64,
) -> Result<(), MaterialError> {
    mat.update(st, de, dt, len)
}

/// One constitutive step of a state, as the MPM applies it (for tests and the single-point driver).
pub fn advance_state(
    mat: &Material,
    st: &mut PointState,
    l: [f64; 4],
    dt: f64,
    len: f64,
    objective: bool,
) -> Result<(), MaterialError> {
    let (mut s, mut n, mut c) = (st.stress, st.n_cracks, st.cracks);
    point_update(
        mat,
        &Stiff::of(mat),
        &mut s,
        &mut n,
        &mut c,
        &len,
        &st.compactness,
        &st.thickness,
        l,
        dt,
        objective,
    )?;
    st.stress = s;
    st.n_cracks = n;
    st.cracks = c;
    Ok(())
}

/// Counters of a run.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
pub struct Counters {
    pub steps: u64,
    pub particle_steps: u64,
    pub dt_min: f64,
    pub dt_max: f64,
    pub dt_sum: f64,
    pub removed: usize,
    pub sorts: u64,
    /// Wall time (s) of the phases of the steps: sorting the points, P2G (mass, momentum, area,
    /// internal force), the nodal momentum solve, and G2P with the constitutive updates (USL: the
    /// velocity/position update and `Material::update` of every point run in one fused pass; USF
    /// and MUSL: the stress pass plus the re-map). Four clock reads per step. A fused step
    /// ([`Stepper`]) has no P2G of its own: the next step's is summed, and timed, in its G2P,
    /// with the clear of the second grid.
    pub sort_seconds: f64,
    pub p2g_seconds: f64,
    pub grid_seconds: f64,
    pub g2p_seconds: f64,
}

/// Solver state of a model beyond its points ([`Mpm::solver_state`], [`Mpm::restore`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SolverState {
    pub time: f64,
    pub counters: Counters,
    /// Largest point speed after the last step (m/s): enters the next CFL step.
    pub vmax: f64,
    /// Mass guard (kg) fixed at setup from the smallest point mass.
    pub mtol: f64,
    pub needs_sort: bool,
    pub band_rows: usize,
    /// First point of each band, and the point count.
    pub bands: Vec<usize>,
}

/// Most points in one task of a point pass that does not write the grid (G2P).
pub const PIECE: usize = 2048;

/// `bands` (first point of each band, then the count) cut into `[band, lo, hi]` pieces of at
/// most [`PIECE`] points, empty bands left out.
fn cut_pieces(bands: &[usize], out: &mut Vec<[u32; 3]>) {
    out.clear();
    for (b, w) in bands.windows(2).enumerate() {
        let mut lo = w[0];
        while lo < w[1] {
            let hi = (lo + PIECE).min(w[1]);
            out.push([b as u32, lo as u32, hi as u32]);
            lo = hi;
        }
    }
}

/// Steps of an [`Mpm`] that the caller runs one after another without changing the points
/// between them ([`Mpm::stepper`]): it borrows the model, so the points can be read but not
/// changed while it lives. Bilinear USL steps of one material then sum the next step's P2G during
/// their G2P, while each point's data are in cache (`g2p_p2g_linear`), so that a step reads the
/// points' streams once instead of twice (at 3.3 M points, where the step is bound by memory
/// bandwidth, about 145 instead of 210 bytes per point-step). Every nodal sum takes the terms of
/// [`Mpm::step`]'s P2G in its order: the results are bit for bit those of [`Mpm::step`], and the
/// model is left as [`Mpm::step`] would leave it. The second grid is allocated at the first fused
/// step, zeroed (`zeroed_nodes`): it takes memory only in the node rows the points touch.
///
/// ```
/// use seaice::mpm::run::build;
/// use seaice::scene::load_scene;
/// // the throughput block, coarsened (512 points)
/// let scene = load_scene(
///     std::path::Path::new("mpm/bench-block.toml"),
///     &["grid.cell=0.05".to_string()],
/// )?;
/// let mut mpm = build(&scene, Some(1))?;
/// let mut st = mpm.stepper();
/// for _ in 0..10 {
///     let dt = st.stable_dt(); // the model reads through the stepper
///     st.step(dt)?;
/// }
/// assert_eq!(st.fused_steps(), 9); // every step but the first started from a summed P2G
/// drop(st); // now the points may be changed again
/// mpm.particles_mut().vx[0] += 0.1;
/// mpm.step(mpm.stable_dt())?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Stepper<'a> {
    mpm: &'a mut Mpm,
}

impl Stepper<'_> {
    /// Advances the model by `dt` (s), as [`Mpm::step`].
    pub fn step(&mut self, dt: f64) -> Result<(), MpmError> {
        self.mpm.step_fused(dt, true)
    }

    /// Steps until the simulated time reaches `end` (s): stable steps ([`Mpm::stable_dt`]), the
    /// last one shortened to land on `end`.
    pub fn run_to(&mut self, end: f64) -> Result<(), MpmError> {
        while self.time < end {
            let dt = self.stable_dt().min(end - self.time);
            self.step(dt)?;
        }
        Ok(())
    }

    /// The forcing, to change between steps (it enters the nodal solve, not the P2G).
    pub fn forcing_mut(&mut self) -> &mut Forcing {
        &mut self.mpm.forcing
    }

    /// Sets the simulated time (s) (a run that lands on an output time).
    pub fn set_time(&mut self, t: f64) {
        self.mpm.time = t;
    }
}

impl std::ops::Deref for Stepper<'_> {
    type Target = Mpm;
    fn deref(&self) -> &Mpm {
        self.mpm
    }
}

impl Drop for Stepper<'_> {
    fn drop(&mut self) {
        // the points may change after this: the next step sums its own P2G, from their streams
        self.mpm.prescattered = false;
        self.mpm.uniform = None;
    }
}

/// Automatic threads: a serial step longer than this (s, wall) moves the run to the thread team.
/// On this project's 2-core machine the team gains from about 0.25 ms of serial work per step
/// (calc 1's 40 us steps: 0.37 s on one thread, 0.41-0.46 s on two).
pub const AUTO_PARALLEL_SECONDS: f64 = 2.5e-4;
/// Automatic threads: with this many points or more, every step runs on the team.
pub const AUTO_PARALLEL_POINTS: usize = 10_000;
/// Automatic threads: this many serial steps in a row above [`AUTO_PARALLEL_SECONDS`] switch.
pub const AUTO_SLOW_STEPS: u32 = 3;
/// Automatic threads, in parallel: one serial step in this many re-measures the serial cost.
pub const AUTO_PROBE_EVERY: u32 = 200;

/// Columns kept on either side of the points' stencils in the column window (`Mpm::cols`): a
/// point that moves more than this many cells sideways between sorts makes the next step sort
/// (and recompute the window) as a point leaving its band does.
pub const WINDOW_MARGIN: usize = 4;

/// Node rows `[rows.0, rows.1)` x storage columns `[cols.0, cols.1)` of a grid.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct NodeRect {
    rows: (usize, usize),
    cols: (usize, usize),
}

impl NodeRect {
    const EMPTY: NodeRect = NodeRect {
        rows: (0, 0),
        cols: (0, 0),
    };
}

/// An MPM model ready to step.
///
/// The grid, its nodes, the materials and the solver settings are read through accessors only:
/// the step's kernels rely on their sizes agreeing. The points are changed through
/// [`Mpm::particles_mut`], after which the next step checks them (sizes, positions in the grid,
/// material indices) and sorts them.
pub struct Mpm {
    pub(crate) grid: Grid,
    pub(crate) nodes: Vec<Node>,
    /// Second nodal velocity field (USF, MUSL): `[vx, vy]` (m/s), or re-mapped momentum.
    grid2: Vec<[f64; 2]>,
    pub(crate) particles: Particles,
    pub(crate) materials: Vec<Material>,
    pub forcing: Forcing,
    pub(crate) cfg: SolverConfig,
    /// Largest CFL speed over the points' materials (m/s, [`Material::cfl_speed`]).
    pub cfl_speed: f64,
    /// Simulated time (s) and step count.
    pub time: f64,
    pub counters: Counters,
    band_rows: usize,
    bands: Vec<usize>,
    /// The bands cut into pieces of at most [`PIECE`] points, `[band, lo, hi]`: the tasks of the
    /// point passes that do not write the grid (G2P), finer than bands so that threads finish a
    /// pass together.
    pieces: Vec<[u32; 3]>,
    needs_sort: bool,
    /// The points were handed out mutably ([`Mpm::particles_mut`]): the next step checks them.
    touched: bool,
    mtol: f64,
    vmax: f64,
    team: Option<Team>,
    /// Automatic threads (`threads = 0`): whether the next step runs on the team; the choice
    /// follows the measured cost of a serial step (see [`Mpm::step`]) and never changes results.
    parallel: bool,
    auto_threads: bool,
    /// The vector kernels the bilinear P2G, grid solve and USL G2P run ([`simd_level`]).
    simd: Simd,
    /// Automatic mode, in parallel: steps left until the next serial step that re-measures the
    /// serial cost.
    probe_in: u32,
    /// Automatic mode, serial: consecutive serial steps slower than [`AUTO_PARALLEL_SECONDS`].
    slow_steps: u32,
    parallel_steps: u64,
    keys: Vec<u32>,
    perm: Vec<u32>,
    scratch: Particles,
    keep: Vec<bool>,
    /// The storage columns `[cols.0, cols.1)` that hold the stencil nodes of every point, with
    /// [`WINDOW_MARGIN`] columns to spare on either side (set at each sort; the whole width
    /// unless the step takes the bilinear fast path, whose G2P checks every point against it):
    /// the grid clear and solve skip the columns no point reaches (a floe in a wide basin).
    cols: (usize, usize),
    /// The nodes that may hold non-zero values; every other node is zero.
    dirty: NodeRect,
    /// Fused steps ([`Stepper`]): the second grid, into which a step's G2P sums the next step's
    /// P2G (empty until the first fused step), and its nodes that may be non-zero.
    next_nodes: Vec<Node>,
    next_dirty: NodeRect,
    /// `next_nodes` holds the P2G of the points as they are now (set by a fused step that kept
    /// every point in its band and the column window; cleared by every other step and when the
    /// [`Stepper`] ends).
    prescattered: bool,
    /// Steps that started from a P2G summed by the step before ([`Stepper`]).
    fused_steps: u64,
    /// While a [`Stepper`] lives (nothing outside the solver can change the points, and the
    /// solver changes no point's mass or thickness): the mass (kg) and thickness (m) that every
    /// point has, bit for bit, if they all have the same; the fused steps' P2G then reads these
    /// instead of two streams (see `PView::uniform`). Set by [`Mpm::stepper`], cleared when the
    /// stepper ends.
    uniform: Option<(f64, f64)>,
    /// Fused steps whose summed P2G was thrown away (a point left its band) are followed by
    /// `fuse_wait` plain steps, `fuse_backoff` doubling with each such step in a row (up to
    /// [`FUSE_BACKOFF_MAX`]) and reset by a kept one: where points change bands on most steps,
    /// the summing would be wasted work.
    fuse_wait: u32,
    fuse_backoff: u32,
    /// Per band: its task of the current scatter pass has finished ([`Mpm::over_bands_ordered`]).
    band_done: Vec<AtomicBool>,
}

impl Mpm {
    /// Builds the model. `densities[k]` is the density (kg/m3) paired with `materials[k]` for the
    /// speed of the CFL condition ([`Material::cfl_speed`]: `sqrt((D + G)/rho)`, or the EVP
    /// scheme's `sqrt(M (k_p + k_s) / rho)` for a viscous-plastic material).
    pub fn new(
        grid: Grid,
        mut particles: Particles,
        materials: Vec<Material>,
        densities: &[f64],
        forcing: Forcing,
        cfg: SolverConfig,
    ) -> Result<Self, MpmError> {
        check_points(&grid, &materials, &particles, cfg.shape)?;
        if grid.len() >= u32::MAX as usize {
            return Err(MpmError::Setup("grid too large".into()));
        }
        let cfl_speed = materials
            .iter()
            .zip(densities)
            .map(|(m, &rho)| m.cfl_speed(rho))
            .fold(0.0, f64::max);
        if !(cfl_speed.is_finite() && cfl_speed > 0.0) {
            return Err(MpmError::Setup(format!(
                "CFL wave speed {cfl_speed} m/s is not finite and positive"
            )));
        }
        let n = particles.len();
        if cfg.order == UpdateOrder::Musl {
            particles.gvx.resize(n, 0.0);
            particles.gvy.resize(n, 0.0);
        }
        let mmin = particles.mass.iter().cloned().fold(f64::INFINITY, f64::min);
        let rows = grid.rows();
        let band_rows = rows.div_ceil(64).max(2);
        let nb = rows.div_ceil(band_rows);
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let team = match cfg.threads {
            1 => None,
            0 if cores < 2 => None,
            t => {
                let t = if t == 0 { cores } else { t };
                Some(Team::new(t).map_err(|e| MpmError::Setup(format!("threads: {e}")))?)
            }
        };
        let vmax = (0..n)
            .map(|p| particles.vx[p].hypot(particles.vy[p]))
            .fold(0.0, f64::max);
        let needs_grid2 = cfg.order != UpdateOrder::Usl;
        Ok(Mpm {
            nodes: zeroed_nodes(grid.len()),
            grid2: if needs_grid2 {
                vec![[0.0; 2]; grid.len()]
            } else {
                Vec::new()
            },
            grid,
            particles,
            materials,
            forcing,
            cfg,
            cfl_speed,
            time: 0.0,
            counters: Counters {
                dt_min: f64::INFINITY,
                ..Default::default()
            },
            band_rows,
            bands: vec![0; nb + 1],
            pieces: Vec::new(),
            needs_sort: true,
            touched: false,
            mtol: cfg.mass_guard * mmin,
            vmax,
            team,
            parallel: cfg.threads != 1 && (cfg.threads != 0 || n >= AUTO_PARALLEL_POINTS),
            auto_threads: cfg.threads == 0,
            simd: simd_level(),
            probe_in: AUTO_PROBE_EVERY,
            slow_steps: 0,
            parallel_steps: 0,
            keys: Vec::with_capacity(n),
            perm: Vec::with_capacity(n),
            scratch: Particles::default(),
            keep: Vec::new(),
            // the grid starts at zero; the first step sorts, which sets the window
            cols: (0, grid.row_len()),
            dirty: NodeRect::EMPTY,
            next_nodes: Vec::new(),
            next_dirty: NodeRect::EMPTY,
            prescattered: false,
            fused_steps: 0,
            uniform: None,
            fuse_wait: 0,
            fuse_backoff: 0,
            band_done: (0..nb).map(|_| AtomicBool::new(false)).collect(),
        })
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The grid's nodes after the last step (storage order, [`Grid::index`]).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The material points.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The material points, to change between steps: the next step checks them (the streams
    /// of equal length, every point finite and inside the grid with a known material, else a
    /// setup error naming the point) and sorts them.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.touched = true;
        self.needs_sort = true;
        &mut self.particles
    }

    /// The materials, by index (`Particles::mat`).
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The solver settings.
    pub fn cfg(&self) -> &SolverConfig {
        &self.cfg
    }

    /// Steps run on the thread team (with `threads = 0`, those the automatic choice sent there).
    pub fn parallel_steps(&self) -> u64 {
        self.parallel_steps
    }

    /// Steps that started from the P2G the step before had summed in its G2P ([`Stepper`]).
    pub fn fused_steps(&self) -> u64 {
        self.fused_steps
    }

    /// Bytes of the nodal fields: the grid, the fused steps' second grid ([`Stepper`], once
    /// used) and the second velocity field of USF and MUSL.
    pub fn grid_bytes(&self) -> usize {
        (self.nodes.len() + self.next_nodes.len()) * std::mem::size_of::<Node>()
            + self.grid2.len() * std::mem::size_of::<[f64; 2]>()
    }

    /// Threads the model runs on (the team's size; with `threads = 0`, the steps that are too
    /// small to gain from it run serially: [`Mpm::parallel_steps`]).
    pub fn threads(&self) -> usize {
        self.team.as_ref().map(|p| p.threads()).unwrap_or(1)
    }

    /// The vector level of the bilinear kernels ([`simd_level`] at construction).
    pub fn simd(&self) -> Simd {
        self.simd
    }

    /// The CFL step `cfl dx / (c + max_p |v_p|)` (s), `c` = [`Mpm::cfl_speed`], bounded by `dt_max`.
    pub fn stable_dt(&self) -> f64 {
        let dt = self.cfg.cfl * self.grid.dx / (self.cfl_speed + self.max_speed());
        match self.cfg.dt_max {
            Some(m) => dt.min(m),
            None => dt,
        }
    }

    /// Largest point speed (m/s): after the last step, or of the points as they are if they were
    /// changed since ([`Mpm::particles_mut`]).
    pub fn max_speed(&self) -> f64 {
        if self.touched {
            self.speed_now()
        } else {
            self.vmax
        }
    }

    /// The largest speed of the points as they are (m/s; NaN if any is not finite).
    fn speed_now(&self) -> f64 {
        let p = &self.particles;
        let n = p.vx.len().min(p.vy.len());
        (0..n).fold(0.0, |m: f64, k| {
            let v = p.vx[k].hypot(p.vy[k]);
            if v > m || v.is_nan() { v } else { m }
        })
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.particles.mass.iter().sum()
    }

    /// Kinetic energy `sum_p m_p |v_p|^2 / 2` (J).
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|k| 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]))
            .sum()
    }

    /// Elastic energy `sum_p A_p h_p sigma_p : E^-1 : sigma_p / 2` (J); for a viscous-plastic
    /// material `E` is the linear part of its EVP artificial elasticity
    /// ([`crate::material::ViscousPlastic::linear_elastic`]), so this is a diagnostic only.
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|k| {
                p.area[k]
                    * p.thick[k]
                    * self.materials[p.mat[k] as usize]
                        .elastic()
                        .energy(p.stress[k])
            })
            .sum()
    }

    fn stencil_key(&self, x: f64, y: f64, hw: [f64; 2]) -> u32 {
        let inv = 1.0 / self.grid.dx;
        let (bx, by) = ((x - self.grid.x0) * inv, (y - self.grid.y0) * inv);
        debug_assert!(self.grid.contains(x, y));
        // SAFETY: every point lies in the domain (checked at setup and after every move)
        let (bi, bj) = unsafe {
            match self.cfg.shape {
                ShapeKind::Linear => (Linear::eval(bx).0, Linear::eval(by).0),
                ShapeKind::Gimp => (
                    Gimp::eval_l(bx, hw[0] * inv).0,
                    Gimp::eval_l(by, hw[1] * inv).0,
                ),
                ShapeKind::Bspline2 => (Bspline2::eval(bx).0, Bspline2::eval(by).0),
            }
        };
        self.grid.index(bi, bj) as u32
    }

    /// The column window of the points as they are ([`Mpm::cols`]): the storage columns of their
    /// bilinear stencils' nodes and [`WINDOW_MARGIN`] more on either side.
    fn window(&self) -> (usize, usize) {
        let rl = self.grid.row_len();
        let x = &self.particles.x;
        if x.is_empty() {
            return (0, rl);
        }
        let (mut lo, mut hi) = (x[0], x[0]);
        for &v in x {
            lo = if v < lo { v } else { lo };
            hi = if v > hi { v } else { hi };
        }
        // the first node's storage column, as the stencil takes it (`linear_stencil4`)
        let inv_dx = 1.0 / self.grid.dx;
        let col = |v: f64| ((v - self.grid.x0) * inv_dx + 1.0) as usize;
        (
            col(lo).saturating_sub(WINDOW_MARGIN),
            (col(hi) + 2 + WINDOW_MARGIN).min(rl),
        )
    }

    /// Sorts the points by stencil base node (stable), recomputes the band offsets and the column
    /// window.
    fn sort(&mut self) {
        let n = self.particles.len();
        let rl = self.grid.row_len();
        let per_band = (self.band_rows * rl) as u32;
        let nb = self.bands.len() - 1;
        self.keys.clear();
        for p in 0..n {
            let pt = &self.particles;
            let k = self.stencil_key(pt.x[p], pt.y[p], pt.half_width[p]);
            self.keys.push(k);
        }
        // Correctness (race-free P2G) needs each band's points contiguous; the order inside a band
        // only matters for cache locality. So: a stable counting sort by band when the bands are out
        // of order (O(n)), and a full stable sort by stencil node every 64th time for locality, and
        // before the first step, so that the points of a cell are consecutive from the start (a
        // scene seeds row by row of points: at 4 points per cell, two of a cell in one row and two
        // in the next) and P2G meets each stencil in one run of points.
        let first = self.counters.steps == 0 && !self.keys.windows(2).all(|w| w[0] <= w[1]);
        let band_sorted = self
            .keys
            .windows(2)
            .all(|w| w[0] / per_band <= w[1] / per_band);
        if !band_sorted || first {
            self.perm.clear();
            if first || self.counters.sorts.is_multiple_of(64) {
                self.perm.extend(0..n as u32);
                let keys = &self.keys;
                self.perm.sort_by_key(|&k| keys[k as usize]);
            } else {
                // counting sort by band; bands[] is reused as the histogram
                self.bands.iter_mut().for_each(|c| *c = 0);
                for &k in &self.keys {
                    self.bands[(k / per_band) as usize + 1] += 1;
                }
                for b in 0..nb {
                    self.bands[b + 1] += self.bands[b];
                }
                self.perm.resize(n, 0);
                for (p, &k) in self.keys.iter().enumerate() {
                    let b = (k / per_band) as usize;
                    self.perm[self.bands[b]] = p as u32;
                    self.bands[b] += 1;
                }
            }
            self.particles.permute(&self.perm, &mut self.scratch);
            self.scratch.id.clear();
            self.scratch
                .id
                .extend(self.perm.iter().map(|&k| self.keys[k as usize]));
            std::mem::swap(&mut self.keys, &mut self.scratch.id);
            self.counters.sorts += 1;
        }
        let mut p = 0;
        for b in 0..nb {
            self.bands[b] = p;
            let end_key = (b as u32 + 1) * per_band;
            while p < n && self.keys[p] < end_key {
                p += 1;
            }
        }
        self.bands[nb] = n;
        cut_pieces(&self.bands, &mut self.pieces);
        self.cols = self.window();
        if self.cfg.order == UpdateOrder::Musl {
            self.particles.gvx.resize(n, 0.0);
            self.particles.gvy.resize(n, 0.0);
        }
        self.needs_sort = false;
    }

    /// Runs `f(b)` over every band, as the coloured passes need it: the even bands first, then
    /// the odd ones, each odd band once its two even neighbours (the only bands whose rows it
    /// shares: `band_rows >= stencil width - 1`) have finished. So every node takes the terms of
    /// its even band before those of its odd band, the order of two passes `over_bands(0, 2)`
    /// then `over_bands(1, 2)`, whatever the threads, but without their barrier: a thread that
    /// runs out of even bands starts on the odd ones. `done`: one flag per band (reset here).
    fn over_bands_ordered<F>(team: Option<&Team>, done: &[AtomicBool], f: F) -> BandOut
    where
        F: Fn(usize) -> BandOut + Sync + Send,
    {
        let nb = done.len();
        for d in done {
            d.store(false, Ordering::Relaxed);
        }
        let evens = nb.div_ceil(2);
        /// Marks band `b` done when its task ends, also by a panic (which the team passes on):
        /// no odd band waits for ever.
        struct Done<'a>(&'a AtomicBool);
        impl Drop for Done<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Release);
            }
        }
        map_reduce(
            team,
            nb,
            BandOut::ID,
            |k| {
                let b = if k < evens {
                    2 * k
                } else {
                    2 * (k - evens) + 1
                };
                if b % 2 == 1 {
                    // the team hands out the tasks in order ([`Team::for_each`]): every even
                    // band has started, so this wait ends (spinning, then yielding the core)
                    for e in [b - 1, b + 1] {
                        if e < nb {
                            super::team::wait_until(|| done[e].load(Ordering::Acquire));
                        }
                    }
                }
                let _done = Done(&done[b]);
                f(b)
            },
            BandOut::merge,
        )
    }

    /// Runs `f(band, lo, hi)` over `pieces` (in parallel if the model has a team) and merges the
    /// results (the merge is order independent).
    fn over_pieces<F>(team: Option<&Team>, pieces: &[[u32; 3]], f: F) -> BandOut
    where
        F: Fn(usize, usize, usize) -> BandOut + Sync,
    {
        let g = |k: usize| {
            let [b, lo, hi] = pieces[k];
            f(b as usize, lo as usize, hi as usize)
        };
        map_reduce(team, pieces.len(), BandOut::ID, g, BandOut::merge)
    }

    /// Advances the model by `dt` (s).
    pub fn step(&mut self, dt: f64) -> Result<(), MpmError> {
        self.step_fused(dt, false)
    }

    /// Steps that run on without the points being changed between them, faster where they can
    /// be fused ([`Stepper`]); the results are bit for bit those of [`Mpm::step`].
    pub fn stepper(&mut self) -> Stepper<'_> {
        self.prescattered = false;
        let p = &self.particles;
        self.uniform = match (p.mass.first(), p.thick.first()) {
            (Some(&m), Some(&h))
                if p.mass.iter().all(|v| v.to_bits() == m.to_bits())
                    && p.thick.iter().all(|v| v.to_bits() == h.to_bits()) =>
            {
                Some((m, h))
            }
            _ => None,
        };
        Stepper { mpm: self }
    }

    /// [`Mpm::step`]; `fuse`: the next step may start from the P2G this step sums ([`Stepper`]).
    fn step_fused(&mut self, dt: f64, fuse: bool) -> Result<(), MpmError> {
        // a P2G summed by the last step is used by the step that follows it only
        let pre = std::mem::take(&mut self.prescattered) && fuse;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MpmError::Setup(format!(
                "time step {dt} s must be finite and > 0"
            )));
        }
        if self.touched {
            // the points were handed out mutably: the kernels need them whole and in the grid
            // (the sort this sets up also sizes MUSL's point streams)
            check_points(&self.grid, &self.materials, &self.particles, self.cfg.shape)?;
            self.vmax = self.speed_now();
            self.touched = false;
            self.needs_sort = true;
        }
        let r = match self.cfg.shape {
            ShapeKind::Linear => self.step_s::<Linear>(dt, fuse, pre),
            ShapeKind::Gimp => self.step_s::<Gimp>(dt, fuse, pre),
            ShapeKind::Bspline2 => self.step_s::<Bspline2>(dt, fuse, pre),
        };
        if r.is_err() {
            // a step that failed may have moved its points (out of their bands, the window or the
            // grid) without the bookkeeping of a finished step: a step after it checks and sorts
            // them first, as after `particles_mut`
            self.touched = true;
        }
        r
    }

    /// One step of shape `S`. `fuse`: if this step is a bilinear USL step of one material, its G2P
    /// also sums the next step's P2G into `next_nodes` (see [`Stepper`]); `pre`: `next_nodes`
    /// holds this step's P2G (summed by the last step, `prescattered`).
    fn step_s<S: Shape>(&mut self, dt: f64, fuse: bool, pre: bool) -> Result<(), MpmError> {
        let t0 = std::time::Instant::now();
        // a prescattered grid implies that no point left its band, so the points need no sort
        let pre = pre && !self.needs_sort;
        // the bilinear USL fast path of one material: the only step that can be fused, and the
        // only G2P that keeps its points in the column window
        let fast_usl = S::LINEAR && self.cfg.order == UpdateOrder::Usl && self.materials.len() == 1;
        let fuse = fuse && fast_usl;
        let fuse = if fuse && self.fuse_wait > 0 {
            self.fuse_wait -= 1;
            false
        } else {
            fuse
        };
        if pre {
            self.fused_steps += 1;
            std::mem::swap(&mut self.nodes, &mut self.next_nodes);
            std::mem::swap(&mut self.dirty, &mut self.next_dirty);
        }
        if fuse && self.next_nodes.len() != self.nodes.len() {
            self.next_nodes = zeroed_nodes(self.nodes.len());
            self.next_dirty = NodeRect::EMPTY;
        }
        if self.needs_sort {
            self.sort();
        }
        // after any other step the window is the whole width until the next sort
        if !fast_usl {
            self.cols = (0, self.grid.row_len());
        }
        let t1 = std::time::Instant::now();

        let mut t_grid = t1;
        let nb = self.bands.len() - 1;
        let Mpm {
            grid,
            nodes,
            next_nodes,
            next_dirty,
            grid2,
            particles,
            materials,
            forcing,
            cfg,
            mtol,
            band_rows,
            bands,
            pieces,
            team,
            parallel,
            dirty,
            cols,
            simd,
            band_done,
            uniform,
            ..
        } = self;
        let (grid, forcing, cfg, mtol, band_rows) = (*grid, *forcing, *cfg, *mtol, *band_rows);
        let team = if *parallel { team.as_ref() } else { None };
        let simd = *simd;
        let cols = *cols;
        let inv_dx = 1.0 / grid.dx;
        let bands = &bands[..];
        let pieces = &pieces[..];
        let mats = &materials[..];
        let pv = PView::new(particles);

        // Clear the grid: only the nodes the last step wrote (the others are zero). This step's
        // points touch the rows from their first band's to their last band's stencil, and the
        // columns of the window (`cols`); the momentum solve runs over these only (a node without
        // mass is left as it is, zero). The B-spline's boundary fold writes along whole sides, so
        // it keeps the whole grid.
        let rl = grid.row_len();
        let rows = grid.rows();
        if !pre {
            clear_rect(team, nodes, *dirty, rl);
        }
        let rows = if cfg.shape == ShapeKind::Bspline2 {
            (0, rows)
        } else {
            let first = (0..nb).find(|&b| bands[b] < bands[b + 1]).unwrap_or(0);
            let last = (0..nb)
                .rev()
                .find(|&b| bands[b] < bands[b + 1])
                .unwrap_or(0);
            (
                first * band_rows,
                ((last + 1) * band_rows + S::N - 1).min(rows),
            )
        };
        let active = NodeRect { rows, cols };
        debug_assert!(
            !pre || *dirty == active,
            "a prescattered grid has this step's rows and columns"
        );
        *dirty = active;
        let force_in_p2g = cfg.order != UpdateOrder::Usf;
        // 1. P2G, coloured: even bands, then odd bands (summed by the last step if `pre`)
        let np = Ptr(nodes.as_mut_ptr());
        let p2g_out = if pre {
            BandOut::ID
        } else {
            Self::over_bands_ordered(team, band_done, |b| {
                // SAFETY: the bands that run at once touch disjoint node rows (band_rows >=
                // stencil width - 1) and every point lies in the domain, so its stencil is in
                // storage.
                unsafe {
                    if force_in_p2g && S::LINEAR {
                        p2g_linear(&grid, np, pv, bands[b], bands[b + 1], inv_dx, simd)
                    } else if force_in_p2g {
                        p2g::<S, true, true>(&grid, np, pv, bands[b], bands[b + 1], inv_dx)
                    } else {
                        p2g::<S, true, false>(&grid, np, pv, bands[b], bands[b + 1], inv_dx)
                    }
                }
            })
        };
        if p2g_out.err.is_some() {
            return Err(self.fault(p2g_out));
        }

        // the B-spline's boundary-modified basis: the P2G's ghost sums folded in before the
        // solve, the ghost coefficients extrapolated after it (`fold_edges`)
        let edges = cfg.shape == ShapeKind::Bspline2;
        if edges {
            if force_in_p2g {
                fold_edges::<true, true>(&grid, nodes);
            } else {
                fold_edges::<true, false>(&grid, nodes);
            }
        }
        let extrapolate_nodes = |nodes: &mut [Node]| {
            if edges {
                extrapolate_edges(&grid, nodes);
            }
        };
        let extrapolate_g2 = |g2: &mut [[f64; 2]]| {
            if edges {
                edges_g2(&grid, g2, false);
            }
        };
        let solve = |nodes: &mut [Node]| {
            grid_solve(nodes, active, &grid, &forcing, mtol, dt, team, simd.on())
        };
        let t_p2g = std::time::Instant::now();
        let mut out = match cfg.order {
            UpdateOrder::Usl => {
                solve(nodes);
                extrapolate_nodes(nodes);
                t_grid = std::time::Instant::now();
                let np = Ptr(nodes.as_mut_ptr());
                let fast = S::LINEAR && mats.len() == 1;
                if fuse {
                    // the next step's P2G is summed here, band by band in the coloured order
                    clear_rect(team, next_nodes, *next_dirty, rl);
                    *next_dirty = active;
                    let nn = Ptr(next_nodes.as_mut_ptr());
                    // one mass and thickness for all: the P2G reads runs of their copies
                    let mut runs = uniform.map(|(m, h)| ([m; FUSED_RUN], [h; FUSED_RUN]));
                    let pv = match &mut runs {
                        Some((m, h)) => PView {
                            uniform: Some((Ptr(m.as_mut_ptr()), Ptr(h.as_mut_ptr()))),
                            ..pv
                        },
                        None => pv,
                    };
                    let abandon = AtomicBool::new(false);
                    Self::over_bands_ordered(team, band_done, |b| unsafe {
                        // SAFETY: as the P2G's and the G2P's: the bands that run at once read
                        // the grid only and write their own points and disjoint rows of
                        // `next_nodes`
                        g2p_p2g_linear(
                            &grid,
                            np,
                            nn,
                            pv,
                            (bands[b], bands[b + 1]),
                            Reach::new(b, band_rows, cols),
                            inv_dx,
                            dt,
                            &cfg,
                            &mats[0],
                            simd,
                            &abandon,
                        )
                    })
                } else {
                    Self::over_pieces(team, pieces, |b, lo, hi| unsafe {
                        if fast {
                            return g2p_usl_linear(
                                &grid,
                                np,
                                pv,
                                lo,
                                hi,
                                Reach::new(b, band_rows, cols),
                                inv_dx,
                                dt,
                                &cfg,
                                &mats[0],
                                simd,
                            );
                        }
                        g2p_usl::<S>(&grid, np, pv, lo, hi, b, band_rows, inv_dx, dt, &cfg, mats)
                    })
                }
            }
            UpdateOrder::Usf => {
                grid_velocity(nodes, grid2, &grid, false, team);
                extrapolate_g2(grid2);
                let gp = Ptr(grid2.as_mut_ptr());
                let o1 = Self::over_pieces(team, pieces, |b, lo, hi| unsafe {
                    stress_pass::<S, false>(
                        &grid, gp, pv, lo, hi, b, band_rows, inv_dx, dt, &cfg, mats,
                    )
                });
                if o1.err.is_some() {
                    return Err(self.fault(o1));
                }
                let np = Ptr(nodes.as_mut_ptr());
                // SAFETY: as the P2G's above
                let p2g_out = Self::over_bands_ordered(team, band_done, |b| unsafe {
                    p2g::<S, false, true>(&grid, np, pv, bands[b], bands[b + 1], inv_dx)
                });
                if p2g_out.err.is_some() {
                    return Err(self.fault(p2g_out));
                }
                if edges {
                    fold_edges::<false, true>(&grid, nodes);
                }
                solve(nodes);
                extrapolate_nodes(nodes);
                let np = Ptr(nodes.as_mut_ptr());
                Self::over_pieces(team, pieces, |b, lo, hi| unsafe {
                    g2p_move::<S>(
                        &grid,
                        np,
                        pv,
                        lo,
                        hi,
                        b,
                        band_rows,
                        inv_dx,
                        dt,
                        cfg.flip,
                        cfg.on_exit == ExitPolicy::Remove,
                    )
                })
            }
            UpdateOrder::Musl => {
                solve(nodes);
                extrapolate_nodes(nodes);
                chunks_mut(team, grid2, 4096, |_, c| c.fill([0.0; 2]));
                let np = Ptr(nodes.as_mut_ptr());
                let gp = Ptr(grid2.as_mut_ptr());
                // SAFETY: as the P2G's above (the re-map writes the rows the P2G wrote)
                Self::over_bands_ordered(team, band_done, |b| {
                    unsafe {
                        musl_remap::<S>(&grid, np, gp, pv, bands[b], bands[b + 1], inv_dx, cfg.flip)
                    };
                    BandOut::ID
                });
                if edges {
                    edges_g2(&grid, grid2, true);
                }
                grid_velocity(nodes, grid2, &grid, true, team);
                extrapolate_g2(grid2);
                let gp = Ptr(grid2.as_mut_ptr());
                Self::over_pieces(team, pieces, |b, lo, hi| unsafe {
                    stress_pass::<S, true>(
                        &grid, gp, pv, lo, hi, b, band_rows, inv_dx, dt, &cfg, mats,
                    )
                })
            }
        };
        if out.err.is_some() {
            return Err(self.fault(out));
        }
        let t3 = std::time::Instant::now();
        if cfg.order != UpdateOrder::Usl {
            t_grid = t_p2g;
        }
        let c = &mut self.counters;
        c.sort_seconds += (t1 - t0).as_secs_f64();
        c.p2g_seconds += (t_p2g - t1).as_secs_f64();
        c.grid_seconds += (t_grid - t_p2g).as_secs_f64();
        c.g2p_seconds += (t3 - t_grid).as_secs_f64();
        let n = self.particles.len();
        self.time += dt;
        self.counters.steps += 1;
        self.counters.particle_steps += n as u64;
        self.counters.dt_min = self.counters.dt_min.min(dt);
        self.counters.dt_max = self.counters.dt_max.max(dt);
        self.counters.dt_sum += dt;
        if out.n_out > 0 {
            self.remove_outside();
            out.moved = true;
            if self.particles.is_empty() {
                return Err(MpmError::Setup(format!(
                    "every material point has left the grid by step {}",
                    self.counters.steps
                )));
            }
        }
        self.vmax = out.vmax.sqrt();
        if out.moved {
            self.needs_sort = true;
        }
        if self.parallel {
            self.parallel_steps += 1;
        }
        self.choose_threads((t3 - t1).as_secs_f64(), n);
        // the P2G summed in this step's G2P stands for the next step's if every point of the
        // next step was summed, in its band (no sort, no removal) and without a fault
        // (`unscattered` implies the rest; they are kept as guards of the invariant)
        self.prescattered = fuse && !out.moved && !out.unscattered && out.n_out == 0;
        if fuse {
            if self.prescattered {
                self.fuse_backoff = 0;
            } else {
                self.fuse_backoff = (2 * self.fuse_backoff).clamp(1, FUSE_BACKOFF_MAX);
                self.fuse_wait = self.fuse_backoff;
            }
        }
        Ok(())
    }

    /// Automatic threads: the next step runs serially or on the team. A serial step that took more
    /// than [`AUTO_PARALLEL_SECONDS`], [`AUTO_SLOW_STEPS`] times in a row, moves the run to the team (which then re-measures with one
    /// serial step every [`AUTO_PROBE_EVERY`]); from [`AUTO_PARALLEL_POINTS`] points on, always
    /// the team. The per-point cost differs by more than ten times between an elastic point and a
    /// point whose cracks are being returned, and changes as leads form, so a point count alone
    /// would choose wrongly (calc 2: 3200 points, 1.6x faster on 2 threads once the ice has
    /// failed; calc 1: 800 points, 1.9x slower). Results do not depend on the choice.
    fn choose_threads(&mut self, step_seconds: f64, n: usize) {
        if !self.auto_threads || self.team.is_none() {
            return;
        }
        if n >= AUTO_PARALLEL_POINTS {
            self.parallel = true;
        } else if self.parallel {
            self.probe_in = self.probe_in.saturating_sub(1);
            if self.probe_in == 0 {
                self.parallel = false; // one serial step to measure
            }
        } else {
            // a run of slow serial steps, so that one slow step (a page fault, the machine busy
            // elsewhere) does not switch
            self.slow_steps = if step_seconds > AUTO_PARALLEL_SECONDS {
                self.slow_steps + 1
            } else {
                0
            };
            if self.slow_steps >= AUTO_SLOW_STEPS {
                self.parallel = true;
                self.slow_steps = 0;
                self.probe_in = AUTO_PROBE_EVERY;
            }
        }
    }

    /// The solver state beyond the particles (for checkpoints): what a resumed model needs to
    /// continue bitwise identically (time, counters, CFL speed, mass guard, sort order/bands).
    pub fn solver_state(&self) -> SolverState {
        SolverState {
            time: self.time,
            counters: self.counters,
            vmax: self.vmax,
            mtol: self.mtol,
            needs_sort: self.needs_sort,
            band_rows: self.band_rows,
            bands: self.bands.clone(),
        }
    }

    /// Replaces the points and the solver state by a checkpoint's (see [`Mpm::solver_state`]).
    /// The model must have been built from the same scene (same grid and bands).
    pub fn restore(&mut self, mut particles: Particles, st: SolverState) -> Result<(), MpmError> {
        if st.band_rows != self.band_rows || st.bands.len() != self.bands.len() {
            return Err(MpmError::Setup(format!(
                "checkpoint bands ({} of {} rows) do not match the scene's ({} of {} rows)",
                st.bands.len().saturating_sub(1),
                st.band_rows,
                self.bands.len() - 1,
                self.band_rows
            )));
        }
        let n = particles.len();
        if n == 0 || st.bands.last() != Some(&n) || st.bands.windows(2).any(|w| w[0] > w[1]) {
            return Err(MpmError::Setup(
                "checkpoint bands are inconsistent with its points".into(),
            ));
        }
        check_points(&self.grid, &self.materials, &particles, self.cfg.shape)
            .map_err(|e| MpmError::Setup(format!("checkpoint: {e}")))?;
        if self.cfg.order == UpdateOrder::Musl {
            particles.gvx.resize(n, 0.0);
            particles.gvy.resize(n, 0.0);
        }
        self.particles = particles;
        self.time = st.time;
        self.counters = st.counters;
        self.vmax = st.vmax;
        self.mtol = st.mtol;
        // the bands are the checkpoint's, but the next step sorts by the points themselves (which
        // reorders nothing when they are in their bands: a resumed run is bit for bit the same)
        self.needs_sort = true;
        self.bands = st.bands;
        cut_pieces(&self.bands, &mut self.pieces);
        self.cols = self.window();
        Ok(())
    }

    fn remove_outside(&mut self) {
        let p = &self.particles;
        self.keep.clear();
        self.keep
            .extend((0..p.len()).map(|k| self.grid.contains(p.x[k], p.y[k])));
        let before = p.len();
        self.particles.retain(&self.keep);
        self.counters.removed += before - self.particles.len();
        // the bands lose their removed points (the order is kept), so that the state is
        // consistent at once (a checkpoint written now restores); the next step sorts
        let (mut kept, mut q) = (0, 0);
        for start in self.bands.iter_mut() {
            while q < *start {
                kept += usize::from(self.keep[q]);
                q += 1;
            }
            *start = kept;
        }
        cut_pieces(&self.bands, &mut self.pieces);
        self.needs_sort = true;
    }

    fn fault(&self, out: BandOut) -> MpmError {
        let (p, f) = out.err.expect("fault without error");
        let id = self.particles.id[p];
        let step = self.counters.steps + 1;
        let time = self.time;
        match f {
            Fault::NonFinite(quantity) => MpmError::NonFinite {
                id,
                quantity,
                step,
                time,
            },
            Fault::Material(source) => MpmError::Material {
                id,
                step,
                time,
                source,
            },
            Fault::Left => MpmError::LeftGrid {
                id,
                x: self.particles.x[p],
                y: self.particles.y[p],
                step,
                time,
                gx0: self.grid.x0,
                gx1: self.grid.x1(),
                gy0: self.grid.y0,
                gy1: self.grid.y1(),
            },
        }
    }
}

/// The 4x4 transpose of the vectors `(a, b, c, d)`: `([a0 b0 c0 d0], [a1 b1 c1 d1], [a2 b2 c2
/// d2], [a3 b3 c3 d3])`, four unpacks and four lane permutes (pure data movement). Inside AVX2
/// code only.
#[cfg(target_arch = "x86_64")]
macro_rules! transpose4 {
    ($a:expr, $b:expr, $c:expr, $d:expr) => {{
        use std::arch::x86_64::*;
        let (a, b, c, d) = ($a, $b, $c, $d);
        let (t0, t1) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        let (t2, t3) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
        (
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        )
    }};
}

/// Step 2 on the nodes of `rect` (the others hold no mass): momentum solve with the external
/// terms and boundary conditions.
/// Leaves `v^{n+1}` in `px, py` and `v^{n+1} - v^n` in `fx, fy`. With `simd` (the CPU has AVX2,
/// [`simd_level`]) a row's inner nodes run four at a time in [`solve_nodes_avx2`], bit for
/// bit the same.
#[allow(clippy::too_many_arguments)]
fn grid_solve(
    nodes: &mut [Node],
    rect: NodeRect,
    grid: &Grid,
    forcing: &Forcing,
    mtol: f64,
    dt: f64,
    team: Option<&Team>,
    simd: bool,
) {
    let rl = grid.row_len();
    let contact = grid.has_contact();
    let nx = grid.nx as i32;
    // the vector rows: no unilateral contact (a re-solve per node), no quadratic drag (a hypot)
    let vector = simd
        && !contact
        && !matches!(
            forcing.water,
            Some(super::forcing::WaterDrag::Quadratic { .. })
        );
    let ((r0, r1), (c0, c1)) = (rect.rows, rect.cols);
    if r0 >= r1 || c0 >= c1 {
        return;
    }
    let row = |(j, r): (usize, &mut [Node])| {
        let jj = j as i32 - 1;
        // the row's fixity away from the left and right sides (`Grid::fixed` of 1 <= i < nx)
        let inner = grid.fixed(1, jj);
        let one = |i: usize, nd: &mut Node| {
            let ii = i as i32 - 1;
            let fixed = if ii >= 1 && ii < nx {
                inner
            } else {
                grid.fixed(ii, jj)
            };
            solve_node(
                nd,
                forcing,
                mtol,
                dt,
                fixed,
                contact.then(|| grid.contact(ii, jj)),
            );
        };
        // the inner nodes (1 <= ii < nx: storage 2..nx + 1) of the columns c0..c1, four at a time
        let (lo, hi) = (2.max(c0).min(c1), (nx as usize + 1).min(c1).max(c0));
        let hi4 = if vector && hi > lo {
            lo + (hi - lo) / 4 * 4
        } else {
            lo
        };
        #[cfg(target_arch = "x86_64")]
        if hi4 > lo {
            // SAFETY: `vector` only where the CPU has AVX2
            unsafe { solve_nodes_avx2(&mut r[lo..hi4], forcing, mtol, dt, inner) };
        }
        for i in (c0..lo).chain(hi4..c1) {
            one(i, &mut r[i]);
        }
    };
    let nodes = &mut nodes[r0 * rl..r1 * rl];
    chunks_mut(team, nodes, rl, |j, r| row((r0 + j, r)));
}

/// One node of [`grid_solve`]: nothing if it has no mass; else the momentum solve
/// ([`Forcing::solve_node`], no internal force below the mass guard `mtol`), with fixity `fixed`
/// and, at a unilateral shore, its contact normal `contact`.
#[inline(always)]
fn solve_node(
    nd: &mut Node,
    forcing: &Forcing,
    mtol: f64,
    dt: f64,
    fixed: (bool, bool),
    contact: Option<(i8, i8)>,
) {
    let m = nd.m;
    if m > 0.0 {
        let im = 1.0 / m;
        let v = [nd.px * im, nd.py * im];
        let f = if m > mtol { [nd.fx, nd.fy] } else { [0.0, 0.0] };
        let mut w = forcing.solve_node(m, nd.a, v, f, dt, fixed);
        if let Some((cx, cy)) = contact {
            // unilateral shore: re-solve with the offending normal component fixed
            let fx = fixed.0 || (cx as f64) * w[0] < 0.0;
            let fy = fixed.1 || (cy as f64) * w[1] < 0.0;
            if (fx, fy) != fixed {
                w = forcing.solve_node(m, nd.a, v, f, dt, (fx, fy));
            }
        }
        nd.px = w[0];
        nd.py = w[1];
        nd.fx = w[0] - v[0];
        nd.fy = w[1] - v[1];
    }
}

/// [`solve_node`] over `nodes` (a multiple of four, all of fixity `fixed`, no contact, no
/// quadratic drag) with AVX2 intrinsics, four nodes in the lanes: lane by lane the operations of
/// the scalar code in its order (no FMA), so the results are bit for bit the same. Its four
/// divisions per node are what the scalar solve waits on.
///
/// # Safety
/// The CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn solve_nodes_avx2(
    nodes: &mut [Node],
    forcing: &Forcing,
    mtol: f64,
    dt: f64,
    fixed: (bool, bool),
) {
    use super::forcing::WaterDrag;
    use std::arch::x86_64::*;
    debug_assert!(nodes.len().is_multiple_of(4));
    let set = |v: f64| _mm256_set1_pd(v);
    let (add, sub, mul, div) = (
        |a, b| _mm256_add_pd(a, b),
        |a, b| _mm256_sub_pd(a, b),
        |a, b| _mm256_mul_pd(a, b),
        |a, b| _mm256_div_pd(a, b),
    );
    let (zero, one, vdt, vmtol) = (_mm256_setzero_pd(), set(1.0), set(dt), set(mtol));
    let (ws0, ws1) = (set(forcing.wind_stress[0]), set(forcing.wind_stress[1]));
    let (tl0, tl1) = (set(forcing.tilt_accel[0]), set(forcing.tilt_accel[1]));
    let cor = set(forcing.coriolis);
    let drag = match forcing.water {
        Some(WaterDrag::Linear { k }) => {
            Some((set(k), set(forcing.current[0]), set(forcing.current[1])))
        }
        _ => None,
    };
    let np = nodes.as_mut_ptr() as *mut f64;
    for q in (0..nodes.len()).step_by(4) {
        // SAFETY: nodes q..q + 4 exist; a Node is 6 f64 (`#[repr(C)]`)
        unsafe {
            let p = np.add(6 * q);
            let r = |k: usize| _mm256_loadu_pd(p.add(6 * k));
            let (m, a, px, py) = transpose4!(r(0), r(1), r(2), r(3));
            let h = |k: usize| _mm_loadu_pd(p.add(6 * k + 4));
            let b02 = _mm256_set_m128d(h(2), h(0));
            let b13 = _mm256_set_m128d(h(3), h(1));
            let fx = _mm256_unpacklo_pd(b02, b13);
            let fy = _mm256_unpackhi_pd(b02, b13);
            let im = div(one, m);
            let (v0, v1) = (mul(px, im), mul(py, im));
            let heavy = _mm256_cmp_pd::<_CMP_GT_OQ>(m, vmtol);
            let (f0, f1) = (_mm256_and_pd(heavy, fx), _mm256_and_pd(heavy, fy));
            // Forcing::solve_node
            let mdt = div(m, vdt);
            let mut rx = add(add(add(mul(mdt, v0), f0), mul(ws0, a)), mul(m, tl0));
            let mut ry = add(add(add(mul(mdt, v1), f1), mul(ws1, a)), mul(m, tl1));
            let mut alpha = mdt;
            let beta = mul(m, cor);
            if let Some((k, c0, c1)) = drag {
                let d = mul(k, a);
                alpha = add(alpha, d);
                rx = add(rx, mul(d, c0));
                ry = add(ry, mul(d, c1));
            }
            let (w0, w1) = match fixed {
                (false, false) => {
                    let det = add(mul(alpha, alpha), mul(beta, beta));
                    (
                        div(add(mul(alpha, rx), mul(beta, ry)), det),
                        div(sub(mul(alpha, ry), mul(beta, rx)), det),
                    )
                }
                (true, false) => (zero, div(ry, alpha)),
                (false, true) => (div(rx, alpha), zero),
                (true, true) => (zero, zero),
            };
            // nodes without mass keep their values
            let pos = _mm256_cmp_pd::<_CMP_GT_OQ>(m, zero);
            let npx = _mm256_blendv_pd(px, w0, pos);
            let npy = _mm256_blendv_pd(py, w1, pos);
            let nfx = _mm256_blendv_pd(fx, sub(w0, v0), pos);
            let nfy = _mm256_blendv_pd(fy, sub(w1, v1), pos);
            // back to [px, py, fx, fy] per node
            let (n0, n1, n2, n3) = transpose4!(npx, npy, nfx, nfy);
            _mm256_storeu_pd(p.add(2), n0);
            _mm256_storeu_pd(p.add(6 + 2), n1);
            _mm256_storeu_pd(p.add(12 + 2), n2);
            _mm256_storeu_pd(p.add(18 + 2), n3);
        }
    }
}

/// Nodal velocity from a mapped momentum, with the boundary conditions, into `grid2`: from the
/// nodes' `px, py` (USF) or from `grid2` itself (MUSL re-map).
fn grid_velocity(
    nodes: &[Node],
    grid2: &mut [[f64; 2]],
    grid: &Grid,
    from_grid2: bool,
    team: Option<&Team>,
) {
    let rl = grid.row_len();
    let row = |(j, r): (usize, &mut [[f64; 2]])| {
        for (i, g) in r.iter_mut().enumerate() {
            let nd = &nodes[j * rl + i];
            let (qx, qy) = if from_grid2 {
                (g[0], g[1])
            } else {
                (nd.px, nd.py)
            };
            if nd.m > 0.0 {
                let (fx, fy) = grid.fixed(i as i32 - 1, j as i32 - 1);
                *g = [
                    if fx { 0.0 } else { qx / nd.m },
                    if fy { 0.0 } else { qy / nd.m },
                ];
            } else {
                *g = [0.0, 0.0];
            }
        }
    };
    chunks_mut(team, grid2, rl, |j, r| row((j, r)));
}

/// The quadratic B-spline's boundary-modified basis at the grid sides ([`Bspline2::fold_edge`]):
/// the ghost nodes' P2G sums folded into the side and next nodes, mass, area and momentum
/// (`MOM`) and internal force (`FORCE`); the ghosts are left empty. A node whose folded mass is
/// not positive (round-off of a sum that is `>= 0`) is emptied, so that the solve skips it.
fn fold_edges<const MOM: bool, const FORCE: bool>(grid: &Grid, nodes: &mut [Node]) {
    Bspline2::for_each_edge(grid, |g, e, i| {
        let q = nodes[g];
        let fold =
            |q: f64, ne: &mut f64, ni: &mut f64| (*ne, *ni) = Bspline2::fold_edge(q, *ne, *ni);
        let (ne, ni) = (nodes[e], nodes[i]);
        let (mut ne, mut ni) = (ne, ni);
        if MOM {
            fold(q.m, &mut ne.m, &mut ni.m);
            fold(q.a, &mut ne.a, &mut ni.a);
            fold(q.px, &mut ne.px, &mut ni.px);
            fold(q.py, &mut ne.py, &mut ni.py);
        }
        if FORCE {
            fold(q.fx, &mut ne.fx, &mut ni.fx);
            fold(q.fy, &mut ne.fy, &mut ni.fy);
        }
        for nd in [&mut ne, &mut ni] {
            if !(nd.m > 0.0) {
                *nd = Node::default();
            }
        }
        nodes[e] = ne;
        nodes[i] = ni;
        let gh = &mut nodes[g];
        if MOM {
            (gh.m, gh.a, gh.px, gh.py) = (0.0, 0.0, 0.0, 0.0);
        }
        if FORCE {
            (gh.fx, gh.fy) = (0.0, 0.0);
        }
    });
}

/// After the solve, the ghosts' coefficients that make the uniform stencil of the G2P read the
/// boundary-modified field ([`Bspline2::ghost_coefficient`]): of `v^{n+1}` (`px, py`) and of its
/// increment (`fx, fy`).
fn extrapolate_edges(grid: &Grid, nodes: &mut [Node]) {
    Bspline2::for_each_edge(grid, |g, e, i| {
        let (ne, ni) = (nodes[e], nodes[i]);
        let gh = &mut nodes[g];
        gh.px = Bspline2::ghost_coefficient(ne.px, ni.px);
        gh.py = Bspline2::ghost_coefficient(ne.py, ni.py);
        gh.fx = Bspline2::ghost_coefficient(ne.fx, ni.fx);
        gh.fy = Bspline2::ghost_coefficient(ne.fy, ni.fy);
    });
}

/// [`fold_edges`] and [`extrapolate_edges`] of a second nodal field (USF, MUSL): `fold` the
/// re-mapped momentum, or extrapolate the velocity.
fn edges_g2(grid: &Grid, g2: &mut [[f64; 2]], fold: bool) {
    Bspline2::for_each_edge(grid, |g, e, i| {
        for c in 0..2 {
            if fold {
                (g2[e][c], g2[i][c]) = Bspline2::fold_edge(g2[g][c], g2[e][c], g2[i][c]);
                g2[g][c] = 0.0;
            } else {
                g2[g][c] = Bspline2::ghost_coefficient(g2[e][c], g2[i][c]);
            }
        }
    });
}

/// P2G of the points `lo..hi`: mass, momentum, area (`MOM`) and internal force (`FORCE`).
///
/// # Safety
/// The caller guarantees that no other thread writes the nodes these points touch, that the
/// points lie in the grid domain, and that the particle arrays are not resized meanwhile.
#[inline(never)]
unsafe fn p2g<S: Shape, const MOM: bool, const FORCE: bool>(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    inv_dx: f64,
) -> BandOut {
    let rl = g.row_len();
    let nodes = nodes.get();
    let mut out = BandOut::ID;
    let n = hi - lo;
    // SAFETY: the points lo..hi exist and are only read here
    let P2gIn {
        xs,
        ys,
        vxs,
        vys,
        ms,
        areas,
        th,
        st,
    } = unsafe { pv.p2g_in(lo, n) };
    for p in 0..n {
        let l = unsafe { half_width::<S>(&pv, lo + p, inv_dx) };
        let (bi, wx, dwx) = unsafe { S::eval_l((xs[p] - g.x0) * inv_dx, l[0]) };
        let (bj, wy, dwy) = unsafe { S::eval_l((ys[p] - g.y0) * inv_dx, l[1]) };
        let m = ms[p];
        let (mvx, mvy) = (m * vxs[p], m * vys[p]);
        let area = areas[p];
        let (a, b, c) = if FORCE {
            let s = st[p];
            let v = area * th[p] * inv_dx;
            (s.xx * v, s.yy * v, s.xy * v)
        } else {
            (0.0, 0.0, 0.0)
        };
        // a non-finite value entering the step is named here, at its point, before it
        // spreads through the nodes to the neighbours (one test per point: the sum of finite
        // values is finite)
        if !(mvx + mvy + a + b + c).is_finite() && out.err.is_none() {
            let q = if !(mvx + mvy).is_finite() {
                "velocity"
            } else {
                "stress"
            };
            out.fail(lo + p, Fault::NonFinite(q));
        }
        let base = g.index(bi, bj);
        for jb in 0..S::N {
            // SAFETY: the stencil of a point in the domain is in storage; no other thread writes it
            let row = unsafe { nodes.add(base + jb * rl) };
            for ia in 0..S::N {
                let nd = unsafe { &mut *row.add(ia) };
                if MOM {
                    let w = wx[ia] * wy[jb];
                    nd.m += w * m;
                    nd.px += w * mvx;
                    nd.py += w * mvy;
                    nd.a += w * area;
                }
                if FORCE {
                    let gx = dwx[ia] * wy[jb];
                    let gy = wx[ia] * dwy[jb];
                    nd.fx -= a * gx + c * gy;
                    nd.fy -= c * gx + b * gy;
                }
            }
        }
    }
    out
}

/// The checks the step's kernels need of the points: at least one, every stream as long as `x`,
/// and each point in the (closed) grid, of a known material and with at most [`MAX_CRACKS`]
/// cracks; the first point that fails is named by its id.
fn check_points(
    grid: &Grid,
    materials: &[Material],
    p: &Particles,
    shape: ShapeKind,
) -> Result<(), MpmError> {
    let n = p.len();
    if n == 0 {
        return Err(MpmError::Setup("no material points".into()));
    }
    let lens = [
        ("y", p.y.len()),
        ("vx", p.vx.len()),
        ("vy", p.vy.len()),
        ("mass", p.mass.len()),
        ("area", p.area.len()),
        ("thick", p.thick.len()),
        ("conc", p.conc.len()),
        ("len", p.len.len()),
        ("half_width", p.half_width.len()),
        ("stress", p.stress.len()),
        ("n_cracks", p.n_cracks.len()),
        ("cracks", p.cracks.len()),
        ("mat", p.mat.len()),
        ("id", p.id.len()),
    ];
    if let Some((name, len)) = lens.iter().find(|(_, l)| *l != n) {
        return Err(MpmError::Setup(format!(
            "material points: {len} values of `{name}` for {n} points (`x`); every stream needs one per point"
        )));
    }
    for k in 0..n {
        if !grid.contains(p.x[k], p.y[k]) {
            return Err(MpmError::Setup(format!(
                "material point {} at ({}, {}) m lies outside the grid [{}, {}] x [{}, {}] m",
                p.id[k],
                p.x[k],
                p.y[k],
                grid.x0,
                grid.x1(),
                grid.y0,
                grid.y1()
            )));
        }
        // GIMP's stencil spans 3 nodes per axis for half-widths up to half a cell
        let hw = p.half_width[k];
        if shape == ShapeKind::Gimp && !hw.iter().all(|&h| h > 0.0 && h <= 0.5 * grid.dx) {
            return Err(MpmError::Setup(format!(
                "material point {} has the half-width {:?} m: GIMP needs each in (0, {}] m (half a cell: at least one point per cell)",
                p.id[k],
                hw,
                0.5 * grid.dx
            )));
        }
        if p.mat[k] as usize >= materials.len() {
            return Err(MpmError::Setup(format!(
                "material point {} names material {} of {}",
                p.id[k],
                p.mat[k],
                materials.len()
            )));
        }
        if p.n_cracks[k] as usize > MAX_CRACKS {
            return Err(MpmError::Setup(format!(
                "material point {} has {} cracks: at most {MAX_CRACKS}",
                p.id[k], p.n_cracks[k]
            )));
        }
    }
    Ok(())
}

/// `n` nodes at zero (`Node::default()`), allocated zeroed: the operating system maps the pages
/// when they are first written, so node rows that no point reaches take no memory (a basin's grid
/// around a floe) and building the model writes nothing.
fn zeroed_nodes(n: usize) -> Vec<Node> {
    if n == 0 {
        return Vec::new();
    }
    let layout = std::alloc::Layout::array::<Node>(n).expect("grid size fits in memory");
    // SAFETY: the layout's size is not zero; `Node` is six `f64` (repr(C)), whose all-zero bit
    // pattern is `Node::default()`; the pointer comes from the global allocator with the layout
    // that `Vec<Node>` of capacity `n` frees with
    unsafe {
        let p = std::alloc::alloc_zeroed(layout) as *mut Node;
        if p.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(p, n, n)
    }
}

/// Zeroes the nodes of `rect` in `nodes` (rows of `rl` nodes), in chunks over the team: whole
/// rows at once where it spans them, else row by row.
fn clear_rect(team: Option<&Team>, nodes: &mut [Node], rect: NodeRect, rl: usize) {
    let ((r0, r1), (c0, c1)) = (rect.rows, rect.cols);
    if r0 >= r1 || c0 >= c1 {
        return;
    }
    let nodes = &mut nodes[r0 * rl..r1 * rl];
    if (c0, c1) == (0, rl) {
        chunks_mut(team, nodes, 4096, |_, c| zero_nodes(c));
    } else {
        chunks_mut(team, nodes, rl, |_, r| zero_nodes(&mut r[c0..c1]));
    }
}

/// Sets the nodes to `Node::default()` (all fields 0.0) as one `memset`, which takes the widest
/// stores the CPU has (`fill` stored 16 bytes at a time: 5 % of a bilinear step).
fn zero_nodes(nodes: &mut [Node]) {
    // SAFETY: `Node` is six `f64` and nothing else (repr(C)); the all-zero bit pattern is 0.0 in
    // every field, which is `Node::default()`
    unsafe { std::ptr::write_bytes(nodes.as_mut_ptr(), 0, nodes.len()) };
}

/// `x.is_finite()` as one compare (`|x| <= MAX` is false for infinities and NaN), which the fast
/// paths' per-point tests compile to more cheaply than the bit test of `is_finite`.
#[inline(always)]
fn finite_f64(x: f64) -> bool {
    x.abs() <= f64::MAX
}

/// Two `f64` lanes: a pair of adjacent node fields (`[m, a]`, `[px, py]`, `[fx, fy]`) or the
/// matching pair of point values. The bilinear P2G fast path ([`p2g_linear`]) is written
/// pairwise with it so that it compiles to 2-wide vector arithmetic; lane by lane
/// the operations are those of the scalar code, so the results are bit for bit the same.
#[derive(Copy, Clone)]
struct V2([f64; 2]);

impl std::ops::Add for V2 {
    type Output = V2;
    #[inline(always)]
    fn add(self, o: V2) -> V2 {
        V2([self.0[0] + o.0[0], self.0[1] + o.0[1]])
    }
}

impl std::ops::Sub for V2 {
    type Output = V2;
    #[inline(always)]
    fn sub(self, o: V2) -> V2 {
        V2([self.0[0] - o.0[0], self.0[1] - o.0[1]])
    }
}

impl std::ops::Neg for V2 {
    type Output = V2;
    #[inline(always)]
    fn neg(self) -> V2 {
        V2([-self.0[0], -self.0[1]])
    }
}

impl std::ops::Mul<f64> for V2 {
    type Output = V2;
    #[inline(always)]
    fn mul(self, k: f64) -> V2 {
        V2([self.0[0] * k, self.0[1] * k])
    }
}

impl Node {
    #[inline(always)]
    fn ma(&self) -> V2 {
        V2([self.m, self.a])
    }
    #[inline(always)]
    fn p(&self) -> V2 {
        V2([self.px, self.py])
    }
    #[inline(always)]
    fn f(&self) -> V2 {
        V2([self.fx, self.fy])
    }
}

/// P2G specialised to bilinear shape functions ([`Linear`]) with mass, momentum, area and internal
/// force: the P2G of USL and MUSL, whose general form is [`p2g`]`::<Linear, true, true>`.
///
/// Why: P2G is about a third of a step on the common (bilinear) scenes. As in the C reference
/// loop, the four nodal weights are formed once and the gradient weights are the signed 1D weights
/// (`dN/dX = -+N(Y)`, no multiplication by the derivative), and each node is updated in the pairs
/// `[m, a]`, `[px, py]`, `[fx, fy]` ([`V2`]). Every nodal sum takes the same terms in the same
/// order as the general path: the results are bit for bit the same.
///
/// # Safety
/// As [`p2g`].
#[inline(never)]
unsafe fn p2g_linear_scalar(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    inv_dx: f64,
) -> BandOut {
    let rl = g.row_len();
    let nodes = nodes.get();
    let mut out = BandOut::ID;
    let n = hi - lo;
    // SAFETY: the points lo..hi exist and are only read here
    let P2gIn {
        xs,
        ys,
        vxs,
        vys,
        ms,
        areas,
        th,
        st,
    } = unsafe { pv.p2g_in(lo, n) };
    /// One node of the stencil: `w` its weight, `df` the increment of its internal force (the
    /// negated term `[a gx + c gy, c gx + b gy]`).
    #[inline(always)]
    unsafe fn scatter(nd: *mut Node, w: f64, ma: V2, mv: V2, df: V2) {
        // SAFETY: (caller) the node is in storage and no other thread writes it
        let nd = unsafe { &mut *nd };
        let r = nd.ma() + ma * w;
        (nd.m, nd.a) = (r.0[0], r.0[1]);
        let r = nd.p() + mv * w;
        (nd.px, nd.py) = (r.0[0], r.0[1]);
        let r = nd.f() + df;
        (nd.fx, nd.fy) = (r.0[0], r.0[1]);
    }
    for p in 0..n {
        let (bi, wx, _) = unsafe { Linear::eval((xs[p] - g.x0) * inv_dx) };
        let (bj, wy, _) = unsafe { Linear::eval((ys[p] - g.y0) * inv_dx) };
        let m = ms[p];
        let (mvx, mvy) = (m * vxs[p], m * vys[p]);
        let area = areas[p];
        let s = st[p];
        let v = area * th[p] * inv_dx;
        let (a, b, c) = (s.xx * v, s.yy * v, s.xy * v);
        // as in `p2g`: a non-finite value is named at its point
        if !finite_f64(mvx + mvy + a + b + c) && out.err.is_none() {
            let q = if !(mvx + mvy).is_finite() {
                "velocity"
            } else {
                "stress"
            };
            out.fail(lo + p, Fault::NonFinite(q));
        }
        let (ma, mv, sx, sy) = (V2([m, area]), V2([mvx, mvy]), V2([a, c]), V2([c, b]));
        let (wx0, wx1, wy0, wy1) = (wx[0], wx[1], wy[0], wy[1]);
        let base = g.index(bi, bj);
        // Node order and weights as in `p2g` (rows jb, then columns ia; w = wx wy). Its force terms
        // `sx gx + sy gy` (gx = dwx wy, gy = wx dwy, dw = [-1, 1]) share their products: with
        // `a_j = sx wy_j`, `c_i = sy wx_i`, node (i, j) takes `+-a_j +- c_i`. Sign flips and
        // `x - y = x + (-y)` are exact, so these are the general path's values.
        let (a0, a1, c0, c1) = (sx * wy0, sx * wy1, sy * wx0, sy * wx1);
        unsafe {
            let n00 = nodes.add(base);
            let n01 = nodes.add(base + rl);
            // SAFETY: the stencil of a point in the domain is in storage; no other thread writes it
            scatter(n00, wx0 * wy0, ma, mv, a0 + c0);
            scatter(n00.add(1), wx1 * wy0, ma, mv, c1 - a0);
            scatter(n01, wx0 * wy1, ma, mv, a1 - c0);
            scatter(n01.add(1), wx1 * wy1, ma, mv, -(a1 + c1));
        }
    }
    out
}

/// [`Linear::eval`] and [`Grid::index`] for the four points whose positions (m) start at the
/// pointers `x, y` (`*const f64`), with the grid constants `[x0, y0, 1/dx, 1]` (vectors) and
/// `[rl, 1]` (i32 vectors): `(xp, yp, base, idx, wx0, wx1, wy0, wy1)`, the positions, the stencil
/// base node index (`__m128i` and `[i32; 4]`) and the 1D weights. As the scalar code:
/// `i = trunc(X + 1) - 1`, `f = X - i`. Inside AVX2 code only.
#[cfg(target_arch = "x86_64")]
macro_rules! linear_stencil4 {
    ($x:expr, $y:expr, [$vx0:expr, $vy0:expr, $vinv:expr, $one:expr], [$rl_i:expr, $one_i:expr]) => {{
        use std::arch::x86_64::*;
        let (xp, yp) = (_mm256_loadu_pd($x), _mm256_loadu_pd($y));
        let bx = _mm256_mul_pd(_mm256_sub_pd(xp, $vx0), $vinv);
        let by = _mm256_mul_pd(_mm256_sub_pd(yp, $vy0), $vinv);
        let bi = _mm_sub_epi32(_mm256_cvttpd_epi32(_mm256_add_pd(bx, $one)), $one_i);
        let bj = _mm_sub_epi32(_mm256_cvttpd_epi32(_mm256_add_pd(by, $one)), $one_i);
        let fx = _mm256_sub_pd(bx, _mm256_cvtepi32_pd(bi));
        let fy = _mm256_sub_pd(by, _mm256_cvtepi32_pd(bj));
        // base = (j + 1) rl + (i + 1), as Grid::index
        let base = _mm_add_epi32(
            _mm_mullo_epi32(_mm_add_epi32(bj, $one_i), $rl_i),
            _mm_add_epi32(bi, $one_i),
        );
        let mut idx = [0i32; 4];
        _mm_storeu_si128(idx.as_mut_ptr() as *mut __m128i, base);
        (
            xp,
            yp,
            base,
            idx,
            _mm256_sub_pd($one, fx),
            fx,
            _mm256_sub_pd($one, fy),
            fy,
        )
    }};
}

/// The stresses of four consecutive points (`*const Sym2`, twelve `f64`: `xx0 yy0 xy0 xx1 | yy1
/// xy1 xx2 yy2 | xy2 xx3 yy3 xy3`) as three vectors `(xx, yy, xy)` over the points: three loads,
/// six blends, three permutes (pure data movement). Inside AVX2 code only.
#[cfg(target_arch = "x86_64")]
macro_rules! sym4_load {
    ($p:expr) => {{
        use std::arch::x86_64::*;
        let q = $p as *const f64;
        let (m0, m1, m2) = (
            _mm256_loadu_pd(q),
            _mm256_loadu_pd(q.add(4)),
            _mm256_loadu_pd(q.add(8)),
        );
        // xx: [m0.0, m2.1, m1.2, m0.3] -> lanes 0 3 2 1; yy: [m1.0, m0.1, m2.2, m1.3] -> 1 0 3 2;
        // xy: [m2.0, m1.1, m0.2, m2.3] -> 2 1 0 3
        let t = _mm256_blend_pd::<0b0010>(_mm256_blend_pd::<0b0100>(m0, m1), m2);
        let u = _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b1001>(m0, m1), m2);
        let v = _mm256_blend_pd::<0b1001>(_mm256_blend_pd::<0b0010>(m0, m1), m2);
        (
            _mm256_permute4x64_pd::<0x6C>(t),
            _mm256_permute_pd::<0b0101>(u),
            _mm256_permute4x64_pd::<0xC6>(v),
        )
    }};
}

/// The inverse of [`sym4_load`]: three vectors `(xx, yy, xy)` over four points stored as their
/// four consecutive `Sym2` at `$p` (`*mut Sym2`): three permutes (each its own inverse), six
/// blends, three stores. Inside AVX2 code only.
#[cfg(target_arch = "x86_64")]
macro_rules! sym4_store {
    ($p:expr, $xx:expr, $yy:expr, $xy:expr) => {{
        use std::arch::x86_64::*;
        let q = $p as *mut f64;
        // t = [xx0, xx3, xx2, xx1], u = [yy1, yy0, yy3, yy2], v = [xy2, xy1, xy0, xy3]
        let t = _mm256_permute4x64_pd::<0x6C>($xx);
        let u = _mm256_permute_pd::<0b0101>($yy);
        let v = _mm256_permute4x64_pd::<0xC6>($xy);
        // [xx0 yy0 xy0 xx1], [yy1 xy1 xx2 yy2], [xy2 xx3 yy3 xy3]
        _mm256_storeu_pd(
            q,
            _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b0010>(t, u), v),
        );
        _mm256_storeu_pd(
            q.add(4),
            _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b0010>(u, v), t),
        );
        _mm256_storeu_pd(
            q.add(8),
            _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b0010>(v, t), u),
        );
    }};
}

/// The nodal force increments `[fx, fy]` of one point's stencil nodes 00, 10, 01, 11 at any
/// vector width (`[add, sub, mul, neg]`; `neg` flips the sign bit, as `-x`), lane by lane as
/// [`p2g_linear_scalar`]: 00: `a0 + c0`, 10: `c1 - a0`, 01: `a1 - c0`, 11: `-(a1 + c1)`, with
/// `a_j = [a, c] wy_j` and `c_i = [c, b] wx_i` for the stress terms `a, b, c = V [xx, yy, xy] / dx`.
/// Inside the vector kernels only.
#[cfg(target_arch = "x86_64")]
macro_rules! p2g_force_terms {
    ([$add:ident, $sub:ident, $mul:ident, $neg:ident], ($a:expr, $b:expr, $c:expr),
     [$wx0:expr, $wx1:expr, $wy0:expr, $wy1:expr]) => {{
        let (a, b, c) = ($a, $b, $c);
        let (wx0, wx1, wy0, wy1) = ($wx0, $wx1, $wy0, $wy1);
        let (ax0, ay0, ax1, ay1) = ($mul(a, wy0), $mul(c, wy0), $mul(a, wy1), $mul(c, wy1));
        let (cx0, cy0, cx1, cy1) = ($mul(c, wx0), $mul(b, wx0), $mul(c, wx1), $mul(b, wx1));
        [
            ($add(ax0, cx0), $add(ay0, cy0)),
            ($sub(cx1, ax0), $sub(cy1, ay0)),
            ($sub(ax1, cx0), $sub(ay1, cy0)),
            ($neg($add(ax1, cx1)), $neg($add(ay1, cy1))),
        ]
    }};
}

/// The scatter of [`p2g_linear_avx2`] and [`p2g_linear_avx512`]: the terms of `$lanes` points
/// (weights `w[k][l]` of node `k` for point `l`, `mam[l] = [m, area, m vx, m vy]`, force
/// increments `[fx, fy]` of node `k` in `dlo[k][l/2*2..]` for even `l`, `dhi` for odd) added to
/// the stencil nodes (`off[k]` f64 past the base node `6 idx[l]`), point by point in order. The
/// nodes of a stencil that consecutive points share (points sorted by stencil: one run per cell)
/// are loaded once, take the run's terms in registers and are stored once: each node takes the
/// same terms in the same order. Inside AVX2 code only.
#[cfg(target_arch = "x86_64")]
macro_rules! p2g_scatter_runs {
    ($np:expr, $off:expr, $idx:expr, $w:expr, $mam:expr, $dlo:expr, $dhi:expr, $lanes:expr) => {{
        use std::arch::x86_64::*;
        let (np, off, idx) = ($np, $off, &$idx);
        let mut l = 0;
        while l < $lanes {
            let base = 6 * idx[l] as usize;
            let mut acc = off.map(|o| _mm256_loadu_pd(np.add(base + o)));
            let mut accf = off.map(|o| _mm_loadu_pd(np.add(base + o + 4)));
            loop {
                let ma = _mm256_loadu_pd($mam[l].as_ptr());
                let df = if l % 2 == 0 { &$dlo } else { &$dhi };
                for k in 0..4 {
                    acc[k] =
                        _mm256_add_pd(acc[k], _mm256_mul_pd(ma, _mm256_broadcast_sd(&$w[k][l])));
                    accf[k] = _mm_add_pd(accf[k], _mm_loadu_pd(df[k].as_ptr().add(l / 2 * 2)));
                }
                l += 1;
                if l == $lanes || 6 * idx[l] as usize != base {
                    break;
                }
            }
            for k in 0..4 {
                _mm256_storeu_pd(np.add(base + off[k]), acc[k]);
                _mm_storeu_pd(np.add(base + off[k] + 4), accf[k]);
            }
        }
    }};
}

/// [`p2g_linear_scalar`] with, at the vector level `simd` ([`simd_level`]), its points in fours
/// through [`p2g_linear_avx2`] or in eights through [`p2g_linear_avx512`] and the rest (fewer than
/// the width) through the scalar loop: bit for bit the same nodal sums at every level.
///
/// # Safety
/// As [`p2g`].
unsafe fn p2g_linear(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    inv_dx: f64,
    simd: Simd,
) -> BandOut {
    #[cfg(target_arch = "x86_64")]
    if simd.on() && g.len() <= i32::MAX as usize {
        let wide = simd == Simd::Avx512;
        let vl = if wide { 8 } else { 4 };
        let mid = lo + (hi - lo) / vl * vl;
        // SAFETY: (caller) as this function's, and `simd` is at most what the CPU runs
        // (`simd_level`)
        let head = unsafe {
            if wide {
                p2g_linear_avx512(g, nodes, pv, lo, mid, inv_dx)
            } else {
                p2g_linear_avx2(g, nodes, pv, lo, mid, inv_dx)
            }
        };
        let tail = unsafe { p2g_linear_scalar(g, nodes, pv, mid, hi, inv_dx) };
        return BandOut::merge(head, tail);
    }
    let _ = simd;
    // SAFETY: as this function's
    unsafe { p2g_linear_scalar(g, nodes, pv, lo, hi, inv_dx) }
}

/// [`p2g_linear_scalar`] in AVX2 intrinsics for a multiple of four points: the per-point terms
/// (weights, momenta, the stress terms `a, b, c` and the nodal force increments) are formed for
/// four points at a time, one point per lane, then scattered point by point in order, each node
/// as one 4-wide `[m, a, px, py]` and one 2-wide `[fx, fy]` update. Every product and sum is the
/// scalar loop's (no FMA; negation by the sign bit, as `-x`), so the nodal sums are bit for bit
/// those of [`p2g`]. Why: the scalar loop is bound by its instruction count (about 150 per
/// point); this takes about a third.
///
/// # Safety
/// As [`p2g`], `hi - lo` is a multiple of four, the grid has at most `i32::MAX` nodes, and the CPU
/// has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
unsafe fn p2g_linear_avx2(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    inv_dx: f64,
) -> BandOut {
    use std::arch::x86_64::*;
    let n = hi - lo;
    debug_assert!(n.is_multiple_of(4));
    let np = nodes.get() as *mut f64;
    let rl6 = 6 * g.row_len();
    let mut out = BandOut::ID;
    // SAFETY: the points lo..hi exist and are only read here
    let inp = unsafe { pv.p2g_in(lo, n) };
    let (ms, vxs, vys) = (inp.ms, inp.vxs, inp.vys);
    let set = |v: f64| _mm256_set1_pd(v);
    let (add, sub, mul) = (
        |a, b| _mm256_add_pd(a, b),
        |a, b| _mm256_sub_pd(a, b),
        |a, b| _mm256_mul_pd(a, b),
    );
    let (one, vx0, vy0, vinv) = (set(1.0), set(g.x0), set(g.y0), set(inv_dx));
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let sign = set(-0.0);
    let vmaxf = set(f64::MAX);
    let (rl_i, one_i) = (_mm_set1_epi32(g.row_len() as i32), _mm_set1_epi32(1));
    // the four nodal weights of the four points, `w[k][lane]` (k: nodes 00, 10, 01, 11)
    let mut w = [[0.0f64; 4]; 4];
    // the chunk's terms in the order the scatter reads them: `[m, area, m vx, m vy]` of each
    // point, and the force increments `[fx, fy]` of node k for lanes 0 and 2 (`dlo[k]`) and 1
    // and 3 (`dhi[k]`)
    let off = [0, 6, rl6, rl6 + 6];
    let mut mam = [[0.0f64; 4]; 4];
    let (mut dlo, mut dhi) = ([[0.0f64; 4]; 4], [[0.0f64; 4]; 4]);
    let mut j = 0;
    while j < n {
        // SAFETY: j + 4 <= n: the loads are inside the point slices; the nodes are in storage
        // (every point lies in the domain) and no other thread writes them (caller)
        unsafe {
            let (x, y) = (inp.xs.as_ptr().add(j), inp.ys.as_ptr().add(j));
            let (_, _, _, idx, wx0, wx1, wy0, wy1) =
                linear_stencil4!(x, y, [vx0, vy0, vinv, one], [rl_i, one_i]);
            let m = _mm256_loadu_pd(ms.as_ptr().add(j));
            let mvx = mul(m, _mm256_loadu_pd(vxs.as_ptr().add(j)));
            let mvy = mul(m, _mm256_loadu_pd(vys.as_ptr().add(j)));
            let area = _mm256_loadu_pd(inp.areas.as_ptr().add(j));
            let v = mul(mul(area, _mm256_loadu_pd(inp.th.as_ptr().add(j))), vinv);
            let (sxx, syy, sxy) = sym4_load!(inp.st[j..j + 4].as_ptr());
            let (a, b, c) = (mul(sxx, v), mul(syy, v), mul(sxy, v));
            // as in `p2g`: a non-finite value is named at its point (the first in order)
            let tot = add(add(add(add(mvx, mvy), a), b), c);
            let bad = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NLE_UQ>(
                _mm256_and_pd(tot, abs_mask),
                vmaxf,
            ));
            if bad != 0 && out.err.is_none() {
                let l = bad.trailing_zeros() as usize;
                let p = j + l;
                let q = if !(ms[p] * vxs[p] + ms[p] * vys[p]).is_finite() {
                    "velocity"
                } else {
                    "stress"
                };
                out.fail(lo + p, Fault::NonFinite(q));
            }
            _mm256_storeu_pd(w[0].as_mut_ptr(), mul(wx0, wy0));
            _mm256_storeu_pd(w[1].as_mut_ptr(), mul(wx1, wy0));
            _mm256_storeu_pd(w[2].as_mut_ptr(), mul(wx0, wy1));
            _mm256_storeu_pd(w[3].as_mut_ptr(), mul(wx1, wy1));
            // the force increments of `p2g_linear_scalar`, x and y over the lanes
            let neg = |x| _mm256_xor_pd(x, sign);
            let d = p2g_force_terms!([add, sub, mul, neg], (a, b, c), [wx0, wx1, wy0, wy1]);
            for k in 0..4 {
                let (x, y) = d[k];
                _mm256_storeu_pd(dlo[k].as_mut_ptr(), _mm256_unpacklo_pd(x, y));
                _mm256_storeu_pd(dhi[k].as_mut_ptr(), _mm256_unpackhi_pd(x, y));
            }
            let (p0, p1, p2, p3) = transpose4!(m, area, mvx, mvy);
            _mm256_storeu_pd(mam[0].as_mut_ptr(), p0);
            _mm256_storeu_pd(mam[1].as_mut_ptr(), p1);
            _mm256_storeu_pd(mam[2].as_mut_ptr(), p2);
            _mm256_storeu_pd(mam[3].as_mut_ptr(), p3);
            p2g_scatter_runs!(np, off, idx, w, mam, dlo, dhi, 4);
        }
        j += 4;
    }
    out
}

/// [`p2g_linear_avx2`] with the per-point terms formed eight points at a time (AVX-512F): the same
/// operations lane by lane, then the same scatter, point by point in order, so the nodal sums are
/// bit for bit those of [`p2g`].
///
/// # Safety
/// As [`p2g_linear_avx2`], `hi - lo` is a multiple of eight and the CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f")]
unsafe fn p2g_linear_avx512(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    inv_dx: f64,
) -> BandOut {
    use std::arch::x86_64::*;
    let n = hi - lo;
    debug_assert!(n.is_multiple_of(8));
    let np = nodes.get() as *mut f64;
    let rl6 = 6 * g.row_len();
    let mut out = BandOut::ID;
    // SAFETY: the points lo..hi exist and are only read here
    let inp = unsafe { pv.p2g_in(lo, n) };
    let (ms, vxs, vys) = (inp.ms, inp.vxs, inp.vys);
    let set = |v: f64| _mm512_set1_pd(v);
    let (add, sub, mul) = (
        |a, b| _mm512_add_pd(a, b),
        |a, b| _mm512_sub_pd(a, b),
        |a, b| _mm512_mul_pd(a, b),
    );
    let (one, vx0, vy0, vinv) = (set(1.0), set(g.x0), set(g.y0), set(inv_dx));
    let abs = |a: __m512d| {
        _mm512_castsi512_pd(_mm512_and_si512(
            _mm512_castpd_si512(a),
            _mm512_set1_epi64(i64::MAX),
        ))
    };
    let neg = |a: __m512d| {
        _mm512_castsi512_pd(_mm512_xor_si512(
            _mm512_castpd_si512(a),
            _mm512_set1_epi64(i64::MIN),
        ))
    };
    let vmaxf = set(f64::MAX);
    let (rl_i, one_i) = (_mm256_set1_epi32(g.row_len() as i32), _mm256_set1_epi32(1));
    // as in `p2g_linear_avx2`, over eight lanes
    let mut w = [[0.0f64; 8]; 4];
    let off = [0, 6, rl6, rl6 + 6];
    let mut mam = [[0.0f64; 4]; 8];
    let (mut dlo, mut dhi) = ([[0.0f64; 8]; 4], [[0.0f64; 8]; 4]);
    let mut j = 0;
    while j < n {
        // SAFETY: j + 8 <= n: the loads are inside the point slices; the nodes are in storage
        // (every point lies in the domain) and no other thread writes them (caller)
        unsafe {
            let xp = _mm512_loadu_pd(inp.xs.as_ptr().add(j));
            let yp = _mm512_loadu_pd(inp.ys.as_ptr().add(j));
            // as `linear_stencil4`
            let bx = mul(sub(xp, vx0), vinv);
            let by = mul(sub(yp, vy0), vinv);
            let bi = _mm256_sub_epi32(_mm512_cvttpd_epi32(add(bx, one)), one_i);
            let bj = _mm256_sub_epi32(_mm512_cvttpd_epi32(add(by, one)), one_i);
            let fx = sub(bx, _mm512_cvtepi32_pd(bi));
            let fy = sub(by, _mm512_cvtepi32_pd(bj));
            let base = _mm256_add_epi32(
                _mm256_mullo_epi32(_mm256_add_epi32(bj, one_i), rl_i),
                _mm256_add_epi32(bi, one_i),
            );
            let mut idx = [0i32; 8];
            _mm256_storeu_si256(idx.as_mut_ptr() as *mut __m256i, base);
            let (wx0, wx1, wy0, wy1) = (sub(one, fx), fx, sub(one, fy), fy);
            let m = _mm512_loadu_pd(ms.as_ptr().add(j));
            let mvx = mul(m, _mm512_loadu_pd(vxs.as_ptr().add(j)));
            let mvy = mul(m, _mm512_loadu_pd(vys.as_ptr().add(j)));
            let area = _mm512_loadu_pd(inp.areas.as_ptr().add(j));
            let v = mul(mul(area, _mm512_loadu_pd(inp.th.as_ptr().add(j))), vinv);
            let (sxx, syy, sxy) = sym8_load(inp.st[j..j + 8].as_ptr() as *const f64);
            let (a, b, c) = (mul(sxx, v), mul(syy, v), mul(sxy, v));
            let tot = add(add(add(add(mvx, mvy), a), b), c);
            let bad = _mm512_cmp_pd_mask::<_CMP_NLE_UQ>(abs(tot), vmaxf);
            if bad != 0 && out.err.is_none() {
                let l = bad.trailing_zeros() as usize;
                let p = j + l;
                let q = if !(ms[p] * vxs[p] + ms[p] * vys[p]).is_finite() {
                    "velocity"
                } else {
                    "stress"
                };
                out.fail(lo + p, Fault::NonFinite(q));
            }
            _mm512_storeu_pd(w[0].as_mut_ptr(), mul(wx0, wy0));
            _mm512_storeu_pd(w[1].as_mut_ptr(), mul(wx1, wy0));
            _mm512_storeu_pd(w[2].as_mut_ptr(), mul(wx0, wy1));
            _mm512_storeu_pd(w[3].as_mut_ptr(), mul(wx1, wy1));
            let d = p2g_force_terms!([add, sub, mul, neg], (a, b, c), [wx0, wx1, wy0, wy1]);
            // lane pairs: dlo[k][2i..2i + 2] = [x, y] of lane 2i, dhi[k][2i..] of lane 2i + 1
            for k in 0..4 {
                let (x, y) = d[k];
                _mm512_storeu_pd(dlo[k].as_mut_ptr(), _mm512_unpacklo_pd(x, y));
                _mm512_storeu_pd(dhi[k].as_mut_ptr(), _mm512_unpackhi_pd(x, y));
            }
            let lo4 = |a: __m512d| _mm512_castpd512_pd256(a);
            let hi4 = |a: __m512d| _mm512_extractf64x4_pd::<1>(a);
            let (p0, p1, p2, p3) = transpose4!(lo4(m), lo4(area), lo4(mvx), lo4(mvy));
            let (p4, p5, p6, p7) = transpose4!(hi4(m), hi4(area), hi4(mvx), hi4(mvy));
            for (q, pq) in [p0, p1, p2, p3, p4, p5, p6, p7].into_iter().enumerate() {
                _mm256_storeu_pd(mam[q].as_mut_ptr(), pq);
            }
            p2g_scatter_runs!(np, off, idx, w, mam, dlo, dhi, 8);
        }
        j += 8;
    }
    out
}

/// The constitutive step of an intact point (no cracks) of an elastic material, or of an intact
/// decohesive point whose trial stress passes the elastic check: [`point_update`]'s inline branch,
/// bit for bit, for the scalar fast path [`g2p_usl_linear_scalar`]. Writes the stress and returns the trace of
/// the strain increment; `None` (stress untouched): the point needs the full [`point_update`].
#[inline(always)]
fn intact_update(
    mat: &Material,
    k: &Stiff,
    stress: &mut Sym2,
    l: [f64; 4],
    dt: f64,
    objective: bool,
) -> Option<f64> {
    let (de, dth) = strain_and_spin(l, dt);
    let mut s = *stress;
    if objective {
        s = rotate_intact(s, dth);
    }
    match mat {
        Material::Elastic { .. } => {
            *stress = s + k.stress(de);
            Some(de.trace())
        }
        Material::Decohesive { params, .. } => {
            let trial = s + k.stress(de);
            if trial.is_finite()
                && crate::material::failure::elastic_bound(params, trial, 1.0)
                    < crate::material::decohesive::TOL_F
            {
                *stress = trial;
                Some(de.trace())
            } else {
                None
            }
        }
        _ => None,
    }
}

/// [`point_update`] of point `p` (storage index), out of line: the slow path of
/// [`g2p_usl_linear`] (cracked points, the crack test, other materials), which thereby keeps only
/// the streams of the common path live in its loop.
///
/// # Safety
/// Point `p` exists and is written by this call only.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn point_update_at(
    mat: &Material,
    k: &Stiff,
    pv: PView,
    p: usize,
    l: [f64; 4],
    dt: f64,
    objective: bool,
) -> Result<f64, MaterialError> {
    // SAFETY: (caller) point p exists and no other thread touches it
    unsafe {
        point_update(
            mat,
            k,
            &mut *pv.stress.get().add(p),
            &mut *pv.ncr.get().add(p),
            &mut *pv.cracks.get().add(p),
            &*pv.len.get().add(p),
            &*pv.conc.get().add(p),
            &*pv.thick.get().add(p),
            l,
            dt,
            objective,
        )
    }
}

/// Points per chunk of the vectorised USL G2P ([`g2p_usl_linear`]): the chunk's scratch (its
/// velocity gradients, 2 KiB) stays in L1. At most 64 (the chunk's points are bits of a `u64`)
/// and a multiple of eight (the widest pass).
#[cfg(target_arch = "x86_64")]
const G2P_CHUNK: usize = 64;
#[cfg(target_arch = "x86_64")]
const _: () = assert!(G2P_CHUNK <= 64 && G2P_CHUNK.is_multiple_of(8));

/// The constitutive model whose intact points [`g2p_usl_linear`] updates in its vectorised pass.
#[cfg(target_arch = "x86_64")]
const MODEL_ELASTIC: u8 = 0;
#[cfg(target_arch = "x86_64")]
const MODEL_DECOHESIVE: u8 = 1;
/// Any other model: every point takes [`point_update`].
#[cfg(target_arch = "x86_64")]
const MODEL_OTHER: u8 = 2;

/// USL G2P fused with the constitutive update, specialised to bilinear shape functions
/// ([`Linear`]) and a scene of one material; the general form is [`g2p_usl`].
///
/// Why: this pass is the larger half of a step. It runs over chunks of [`G2P_CHUNK`] points in
/// two passes. The first is branch-free and runs four points at a time with AVX2 intrinsics, or
/// eight with AVX-512F, as far as the CPU has them (detected at run time, [`simd_level`]:
/// [`g2p_linear_pass1_avx2`], [`g2p_linear_pass1_avx512`]; other CPUs take the one-pass scalar
/// loop [`g2p_usl_linear_scalar`]): it interpolates the velocity, FLIP increment and velocity gradient (the four
/// nodal weights formed once; the gradient as weighted differences, as in the C reference loop),
/// moves the point, and takes the constitutive step of every point that is intact, turned by a
/// spin below the small-angle range of [`rotate_intact`] and (decohesive model) proved elastic
/// by the exp-free first test of [`crate::material::failure::elastic_bound`]. The second pass is
/// scalar: the other points take the full [`point_update`] (out of line, [`point_update_at`]) from
/// the velocity gradient the first pass kept, then every point is checked (finite stress and
/// speed, inside the domain, still in its band: the band test compares its position with the
/// band's bounds in cell units instead of recomputing its stencil row). Every value is formed by
/// the operations of [`g2p_usl`] in the same order, whichever pass and vector width form it: the
/// results are bit for bit the same.
///
/// # Safety
/// As [`g2p_usl`].
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_usl_linear(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    reach: Reach,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mat: &Material,
    simd: Simd,
) -> BandOut {
    #[cfg(target_arch = "x86_64")]
    if simd.on() && g.len() <= i32::MAX as usize {
        macro_rules! avx2 {
            ($m:expr) => {
                // SAFETY: (caller) `simd` is at most what the CPU runs (`simd_level`)
                unsafe {
                    if simd == Simd::Avx512 {
                        g2p_linear_avx512::<{ $m }>(
                            g, nodes, pv, lo, hi, reach, inv_dx, dt, cfg, mat,
                        )
                    } else {
                        g2p_linear_avx2::<{ $m }>(g, nodes, pv, lo, hi, reach, inv_dx, dt, cfg, mat)
                    }
                }
            };
        }
        return match mat {
            Material::Elastic { .. } => avx2!(MODEL_ELASTIC),
            Material::Decohesive { .. } => avx2!(MODEL_DECOHESIVE),
            _ => avx2!(MODEL_OTHER),
        };
    }
    let _ = simd;
    // SAFETY: as this function's
    unsafe { g2p_usl_linear_scalar(g, nodes, pv, lo, hi, reach, inv_dx, dt, cfg, mat) }
}

/// Most plain steps after a fused step whose summed P2G was thrown away (see `Mpm::fuse_wait`).
pub const FUSE_BACKOFF_MAX: u32 = 64;

/// Points per run of a fused G2P + P2G ([`g2p_p2g_linear`]): a run's P2G reads the streams its
/// G2P has just written while they are in the first-level cache (256 points: 20 KB).
const FUSED_RUN: usize = 256;

/// The USL G2P of band `band`'s points `lo..hi` ([`g2p_usl_linear`]) fused with the next step's
/// P2G of the same points ([`p2g_linear`], into `next`): run by run of [`FUSED_RUN`] points, the
/// G2P moves and updates the run, then, if every point of the run stayed in its band and the
/// column window (`Reach`), the P2G
/// sums the run into `next` at the points' new positions, in point order. A band's points are
/// summed in order and the bands in the coloured order of the P2G, so `next` takes the terms of
/// the next step's P2G in its order: bit for bit its sums, while the points' streams are read
/// once per step instead of twice. A run that has a point outside its reach, a fault, or a point
/// leaving the grid, and every run after it, is not summed (`unscattered`, `moved`), nor are the
/// runs of any band after that (`abandon`): the runs summed before are thrown away, and the next
/// step sorts and sums its own P2G (or, after a fault, the step ends with its error).
///
/// # Safety
/// As [`g2p_usl_linear`] for `nodes` (read only) and as [`p2g_linear`] for `next` (the bands of
/// one colour at a time, `next` a different grid of the same size).
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_p2g_linear(
    g: &Grid,
    nodes: Ptr<Node>,
    next: Ptr<Node>,
    pv: PView,
    (lo, hi): (usize, usize),
    reach: Reach,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mat: &Material,
    simd: Simd,
    abandon: &AtomicBool,
) -> BandOut {
    let mut out = BandOut::ID;
    let mut a = lo;
    while a < hi {
        let b = (a + FUSED_RUN).min(hi);
        // SAFETY: (caller) the points a..b are this call's
        let o = unsafe { g2p_usl_linear(g, nodes, pv, a, b, reach, inv_dx, dt, cfg, mat, simd) };
        out = BandOut::merge(out, o);
        // `abandon`: another band has already thrown the summed P2G away
        if out.err.is_some()
            || out.moved
            || out.n_out > 0
            || out.unscattered
            || abandon.load(Ordering::Relaxed)
        {
            out.unscattered = true;
            abandon.store(true, Ordering::Relaxed);
        } else {
            // SAFETY: every point of a..b lies in band `band` (checked by the G2P), so its
            // stencil is in the band's rows and the next band's first (caller: no other thread
            // writes them)
            let o = unsafe { p2g_linear(g, next, pv, a, b, inv_dx, simd) };
            if o.err.is_some() {
                out.unscattered = true;
                abandon.store(true, Ordering::Relaxed);
            }
        }
        a = b;
    }
    out
}

/// The vector instructions the bilinear kernels use, chosen once per run by [`simd_level`]. The
/// results are bit for bit the same at every level (each kernel takes the scalar operations in
/// their order, lane by lane).
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// Scalar loops only.
    Off,
    /// Four lanes: `p2g_linear_avx2`, `g2p_linear_avx2`, `solve_nodes_avx2`.
    Avx2,
    /// As `Avx2`, and the P2G's per-point terms and the G2P's first pass eight lanes wide
    /// (`p2g_linear_avx512`, `g2p_linear_pass1_avx512`); the grid solve stays four wide.
    Avx512,
}

impl Simd {
    /// Whether the vector kernels run (any level but `Off`).
    pub fn on(self) -> bool {
        self != Simd::Off
    }
}

/// The widest [`Simd`] level this CPU runs (x86-64: AVX2, AVX-512F), capped by the environment
/// variable `SEAICE_SIMD` (`off`: scalar, `avx2`: four lanes, `avx512`: no cap; for comparisons:
/// the results are the same either way). Another value is ignored, with a warning on stderr (once).
pub fn simd_level() -> Simd {
    let cap = match std::env::var("SEAICE_SIMD") {
        Ok(v) if v == "off" => Simd::Off,
        Ok(v) if v == "avx2" => Simd::Avx2,
        Ok(v) if v == "avx512" || v.is_empty() => Simd::Avx512,
        Ok(v) => {
            static WARNED: std::sync::Once = std::sync::Once::new();
            WARNED.call_once(|| {
                eprintln!(
                    "warning: SEAICE_SIMD={v:?} is not one of off, avx2, avx512: ignored (the widest level the CPU has)"
                )
            });
            Simd::Avx512
        }
        Err(_) => Simd::Avx512,
    };
    #[cfg(target_arch = "x86_64")]
    let have = if !std::arch::is_x86_feature_detected!("avx2") {
        Simd::Off
    } else if std::arch::is_x86_feature_detected!("avx512f") {
        Simd::Avx512
    } else {
        Simd::Avx2
    };
    #[cfg(not(target_arch = "x86_64"))]
    let have = Simd::Off;
    have.min(cap)
}

/// [`g2p_linear_body`] compiled for AVX2 (no FMA: the operations and their rounding are those of
/// the baseline build).
///
/// # Safety
/// As [`g2p_usl`], and the CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_linear_avx2<const M: u8>(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    reach: Reach,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mat: &Material,
) -> BandOut {
    // SAFETY: (caller)
    unsafe { g2p_linear_body::<M, false>(g, nodes, pv, lo, hi, reach, inv_dx, dt, cfg, mat) }
}

/// [`g2p_linear_body`] with the eight-wide first pass [`g2p_linear_pass1_avx512`].
///
/// # Safety
/// As [`g2p_usl`], and the CPU has AVX2 and AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_linear_avx512<const M: u8>(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    reach: Reach,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mat: &Material,
) -> BandOut {
    // SAFETY: (caller)
    unsafe { g2p_linear_body::<M, true>(g, nodes, pv, lo, hi, reach, inv_dx, dt, cfg, mat) }
}

/// The point streams of one chunk of [`g2p_linear_body`] (all of one length `m`, a multiple of the
/// pass's width, four or eight, and at most [`G2P_CHUNK`]) and its scratch.
#[cfg(target_arch = "x86_64")]
struct G2pChunk<'a> {
    x: &'a mut [f64],
    y: &'a mut [f64],
    vx: &'a mut [f64],
    vy: &'a mut [f64],
    area: &'a mut [f64],
    stress: &'a mut [Sym2],
    ncr: &'a [u8],
    lg: &'a mut [[f64; G2P_CHUNK]; 4],
    /// Bit `j`: point `j` of the chunk takes the full update (set by the first pass).
    slow: &'a mut u64,
}

/// The interpolation of the bilinear G2P at any vector width, lane by lane as
/// [`g2p_usl_linear_scalar`] (term for term, in its order): `[add, sub, mul]` are the width's
/// operations; `[px, py, fx, fy]` of the stencil nodes 00, 10, 01, 11 over the lanes and the
/// weights' factors `[1 - fx, fx, 1 - fy, fy]` in; the velocity `ux, uy`, the FLIP increment
/// `dux, duy` and the velocity gradient `[dvx/dx, dvx/dy, dvy/dx, dvy/dy]` (weighted
/// differences over the cell, as in the C reference loop) out. Inside the vector kernels only.
#[cfg(target_arch = "x86_64")]
macro_rules! bilinear_interp {
    ([$add:ident, $sub:ident, $mul:ident], [$n00:expr, $n10:expr, $n01:expr, $n11:expr],
     [$wx0:expr, $wx1:expr, $wy0:expr, $wy1:expr], $vinv:expr) => {{
        let (px00, py00, fx00, fy00) = $n00;
        let (px10, py10, fx10, fy10) = $n10;
        let (px01, py01, fx01, fy01) = $n01;
        let (px11, py11, fx11, fy11) = $n11;
        let (wx0, wx1, wy0, wy1) = ($wx0, $wx1, $wy0, $wy1);
        let (w00, w10, w01, w11) = (
            $mul(wx0, wy0),
            $mul(wx1, wy0),
            $mul(wx0, wy1),
            $mul(wx1, wy1),
        );
        let sum4 = |a, b, c, d| {
            $add(
                $add($add($mul(a, w00), $mul(b, w10)), $mul(c, w01)),
                $mul(d, w11),
            )
        };
        let diff = |a0, a1, b0, b1, u0, u1| {
            $mul($add($mul($sub(a1, a0), u0), $mul($sub(b1, b0), u1)), $vinv)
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
    }};
}

/// The intact constitutive step of the bilinear G2P at any vector width (`[add, sub, mul]`), lane
/// by lane as [`intact_update`]: from the velocity gradient `g` and the stress `s` over the lanes,
/// the strain increment and spin ([`strain_and_spin`]), the small-angle rotation of
/// [`rotate_small`] (when `objective`) and the elastic trial stress. Returns `(phi, tr, trial)`:
/// the rotation angle `2 dtheta` (the caller tests it against the small-angle range), the areal
/// strain `tr(de)` and the trial `(xx, yy, xy)`. `k` holds the vectors `[dt, dt/2, 1/2, 1/6,
/// -1/2, a, dnu]` ([`Stiff`]). Inside the vector kernels only.
#[cfg(target_arch = "x86_64")]
macro_rules! intact_trial {
    ([$add:ident, $sub:ident, $mul:ident], [$g0:expr, $g1:expr, $g2:expr, $g3:expr],
     ($sxx:expr, $syy:expr, $sxy:expr), $objective:expr, $k:expr) => {{
        let [vdt, hdt, half, sixth, mhalf, ka, kdnu] = $k;
        let (g0, g1, g2, g3) = ($g0, $g1, $g2, $g3);
        let (sxx, syy, sxy) = ($sxx, $syy, $sxy);
        // strain_and_spin
        let (exx, eyy, exy) = ($mul(vdt, g0), $mul(vdt, g3), $mul(hdt, $add(g1, g2)));
        let dth = $mul(hdt, $sub(g2, g1));
        // rotate_small
        let phi = $add(dth, dth);
        let p2 = $mul(phi, phi);
        let s2 = $sub(phi, $mul(phi, $mul(p2, sixth)));
        let cm = $mul(mhalf, p2);
        let (rxx, ryy, rxy) = if $objective {
            let d = $mul(half, $sub(sxx, syy));
            let dxx = $sub($mul(cm, d), $mul(s2, sxy));
            let dxy = $add($mul(s2, d), $mul(cm, sxy));
            ($add(sxx, dxx), $sub(syy, dxx), $add(sxy, dxy))
        } else {
            (sxx, syy, sxy)
        };
        // trial = s + Stiff::stress(de)
        let tr = $add(exx, eyy);
        let dnu_tr = $mul(kdnu, tr);
        let txx = $add(rxx, $add($mul(ka, exx), dnu_tr));
        let tyy = $add(ryy, $add($mul(ka, eyy), dnu_tr));
        let txy = $add(rxy, $mul(ka, exy));
        (phi, tr, (txx, tyy, txy))
    }};
}

/// The exp-free first test of [`crate::material::failure::elastic_bound`]`(prm, trial, 1.0)` at
/// any vector width (`[add, sub, mul, div, sqrt, max]`), lane by lane in its order: returns
/// `(kb1, r)`; the trial is proved elastic where `kb1 < 1` and `r < 0`. `k` holds the vectors
/// `[1/2, 1, 0, (s_m tau_sf)^2, tau_nf, kappa, 1/f'_c^2, MIN_KB]`. Inside the vector kernels only.
#[cfg(target_arch = "x86_64")]
macro_rules! elastic_bound_first {
    ([$add:ident, $sub:ident, $mul:ident, $div:ident, $sqrt:ident, $max:ident],
     ($txx:expr, $tyy:expr, $txy:expr), $k:expr) => {{
        let [half, one, zero, vsa2, vtau_nf, vkappa, vinv_fc2, vmin_kb] = $k;
        let (txx, tyy, txy) = ($txx, $tyy, $txy);
        let p = $mul(half, $add(txx, tyy));
        let d = $mul(half, $sub(txx, tyy));
        let q2 = $add($mul(d, d), $mul(txy, txy));
        let a = $div(q2, vsa2);
        let q = $sqrt(q2);
        let s1 = $add(p, q);
        let m2 = $max($sub(q, p), zero);
        let inner = $add(
            $sub($div(s1, vtau_nf), one),
            $mul($mul($mul(one, m2), m2), vinv_fc2),
        );
        let kb1 = $max($mul(vkappa, inner), vmin_kb);
        let r = $add(a, $div(kb1, $sub(one, kb1)));
        (kb1, r)
    }};
}

/// The end of the first loop of the bilinear G2P at any vector width (`[add, mul]`, the width's
/// unaligned load and store `ld`, `st`), lane by lane as [`g2p_usl_linear_scalar`]: keeps the
/// velocity gradient `g` in the chunk's scratch, blends the FLIP and PIC velocities
/// (`alpha (v_p + du) + (1 - alpha) u`) and moves the point (`x + dt u`), at lane offset `j` of
/// chunk `c` ([`G2pChunk`]). Inside the vector kernels' unsafe blocks only.
#[cfg(target_arch = "x86_64")]
macro_rules! g2p_move_store {
    ([$add:ident, $mul:ident, $ld:ident, $st:ident], $c:ident, $j:expr,
     ($ux:expr, $uy:expr, $dux:expr, $duy:expr, $g:expr), ($xp:expr, $yp:expr),
     [$valpha:expr, $vpic:expr, $vdt:expr]) => {{
        let j = $j;
        let (ux, uy, g) = ($ux, $uy, $g);
        for (r, gr) in g.into_iter().enumerate() {
            $st($c.lg[r].as_mut_ptr().add(j), gr);
        }
        let vxn = $add(
            $mul($add($ld($c.vx.as_ptr().add(j)), $dux), $valpha),
            $mul(ux, $vpic),
        );
        let vyn = $add(
            $mul($add($ld($c.vy.as_ptr().add(j)), $duy), $valpha),
            $mul(uy, $vpic),
        );
        $st($c.vx.as_mut_ptr().add(j), vxn);
        $st($c.vy.as_mut_ptr().add(j), vyn);
        $st($c.x.as_mut_ptr().add(j), $add($xp, $mul($vdt, ux)));
        $st($c.y.as_mut_ptr().add(j), $add($yp, $mul($vdt, uy)));
    }};
}

/// What the second loop of the bilinear G2P reads back of lane offset `j` of chunk `c` at any
/// vector width (its unaligned load `ld`): `([g0, g1, g2, g3], [x, y], [vx, vy])`, the velocity
/// gradient and the new position and velocity. Inside the vector kernels' unsafe blocks only.
#[cfg(target_arch = "x86_64")]
macro_rules! g2p_chunk_state {
    ($ld:ident, $c:ident, $j:expr) => {{
        let j = $j;
        let lgv = |r: usize| $ld($c.lg[r].as_ptr().add(j));
        (
            [lgv(0), lgv(1), lgv(2), lgv(3)],
            [$ld($c.x.as_ptr().add(j)), $ld($c.y.as_ptr().add(j))],
            [$ld($c.vx.as_ptr().add(j)), $ld($c.vy.as_ptr().add(j))],
        )
    }};
}

/// The first, branch-free pass of [`g2p_linear_body`] over one chunk (a multiple of four points),
/// with AVX2 intrinsics, four points at a time in the lanes: kinematics of every point, the
/// constitutive step of the points that need no more than the elastic one, and the checks of the
/// points it finishes. Lane by lane every value is formed by the operations of
/// [`g2p_usl_linear_scalar`] in its order (no FMA; `max` keeps the scalar's NaN rule: the second
/// operand): the results are bit for bit those of the scalar pass. Each stencil node is read as
/// one 32-byte load of its `[px, py, fx, fy]` and four points' loads are transposed.
///
/// # Safety
/// The stencil of every point of the chunk lies in `nodes`; the CPU has AVX2; every node index fits an `i32` (the caller checks
/// `nodes.len() <= i32::MAX`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_linear_pass1_avx2<const M: u8>(
    nodes: &[Node],
    c: G2pChunk,
    k: &Stiff,
    prm: &crate::material::DecohesiveParams,
    cst: [f64; 6],
    [x1, y1, zlo, zhi, clo, chi]: [f64; 6],
    objective: bool,
    rl: usize,
) -> (u64, f64, bool) {
    use std::arch::x86_64::*;
    let [x0, y0, inv_dx, dt, alpha, pic] = cst;
    let m = c.x.len();
    debug_assert!(m.is_multiple_of(4));
    let np = nodes.as_ptr() as *const f64;
    let set = |v: f64| _mm256_set1_pd(v);
    let (add, sub, mul) = (
        |a, b| _mm256_add_pd(a, b),
        |a, b| _mm256_sub_pd(a, b),
        |a, b| _mm256_mul_pd(a, b),
    );
    let (one, zero) = (set(1.0), _mm256_setzero_pd());
    let (vx0, vy0, vinv, vdt, valpha, vpic) =
        (set(x0), set(y0), set(inv_dx), set(dt), set(alpha), set(pic));
    let hdt = set(0.5 * dt);
    let (ka, kdnu) = (set(k.a), set(k.dnu));
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let (half, sixth, mhalf, small_lim) = (set(0.5), set(1.0 / 6.0), set(-0.5), set(1e-4));
    let sa = prm.s_m * prm.tau_sf;
    let (vsa2, vtau_nf, vkappa, vinv_fc2, vmin_kb) = (
        set(sa * sa),
        set(prm.tau_nf),
        set(prm.kappa),
        set(1.0 / (prm.fc * prm.fc)),
        set(crate::material::failure::MIN_KB),
    );
    let kv = [vdt, hdt, half, sixth, mhalf, ka, kdnu];
    let fv = [half, one, zero, vsa2, vtau_nf, vkappa, vinv_fc2, vmin_kb];
    let rl6 = 6 * rl;
    let (vx1, vy1, vzlo, vzhi, vmaxf) = (set(x1), set(y1), set(zlo), set(zhi), set(f64::MAX));
    let (vclo, vchi) = (set(clo), set(chi));
    // points for the scalar second pass (bit j: point j of the chunk), the largest squared speed
    // and whether a point left its band, over the points that need no second pass
    let (mut check, mut vmax, mut moved) = (0u64, zero, 0i32);
    let (rl_i, one_i) = (_mm_set1_epi32(rl as i32), _mm_set1_epi32(1));
    let mut j = 0;
    while j < m {
        // SAFETY: j + 4 <= m: every load and store below is inside the chunk's slices
        unsafe {
            let (x, y) = (c.x.as_ptr().add(j), c.y.as_ptr().add(j));
            let (xp, yp, base, idx, wx0, wx1, wy0, wy1) =
                linear_stencil4!(x, y, [vx0, vy0, vinv, one], [rl_i, one_i]);
            // [px, py, fx, fy] of node `off` (in f64) past each point's base node, transposed
            // to one vector per field over the four points; when the four points share their
            // stencil (points sorted by stencil: the common case), each field is one broadcast
            let same =
                _mm_movemask_epi8(_mm_cmpeq_epi32(base, _mm_shuffle_epi32::<0>(base))) == 0xFFFF;
            let field = |off: usize| {
                if same {
                    let q = np.add(6 * idx[0] as usize + off + 2);
                    return (
                        _mm256_broadcast_sd(&*q),
                        _mm256_broadcast_sd(&*q.add(1)),
                        _mm256_broadcast_sd(&*q.add(2)),
                        _mm256_broadcast_sd(&*q.add(3)),
                    );
                }
                let r = |q: usize| _mm256_loadu_pd(np.add(6 * idx[q] as usize + off + 2));
                transpose4!(r(0), r(1), r(2), r(3))
            };
            let (ux, uy, dux, duy, [g0, g1, g2, g3]) = bilinear_interp!(
                [add, sub, mul],
                [field(0), field(6), field(rl6), field(rl6 + 6)],
                [wx0, wx1, wy0, wy1],
                vinv
            );
            g2p_move_store!(
                [add, mul, _mm256_loadu_pd, _mm256_storeu_pd],
                c,
                j,
                (ux, uy, dux, duy, [g0, g1, g2, g3]),
                (xp, yp),
                [valpha, vpic, vdt]
            );
        }
        j += 4;
    }
    // the constitutive step and the checks, from what the kinematics left in the chunk (a
    // second loop over the chunk, in L1: fewer values live at once than in one loop)
    let mut j = 0;
    while j < m {
        // SAFETY: as in the first loop
        unsafe {
            let ([g0, g1, g2, g3], [xn, yn], [vxn, vyn]) = g2p_chunk_state!(_mm256_loadu_pd, c, j);
            // the stresses, de-interleaved
            let (sxx, syy, sxy) = sym4_load!(c.stress[j..j + 4].as_ptr());
            let (phi, tr, (txx, tyy, txy)) = intact_trial!(
                [add, sub, mul],
                [g0, g1, g2, g3],
                (sxx, syy, sxy),
                objective,
                kv
            );
            let small = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(phi, abs_mask), small_lim);
            let model_ok = match M {
                MODEL_ELASTIC => _mm256_castsi256_pd(_mm256_set1_epi64x(-1)),
                MODEL_DECOHESIVE => {
                    let (div, sqrt, max) = (
                        |a, b| _mm256_div_pd(a, b),
                        |a| _mm256_sqrt_pd(a),
                        |a, b| _mm256_max_pd(a, b),
                    );
                    let (kb1, r) =
                        elastic_bound_first!([add, sub, mul, div, sqrt, max], (txx, tyy, txy), fv);
                    _mm256_and_pd(
                        _mm256_cmp_pd::<_CMP_LT_OQ>(kb1, one),
                        _mm256_cmp_pd::<_CMP_LT_OQ>(r, zero),
                    )
                }
                _ => zero,
            };
            let nc = c.ncr.as_ptr().add(j) as *const u32;
            let intact = _mm256_castsi256_pd(_mm256_cmpeq_epi64(
                _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(nc.read_unaligned() as i32)),
                _mm256_setzero_si256(),
            ));
            let rot_ok = if objective {
                small
            } else {
                _mm256_castsi256_pd(_mm256_set1_epi64x(-1))
            };
            let fast = _mm256_and_pd(_mm256_and_pd(intact, rot_ok), model_ok);
            let (fxx, fyy, fxy) = (
                _mm256_blendv_pd(sxx, txx, fast),
                _mm256_blendv_pd(syy, tyy, fast),
                _mm256_blendv_pd(sxy, txy, fast),
            );
            sym4_store!(c.stress[j..j + 4].as_mut_ptr(), fxx, fyy, fxy);
            // the second pass's checks of a point done here: finite stress and speed (one test
            // of their sum), inside the domain; then its speed and band
            let sp = add(mul(vxn, vxn), mul(vyn, vyn));
            let tot = add(sp, add(add(fxx, fyy), fxy));
            let finite = _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_and_pd(tot, abs_mask), vmaxf);
            // lanes with `lo <= v <= hi`, and with `lo <= v < hi`
            let closed = |v, lo, hi| {
                _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GE_OQ>(v, lo),
                    _mm256_cmp_pd::<_CMP_LE_OQ>(v, hi),
                )
            };
            let half_open = |v, lo, hi| {
                _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GE_OQ>(v, lo),
                    _mm256_cmp_pd::<_CMP_LT_OQ>(v, hi),
                )
            };
            let inside = _mm256_and_pd(closed(xn, vx0, vx1), closed(yn, vy0, vy1));
            let done = _mm256_and_pd(fast, _mm256_and_pd(finite, inside));
            vmax = _mm256_max_pd(vmax, _mm256_and_pd(done, sp));
            // the band's rows and the window's columns, in cell units of the first stencil node
            let z = add(mul(sub(yn, vy0), vinv), one);
            let zc = add(mul(sub(xn, vx0), vinv), one);
            let in_band = _mm256_and_pd(half_open(z, vzlo, vzhi), half_open(zc, vclo, vchi));
            moved |= _mm256_movemask_pd(_mm256_andnot_pd(in_band, done));
            check |= ((!_mm256_movemask_pd(done) & 15) as u64) << j;
            let ap = _mm256_loadu_pd(c.area.as_ptr().add(j));
            let an = _mm256_blendv_pd(ap, mul(ap, add(one, tr)), fast);
            _mm256_storeu_pd(c.area.as_mut_ptr().add(j), an);
            *c.slow |= ((!_mm256_movemask_pd(fast) & 15) as u64) << j;
        }
        j += 4;
    }
    let mut v = [0.0f64; 4];
    // SAFETY: four lanes into four f64
    unsafe { _mm256_storeu_pd(v.as_mut_ptr(), vmax) };
    (check, v[0].max(v[1]).max(v[2].max(v[3])), moved != 0)
}

/// [`g2p_linear_pass1_avx2`] eight points at a time, with AVX-512 (`avx512f`) intrinsics: the same
/// operations lane by lane in the same order (no FMA; `max` with the scalar's NaN rule; blends by
/// mask instead of by sign bit), so the results are bit for bit those of the four-wide and the
/// scalar passes. Each half of the eight lanes reads its stencil nodes as [`g2p_linear_pass1_avx2`]
/// does (one broadcast per field when its four points share their stencil, else four loads and a
/// transpose); the stresses are de-interleaved and re-interleaved by two-source permutes.
///
/// # Safety
/// As [`g2p_linear_pass1_avx2`], the chunk's length is a multiple of eight and the CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_linear_pass1_avx512<const M: u8>(
    nodes: &[Node],
    c: G2pChunk,
    k: &Stiff,
    prm: &crate::material::DecohesiveParams,
    cst: [f64; 6],
    [x1, y1, zlo, zhi, clo, chi]: [f64; 6],
    objective: bool,
    rl: usize,
) -> (u64, f64, bool) {
    use std::arch::x86_64::*;
    let [x0, y0, inv_dx, dt, alpha, pic] = cst;
    let m = c.x.len();
    debug_assert!(m.is_multiple_of(8));
    let np = nodes.as_ptr() as *const f64;
    let set = |v: f64| _mm512_set1_pd(v);
    let (add, sub, mul) = (
        |a, b| _mm512_add_pd(a, b),
        |a, b| _mm512_sub_pd(a, b),
        |a, b| _mm512_mul_pd(a, b),
    );
    let (one, zero) = (set(1.0), _mm512_setzero_pd());
    let (vx0, vy0, vinv, vdt, valpha, vpic) =
        (set(x0), set(y0), set(inv_dx), set(dt), set(alpha), set(pic));
    let hdt = set(0.5 * dt);
    let (ka, kdnu) = (set(k.a), set(k.dnu));
    let abs = |a: __m512d| {
        _mm512_castsi512_pd(_mm512_and_si512(
            _mm512_castpd_si512(a),
            _mm512_set1_epi64(i64::MAX),
        ))
    };
    let (half, sixth, mhalf, small_lim) = (set(0.5), set(1.0 / 6.0), set(-0.5), set(1e-4));
    let sa = prm.s_m * prm.tau_sf;
    let (vsa2, vtau_nf, vkappa, vinv_fc2, vmin_kb) = (
        set(sa * sa),
        set(prm.tau_nf),
        set(prm.kappa),
        set(1.0 / (prm.fc * prm.fc)),
        set(crate::material::failure::MIN_KB),
    );
    let kv = [vdt, hdt, half, sixth, mhalf, ka, kdnu];
    let fv = [half, one, zero, vsa2, vtau_nf, vkappa, vinv_fc2, vmin_kb];
    let rl6 = 6 * rl;
    let (vx1, vy1, vzlo, vzhi, vmaxf) = (set(x1), set(y1), set(zlo), set(zhi), set(f64::MAX));
    let (vclo, vchi) = (set(clo), set(chi));
    let (mut check, mut vmax, mut moved) = (0u64, zero, 0u8);
    let (rl_i, one_i) = (_mm256_set1_epi32(rl as i32), _mm256_set1_epi32(1));
    // lane q of the stencil's first point of each half
    let lead = _mm256_setr_epi32(0, 0, 0, 0, 4, 4, 4, 4);
    let mut j = 0;
    while j < m {
        // SAFETY: j + 8 <= m: every load and store below is inside the chunk's slices
        unsafe {
            let xp = _mm512_loadu_pd(c.x.as_ptr().add(j));
            let yp = _mm512_loadu_pd(c.y.as_ptr().add(j));
            // as `linear_stencil4`
            let bx = mul(sub(xp, vx0), vinv);
            let by = mul(sub(yp, vy0), vinv);
            let bi = _mm256_sub_epi32(_mm512_cvttpd_epi32(add(bx, one)), one_i);
            let bj = _mm256_sub_epi32(_mm512_cvttpd_epi32(add(by, one)), one_i);
            let fx = sub(bx, _mm512_cvtepi32_pd(bi));
            let fy = sub(by, _mm512_cvtepi32_pd(bj));
            let base = _mm256_add_epi32(
                _mm256_mullo_epi32(_mm256_add_epi32(bj, one_i), rl_i),
                _mm256_add_epi32(bi, one_i),
            );
            let mut idx = [0i32; 8];
            _mm256_storeu_si256(idx.as_mut_ptr() as *mut __m256i, base);
            let (wx0, wx1, wy0, wy1) = (sub(one, fx), fx, sub(one, fy), fy);
            let eq = _mm256_movemask_epi8(_mm256_cmpeq_epi32(
                base,
                _mm256_permutevar8x32_epi32(base, lead),
            )) as u32;
            let same = [eq & 0xFFFF == 0xFFFF, eq >> 16 == 0xFFFF];
            // [px, py, fx, fy] of node `off` past each point's base node, one vector per field
            // over the four points of half `h`
            let half4 = |h: usize, off: usize| {
                let i0 = 4 * h;
                if same[h] {
                    let q = np.add(6 * idx[i0] as usize + off + 2);
                    return (
                        _mm256_broadcast_sd(&*q),
                        _mm256_broadcast_sd(&*q.add(1)),
                        _mm256_broadcast_sd(&*q.add(2)),
                        _mm256_broadcast_sd(&*q.add(3)),
                    );
                }
                let r = |q: usize| _mm256_loadu_pd(np.add(6 * idx[i0 + q] as usize + off + 2));
                transpose4!(r(0), r(1), r(2), r(3))
            };
            let join =
                |a: __m256d, b: __m256d| _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(a), b);
            let field = |off: usize| {
                let (a, b) = (half4(0, off), half4(1, off));
                (
                    join(a.0, b.0),
                    join(a.1, b.1),
                    join(a.2, b.2),
                    join(a.3, b.3),
                )
            };
            let (ux, uy, dux, duy, [g0, g1, g2, g3]) = bilinear_interp!(
                [add, sub, mul],
                [field(0), field(6), field(rl6), field(rl6 + 6)],
                [wx0, wx1, wy0, wy1],
                vinv
            );
            g2p_move_store!(
                [add, mul, _mm512_loadu_pd, _mm512_storeu_pd],
                c,
                j,
                (ux, uy, dux, duy, [g0, g1, g2, g3]),
                (xp, yp),
                [valpha, vpic, vdt]
            );
        }
        j += 8;
    }
    let mut j = 0;
    while j < m {
        // SAFETY: as in the first loop
        unsafe {
            let ([g0, g1, g2, g3], [xn, yn], [vxn, vyn]) = g2p_chunk_state!(_mm512_loadu_pd, c, j);
            let (sxx, syy, sxy) = sym8_load(c.stress[j..j + 8].as_ptr() as *const f64);
            let (phi, tr, (txx, tyy, txy)) = intact_trial!(
                [add, sub, mul],
                [g0, g1, g2, g3],
                (sxx, syy, sxy),
                objective,
                kv
            );
            let small = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(abs(phi), small_lim);
            let model_ok: __mmask8 = match M {
                MODEL_ELASTIC => 0xFF,
                MODEL_DECOHESIVE => {
                    let (div, sqrt, max) = (
                        |a, b| _mm512_div_pd(a, b),
                        |a| _mm512_sqrt_pd(a),
                        |a, b| _mm512_max_pd(a, b),
                    );
                    let (kb1, r) =
                        elastic_bound_first!([add, sub, mul, div, sqrt, max], (txx, tyy, txy), fv);
                    _mm512_cmp_pd_mask::<_CMP_LT_OQ>(kb1, one)
                        & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(r, zero)
                }
                _ => 0,
            };
            let nc = (c.ncr.as_ptr().add(j) as *const u64).read_unaligned();
            let intact = _mm512_cmpeq_epi64_mask(
                _mm512_cvtepu8_epi64(_mm_cvtsi64_si128(nc as i64)),
                _mm512_setzero_si512(),
            );
            let rot_ok: __mmask8 = if objective { small } else { 0xFF };
            let fast = intact & rot_ok & model_ok;
            let (fxx, fyy, fxy) = (
                _mm512_mask_blend_pd(fast, sxx, txx),
                _mm512_mask_blend_pd(fast, syy, tyy),
                _mm512_mask_blend_pd(fast, sxy, txy),
            );
            sym8_store(c.stress[j..j + 8].as_mut_ptr() as *mut f64, fxx, fyy, fxy);
            let sp = add(mul(vxn, vxn), mul(vyn, vyn));
            let tot = add(sp, add(add(fxx, fyy), fxy));
            let finite = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(abs(tot), vmaxf);
            let inside = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(xn, vx0)
                & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(xn, vx1)
                & _mm512_cmp_pd_mask::<_CMP_GE_OQ>(yn, vy0)
                & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(yn, vy1);
            let done = fast & finite & inside;
            vmax = _mm512_max_pd(vmax, _mm512_maskz_mov_pd(done, sp));
            let z = add(mul(sub(yn, vy0), vinv), one);
            let zc = add(mul(sub(xn, vx0), vinv), one);
            let in_band = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(z, vzlo)
                & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(z, vzhi)
                & _mm512_cmp_pd_mask::<_CMP_GE_OQ>(zc, vclo)
                & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(zc, vchi);
            moved |= !in_band & done;
            check |= ((!done) as u64) << j;
            let ap = _mm512_loadu_pd(c.area.as_ptr().add(j));
            let an = _mm512_mask_blend_pd(fast, ap, mul(ap, add(one, tr)));
            _mm512_storeu_pd(c.area.as_mut_ptr().add(j), an);
            *c.slow |= ((!fast) as u64) << j;
        }
        j += 8;
    }
    (check, _mm512_reduce_max_pd(vmax), moved != 0)
}

/// The stresses of eight consecutive points (24 `f64` at `p`: `xx_i yy_i xy_i`) as three vectors
/// `(xx, yy, xy)` over the points: three loads and six two-source permutes (pure data movement).
///
/// # Safety
/// `p` points to 24 readable `f64`; the CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn sym8_load(
    p: *const f64,
) -> (
    std::arch::x86_64::__m512d,
    std::arch::x86_64::__m512d,
    std::arch::x86_64::__m512d,
) {
    use std::arch::x86_64::*;
    // SAFETY: (caller)
    let (a, b, c) = unsafe {
        (
            _mm512_loadu_pd(p),
            _mm512_loadu_pd(p.add(8)),
            _mm512_loadu_pd(p.add(16)),
        )
    };
    // component `o` of point i is element 3i + o: the first six or five from a:b (indices 0-15),
    // the rest from c (indices 16-23, given as 8 + (e - 16) in the second permute)
    let part = |o: i64| {
        let e = |i: i64| 3 * i + o;
        let ab = |i: i64| if e(i) < 16 { e(i) } else { 0 };
        let t = _mm512_permutex2var_pd(
            a,
            _mm512_setr_epi64(ab(0), ab(1), ab(2), ab(3), ab(4), ab(5), ab(6), ab(7)),
            b,
        );
        let tc = |i: i64| if e(i) < 16 { i } else { 8 + e(i) - 16 };
        _mm512_permutex2var_pd(
            t,
            _mm512_setr_epi64(tc(0), tc(1), tc(2), tc(3), tc(4), tc(5), tc(6), tc(7)),
            c,
        )
    };
    (part(0), part(1), part(2))
}

/// The inverse of [`sym8_load`]: `(xx, yy, xy)` over eight points stored as their 24 `f64` at `p`.
///
/// # Safety
/// `p` points to 24 writable `f64`; the CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn sym8_store(
    p: *mut f64,
    xx: std::arch::x86_64::__m512d,
    yy: std::arch::x86_64::__m512d,
    xy: std::arch::x86_64::__m512d,
) {
    use std::arch::x86_64::*;
    // element e of the 24 is component e % 3 of point e / 3: xx -> index i, yy -> 8 + i (of
    // xx:yy), xy -> 8 + i in the second permute (of the first's result:xy)
    let out = |v0: i64| {
        let e = |l: i64| v0 + l;
        let first = |l: i64| match e(l) % 3 {
            0 => e(l) / 3,
            1 => 8 + e(l) / 3,
            _ => 0,
        };
        let t = _mm512_permutex2var_pd(
            xx,
            _mm512_setr_epi64(
                first(0),
                first(1),
                first(2),
                first(3),
                first(4),
                first(5),
                first(6),
                first(7),
            ),
            yy,
        );
        let second = |l: i64| if e(l) % 3 == 2 { 8 + e(l) / 3 } else { l };
        _mm512_permutex2var_pd(
            t,
            _mm512_setr_epi64(
                second(0),
                second(1),
                second(2),
                second(3),
                second(4),
                second(5),
                second(6),
                second(7),
            ),
            xy,
        )
    };
    // SAFETY: (caller)
    unsafe {
        _mm512_storeu_pd(p, out(0));
        _mm512_storeu_pd(p.add(8), out(8));
        _mm512_storeu_pd(p.add(16), out(16));
    }
}

/// The body of [`g2p_usl_linear`] for model `M` ([`MODEL_ELASTIC`], ...), its first pass four
/// points wide ([`g2p_linear_pass1_avx2`]) or, `WIDE`, eight ([`g2p_linear_pass1_avx512`]).
///
/// # Safety
/// As [`g2p_usl`]; `WIDE`: the CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_linear_body<const M: u8, const WIDE: bool>(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    reach: Reach,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mat: &Material,
) -> BandOut {
    let rl = g.row_len();
    let node_ptr = nodes;
    let nodes = nodes.get() as *const Node;
    let alpha = cfg.flip;
    let (pic, objective) = (1.0 - alpha, cfg.objective);
    let remove = cfg.on_exit == ExitPolicy::Remove;
    let k = Stiff::of(mat);
    let prm = match mat {
        Material::Decohesive { params, .. } => *params,
        _ => crate::material::DecohesiveParams::table2(),
    };
    let (x0, y0) = (g.x0, g.y0);
    let lim = PointLimits::new(g, inv_dx, reach, remove);
    let mut out = BandOut::ID;
    let n = hi - lo;
    // SAFETY: the points lo..hi exist and are written by this call only
    let (xs, ys, vxs, vys, areas, st, ncr) = unsafe { pv.linear_g2p_io(lo, n) };
    // the velocity gradient [dvx/dx, dvx/dy, dvy/dx, dvy/dy] of the chunk's points
    let mut lg = [[0.0f64; G2P_CHUNK]; 4];
    // the last points of the band, fewer than the vector width, take the scalar loop
    let nv = n - n % if WIDE { 8 } else { 4 };
    let mut c0 = 0;
    while c0 < nv {
        let m = (nv - c0).min(G2P_CHUNK);
        let c1 = c0 + m;
        let mut slow = 0u64;
        // pass 1: branch-free over the chunk; `slow`: which points take the full update
        // SAFETY: (caller) the stencil of every point in the domain is in storage, and the nodes
        // are only read while this pass runs
        let (mut check, v1, moved1) = unsafe {
            let chunk = G2pChunk {
                x: &mut xs[c0..c1],
                y: &mut ys[c0..c1],
                vx: &mut vxs[c0..c1],
                vy: &mut vys[c0..c1],
                area: &mut areas[c0..c1],
                stress: &mut st[c0..c1],
                ncr: &ncr[c0..c1],
                lg: &mut lg,
                slow: &mut slow,
            };
            let nodes = std::slice::from_raw_parts(nodes, g.len());
            let cst = [x0, y0, inv_dx, dt, alpha, pic];
            let lims = [lim.x1, lim.y1, lim.zlo, lim.zhi, lim.clo, lim.chi];
            if WIDE {
                g2p_linear_pass1_avx512::<M>(nodes, chunk, &k, &prm, cst, lims, objective, rl)
            } else {
                g2p_linear_pass1_avx2::<M>(nodes, chunk, &k, &prm, cst, lims, objective, rl)
            }
        };
        out.vmax = out.vmax.max(v1);
        out.moved |= moved1;
        // pass 2, over the points the first did not finish: the full update where needed, then
        // the checks
        while check != 0 {
            let j = check.trailing_zeros() as usize;
            check &= check - 1;
            let p = c0 + j;
            if slow & (1 << j) != 0 {
                let l = [lg[0][j], lg[1][j], lg[2][j], lg[3][j]];
                // SAFETY: point lo + p is this call's
                match unsafe { point_update_at(mat, &k, pv, lo + p, l, dt, objective) } {
                    Ok(tr) => areas[p] *= 1.0 + tr,
                    Err(e) => out.fail(lo + p, Fault::Material(e)),
                }
            }
            check_point(
                &mut out,
                &lim,
                lo + p,
                [xs[p], ys[p], vxs[p], vys[p]],
                st[p],
            );
        }
        c0 = c1;
    }
    if nv < n {
        // SAFETY: as this function's
        let tail = unsafe {
            g2p_usl_linear_scalar(g, node_ptr, pv, lo + nv, hi, reach, inv_dx, dt, cfg, mat)
        };
        out = BandOut::merge(out, tail);
    }
    out
}

/// What the bilinear USL G2P checks a point against after its step: the domain, its band and
/// what to do with a point that leaves the grid.
struct PointLimits {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    inv_dx: f64,
    /// Band `band` holds the points whose stencil row `trunc((y - y0)/dx + 1)` is in
    /// `[zlo, zhi) = [band * band_rows, (band + 1) * band_rows)`: for `z >= 0`, `trunc(z)` is in
    /// `[a, b)` (integers) iff `z` is, so the test needs no conversion.
    zlo: f64,
    zhi: f64,
    /// The column window `[c0, c1)` ([`Mpm::cols`]) as the bounds `[clo, chi) = [c0, c1 - 1)` of
    /// the first stencil node's column `trunc((x - x0)/dx + 1)` (its second is the next column).
    clo: f64,
    chi: f64,
    remove: bool,
}

/// Where the bilinear fast path's G2P must keep a point for the grids' sums to stay valid: in
/// band `band` (of `band_rows` node rows) and in the storage columns `cols` ([`Mpm::cols`]).
#[derive(Copy, Clone, Debug)]
struct Reach {
    band: usize,
    band_rows: usize,
    cols: (usize, usize),
}

impl Reach {
    fn new(band: usize, band_rows: usize, cols: (usize, usize)) -> Reach {
        Reach {
            band,
            band_rows,
            cols,
        }
    }
}

impl PointLimits {
    #[inline(always)]
    fn new(g: &Grid, inv_dx: f64, reach: Reach, remove: bool) -> PointLimits {
        let Reach {
            band,
            band_rows,
            cols: (c0, c1),
        } = reach;
        PointLimits {
            x0: g.x0,
            y0: g.y0,
            x1: g.x1(),
            y1: g.y1(),
            inv_dx,
            zlo: (band * band_rows) as f64,
            zhi: ((band + 1) * band_rows) as f64,
            clo: c0 as f64,
            chi: c1.saturating_sub(1) as f64,
            remove,
        }
    }
}

/// The checks of point `p` after its step in the bilinear USL G2P (as in [`g2p_usl`] and
/// [`check_moved`]), from its new position and velocity `[x, y, vx, vy]` and stress: one test of
/// the stress and speed on the common path (a finite sum proves every term finite), the speed into
/// `out.vmax`, then domain and band (`out.moved`).
#[inline(always)]
fn check_point(out: &mut BandOut, lim: &PointLimits, p: usize, [x, y, vx, vy]: [f64; 4], s: Sym2) {
    let sp = vx * vx + vy * vy;
    let finite = finite_f64(sp + (s.xx + s.yy + s.xy));
    if !finite {
        if !stress_ok(&s) {
            out.fail(p, Fault::NonFinite("stress"));
        }
        if !sp.is_finite() {
            out.fail(p, Fault::NonFinite("velocity"));
            return;
        }
    }
    // `sp` is finite here: a plain compare is `max`
    if sp > out.vmax {
        out.vmax = sp;
    }
    if !(x >= lim.x0 && x <= lim.x1 && y >= lim.y0 && y <= lim.y1) {
        if !(x.is_finite() && y.is_finite()) {
            out.fail(p, Fault::NonFinite("position"));
        } else if lim.remove {
            out.n_out += 1;
        } else {
            out.fail(p, Fault::Left);
        }
        return;
    }
    let z = (y - lim.y0) * lim.inv_dx + 1.0;
    let zc = (x - lim.x0) * lim.inv_dx + 1.0;
    if !(z >= lim.zlo && z < lim.zhi && zc >= lim.clo && zc < lim.chi) {
        out.moved = true;
    }
}

/// [`g2p_usl_linear`] without AVX2 (other CPUs, and `SEAICE_SIMD=off`): one scalar pass.
///
/// Here the four nodal weights are formed once, the
/// interpolated velocity, FLIP increment and velocity gradient are taken pairwise over the nodes'
/// `[px, py]` and `[fx, fy]` ([`V2`]: `[dvx/dx, dvy/dx]` and `[dvx/dy, dvy/dy]` as weighted
/// differences, as in the C reference loop), the material's stiffness is taken once, intact points
/// are updated inline ([`intact_update`]) and all others out of line ([`point_update_at`]), and
/// the band test of a moved point compares its position with the band's bounds in cell units
/// instead of recomputing its stencil row. The arithmetic is that of [`g2p_usl`], term for term:
/// the results are bit for bit the same.
///
/// # Safety
/// As [`g2p_usl`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_usl_linear_scalar(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    reach: Reach,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mat: &Material,
) -> BandOut {
    let rl = g.row_len();
    let nodes = nodes.get() as *const Node;
    let alpha = cfg.flip;
    let (pic, objective) = (1.0 - alpha, cfg.objective);
    let remove = cfg.on_exit == ExitPolicy::Remove;
    let k = Stiff::of(mat);
    let (x0, y0) = (g.x0, g.y0);
    let lim = PointLimits::new(g, inv_dx, reach, remove);
    let mut out = BandOut::ID;
    let n = hi - lo;
    // SAFETY: the points lo..hi exist and are written by this call only
    let (xs, ys, vxs, vys, areas, st, ncr) = unsafe { pv.linear_g2p_io(lo, n) };
    for p in 0..n {
        let (bi, wx, _) = unsafe { Linear::eval((xs[p] - x0) * inv_dx) };
        let (bj, wy, _) = unsafe { Linear::eval((ys[p] - y0) * inv_dx) };
        let base = g.index(bi, bj);
        // SAFETY: the stencil of a point in the domain is in storage; nodes are only read
        let (n00, n10, n01, n11) = unsafe {
            (
                &*nodes.add(base),
                &*nodes.add(base + 1),
                &*nodes.add(base + rl),
                &*nodes.add(base + rl + 1),
            )
        };
        let (wx0, wx1, wy0, wy1) = (wx[0], wx[1], wy[0], wy[1]);
        let (w00, w10, w01, w11) = (wx0 * wy0, wx1 * wy0, wx0 * wy1, wx1 * wy1);
        // [ux, uy], [dux, duy]
        let u = n00.p() * w00 + n10.p() * w10 + n01.p() * w01 + n11.p() * w11;
        let du = n00.f() * w00 + n10.f() * w10 + n01.f() * w01 + n11.f() * w11;
        // [dvx/dx, dvy/dx] and [dvx/dy, dvy/dy]
        let gx = ((n10.p() - n00.p()) * wy0 + (n11.p() - n01.p()) * wy1) * inv_dx;
        let gy = ((n01.p() - n00.p()) * wx0 + (n11.p() - n10.p()) * wx1) * inv_dx;
        let l = [gx.0[0], gy.0[0], gx.0[1], gy.0[1]];
        let v = (V2([vxs[p], vys[p]]) + du) * alpha + u * pic;
        let (vx, vy) = (v.0[0], v.0[1]);
        vxs[p] = vx;
        vys[p] = vy;
        let x = xs[p] + dt * u.0[0];
        let y = ys[p] + dt * u.0[1];
        xs[p] = x;
        ys[p] = y;
        let fast = if ncr[p] == 0 {
            intact_update(mat, &k, &mut st[p], l, dt, objective)
        } else {
            None
        };
        match fast {
            Some(tr) => areas[p] *= 1.0 + tr,
            // SAFETY: point lo + p is this call's
            None => match unsafe { point_update_at(mat, &k, pv, lo + p, l, dt, objective) } {
                Ok(tr) => areas[p] *= 1.0 + tr,
                Err(e) => out.fail(lo + p, Fault::Material(e)),
            },
        }
        check_point(&mut out, &lim, lo + p, [x, y, vx, vy], st[p]);
    }
    out
}

/// Checks a moved point: finite velocity, inside the domain, still in its band.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn check_moved<S: Shape>(
    g: &Grid,
    out: &mut BandOut,
    p: usize,
    x: f64,
    y: f64,
    ly: f64,
    vx: f64,
    vy: f64,
    band: usize,
    band_rows: usize,
    inv_dx: f64,
    remove: bool,
    finite: bool,
) {
    let sp = vx * vx + vy * vy;
    // `finite`: the caller has proved `sp` finite
    if !finite && !sp.is_finite() {
        out.fail(p, Fault::NonFinite("velocity"));
        return;
    }
    // squared speed; the root is taken once per step
    out.vmax = out.vmax.max(sp);
    if !g.contains(x, y) {
        if !(x.is_finite() && y.is_finite()) {
            out.fail(p, Fault::NonFinite("position"));
        } else if remove {
            out.n_out += 1;
        } else {
            out.fail(p, Fault::Left);
        }
        return;
    }
    // SAFETY: (x, y) is in the domain
    let row = (unsafe { S::eval_l((y - g.y0) * inv_dx, ly).0 } + 1) as usize;
    // in band `band` iff band * band_rows <= row < (band + 1) * band_rows (no integer division)
    let lo = band * band_rows;
    if row < lo || row >= lo + band_rows {
        out.moved = true;
    }
}

#[inline(always)]
fn stress_ok(s: &Sym2) -> bool {
    s.is_finite()
}

/// USL G2P fused with the constitutive update, for the points `lo..hi` of band `band`.
///
/// # Safety
/// As [`p2g`]; the points `lo..hi` are written by this call only.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_usl<S: Shape>(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    band: usize,
    band_rows: usize,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mats: &[Material],
) -> BandOut {
    let rl = g.row_len();
    let nodes = nodes.get() as *const Node;
    let alpha = cfg.flip;
    let remove = cfg.on_exit == ExitPolicy::Remove;
    let single = mats.len() == 1;
    let k0 = Stiff::of(&mats[0]);
    let mut out = BandOut::ID;
    let n = hi - lo;
    // SAFETY: the points lo..hi exist and are written by this call only
    let (xs, ys, vxs, vys, areas, lens, st, ncr, cracks, mat, conc, thick) = unsafe {
        (
            std::slice::from_raw_parts_mut(pv.x.get().add(lo), n),
            std::slice::from_raw_parts_mut(pv.y.get().add(lo), n),
            std::slice::from_raw_parts_mut(pv.vx.get().add(lo), n),
            std::slice::from_raw_parts_mut(pv.vy.get().add(lo), n),
            std::slice::from_raw_parts_mut(pv.area.get().add(lo), n),
            std::slice::from_raw_parts(pv.len.get().add(lo), n),
            std::slice::from_raw_parts_mut(pv.stress.get().add(lo), n),
            std::slice::from_raw_parts_mut(pv.ncr.get().add(lo), n),
            std::slice::from_raw_parts_mut(pv.cracks.get().add(lo), n),
            std::slice::from_raw_parts(pv.mat.get().add(lo), n),
            std::slice::from_raw_parts(pv.conc.get().add(lo), n),
            std::slice::from_raw_parts(pv.thick.get().add(lo), n),
        )
    };
    for p in 0..n {
        let hl = unsafe { half_width::<S>(&pv, lo + p, inv_dx) };
        let (bi, wx, dwx) = unsafe { S::eval_l((xs[p] - g.x0) * inv_dx, hl[0]) };
        let (bj, wy, dwy) = unsafe { S::eval_l((ys[p] - g.y0) * inv_dx, hl[1]) };
        let base = g.index(bi, bj);
        let (mut ux, mut uy, mut dux, mut duy) = (0.0, 0.0, 0.0, 0.0);
        let mut l = [0.0; 4];
        if S::LINEAR {
            // bilinear: the gradient is a weighted difference of the nodal values (as the C loop)
            // SAFETY: the stencil of a point in the domain is in storage; nodes are only read
            let (n00, n10, n01, n11) = unsafe {
                (
                    &*nodes.add(base),
                    &*nodes.add(base + 1),
                    &*nodes.add(base + rl),
                    &*nodes.add(base + rl + 1),
                )
            };
            let (w00, w10, w01, w11) = (wx[0] * wy[0], wx[1] * wy[0], wx[0] * wy[1], wx[1] * wy[1]);
            ux = w00 * n00.px + w10 * n10.px + w01 * n01.px + w11 * n11.px;
            uy = w00 * n00.py + w10 * n10.py + w01 * n01.py + w11 * n11.py;
            dux = w00 * n00.fx + w10 * n10.fx + w01 * n01.fx + w11 * n11.fx;
            duy = w00 * n00.fy + w10 * n10.fy + w01 * n01.fy + w11 * n11.fy;
            l[0] = ((n10.px - n00.px) * wy[0] + (n11.px - n01.px) * wy[1]) * inv_dx;
            l[1] = ((n01.px - n00.px) * wx[0] + (n11.px - n10.px) * wx[1]) * inv_dx;
            l[2] = ((n10.py - n00.py) * wy[0] + (n11.py - n01.py) * wy[1]) * inv_dx;
            l[3] = ((n01.py - n00.py) * wx[0] + (n11.py - n10.py) * wx[1]) * inv_dx;
        } else {
            for jb in 0..S::N {
                // SAFETY: the stencil of a point in the domain is in storage; nodes are only read
                let row = unsafe { nodes.add(base + jb * rl) };
                for ia in 0..S::N {
                    let nd = unsafe { &*row.add(ia) };
                    let w = wx[ia] * wy[jb];
                    let gx = dwx[ia] * wy[jb];
                    let gy = wx[ia] * dwy[jb];
                    ux += w * nd.px;
                    uy += w * nd.py;
                    dux += w * nd.fx;
                    duy += w * nd.fy;
                    l[0] += nd.px * gx;
                    l[1] += nd.px * gy;
                    l[2] += nd.py * gx;
                    l[3] += nd.py * gy;
                }
            }
            for v in &mut l {
                *v *= inv_dx;
            }
        }
        let vx = alpha * (vxs[p] + dux) + (1.0 - alpha) * ux;
        let vy = alpha * (vys[p] + duy) + (1.0 - alpha) * uy;
        vxs[p] = vx;
        vys[p] = vy;
        let x = xs[p] + dt * ux;
        let y = ys[p] + dt * uy;
        xs[p] = x;
        ys[p] = y;
        // one material (the common case): no per-point material index load
        let (m, k) = if single {
            (&mats[0], k0)
        } else {
            let m = &mats[mat[p] as usize];
            (m, Stiff::of(m))
        };
        match point_update(
            m,
            &k,
            &mut st[p],
            &mut ncr[p],
            &mut cracks[p],
            &lens[p],
            &conc[p],
            &thick[p],
            l,
            dt,
            cfg.objective,
        ) {
            Ok(tr) => areas[p] *= 1.0 + tr,
            Err(e) => out.fail(lo + p, Fault::Material(e)),
        }
        // one test of the stress and speed on the common path: a finite sum proves every term
        // finite; otherwise the checks one by one, in the order of the faults
        let s = st[p];
        let finite = (vx * vx + vy * vy + (s.xx + s.yy + s.xy)).is_finite();
        if !finite && !stress_ok(&s) {
            out.fail(lo + p, Fault::NonFinite("stress"));
        }
        check_moved::<S>(
            g,
            &mut out,
            lo + p,
            x,
            y,
            hl[1],
            vx,
            vy,
            band,
            band_rows,
            inv_dx,
            remove,
            finite,
        );
    }
    out
}

/// Velocity and position update from the nodes (USF's last pass).
///
/// # Safety
/// As [`g2p_usl`].
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn g2p_move<S: Shape>(
    g: &Grid,
    nodes: Ptr<Node>,
    pv: PView,
    lo: usize,
    hi: usize,
    band: usize,
    band_rows: usize,
    inv_dx: f64,
    dt: f64,
    alpha: f64,
    remove: bool,
) -> BandOut {
    let rl = g.row_len();
    let nodes = nodes.get() as *const Node;
    let mut out = BandOut::ID;
    for p in lo..hi {
        unsafe {
            let px = &mut *pv.x.get().add(p);
            let py = &mut *pv.y.get().add(p);
            let hl = half_width::<S>(&pv, p, inv_dx);
            let (bi, wx, _) = S::eval_l((*px - g.x0) * inv_dx, hl[0]);
            let (bj, wy, _) = S::eval_l((*py - g.y0) * inv_dx, hl[1]);
            let base = g.index(bi, bj);
            let (mut ux, mut uy, mut dux, mut duy) = (0.0, 0.0, 0.0, 0.0);
            for jb in 0..S::N {
                let row = nodes.add(base + jb * rl);
                for ia in 0..S::N {
                    let nd = &*row.add(ia);
                    let w = wx[ia] * wy[jb];
                    ux += w * nd.px;
                    uy += w * nd.py;
                    dux += w * nd.fx;
                    duy += w * nd.fy;
                }
            }
            let vx = &mut *pv.vx.get().add(p);
            let vy = &mut *pv.vy.get().add(p);
            *vx = alpha * (*vx + dux) + (1.0 - alpha) * ux;
            *vy = alpha * (*vy + duy) + (1.0 - alpha) * uy;
            *px += dt * ux;
            *py += dt * uy;
            check_moved::<S>(
                g, &mut out, p, *px, *py, hl[1], *vx, *vy, band, band_rows, inv_dx, remove, false,
            );
        }
    }
    out
}

/// MUSL: velocity update from the solved nodes, the interpolated grid velocity kept for the
/// position update, and the updated momentum re-mapped into `g2` (coloured like P2G).
///
/// # Safety
/// As [`p2g`] for `g2`; as [`g2p_usl`] for the points.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn musl_remap<S: Shape>(
    g: &Grid,
    nodes: Ptr<Node>,
    g2: Ptr<[f64; 2]>,
    pv: PView,
    lo: usize,
    hi: usize,
    inv_dx: f64,
    alpha: f64,
) {
    let rl = g.row_len();
    let nodes = nodes.get() as *const Node;
    let g2 = g2.get();
    for p in lo..hi {
        unsafe {
            let hl = half_width::<S>(&pv, p, inv_dx);
            let (bi, wx, _) = S::eval_l((*pv.x.get().add(p) - g.x0) * inv_dx, hl[0]);
            let (bj, wy, _) = S::eval_l((*pv.y.get().add(p) - g.y0) * inv_dx, hl[1]);
            let base = g.index(bi, bj);
            let (mut ux, mut uy, mut dux, mut duy) = (0.0, 0.0, 0.0, 0.0);
            for jb in 0..S::N {
                let row = nodes.add(base + jb * rl);
                for ia in 0..S::N {
                    let nd = &*row.add(ia);
                    let w = wx[ia] * wy[jb];
                    ux += w * nd.px;
                    uy += w * nd.py;
                    dux += w * nd.fx;
                    duy += w * nd.fy;
                }
            }
            let vx = &mut *pv.vx.get().add(p);
            let vy = &mut *pv.vy.get().add(p);
            *vx = alpha * (*vx + dux) + (1.0 - alpha) * ux;
            *vy = alpha * (*vy + duy) + (1.0 - alpha) * uy;
            *pv.gvx.get().add(p) = ux;
            *pv.gvy.get().add(p) = uy;
            let m = *pv.mass.get().add(p);
            let (qx, qy) = (m * *vx, m * *vy);
            for jb in 0..S::N {
                let row = g2.add(base + jb * rl);
                for ia in 0..S::N {
                    let w = wx[ia] * wy[jb];
                    let q = &mut *row.add(ia);
                    q[0] += w * qx;
                    q[1] += w * qy;
                }
            }
        }
    }
}

/// Constitutive update from the velocity field `g2` (USF before the forces; MUSL after the
/// re-map, which then also moves the points by the kept grid velocity: `MOVE`).
///
/// # Safety
/// As [`g2p_usl`].
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn stress_pass<S: Shape, const MOVE: bool>(
    g: &Grid,
    g2: Ptr<[f64; 2]>,
    pv: PView,
    lo: usize,
    hi: usize,
    band: usize,
    band_rows: usize,
    inv_dx: f64,
    dt: f64,
    cfg: &SolverConfig,
    mats: &[Material],
) -> BandOut {
    let rl = g.row_len();
    let g2 = g2.get() as *const [f64; 2];
    let remove = cfg.on_exit == ExitPolicy::Remove;
    let mut out = BandOut::ID;
    for p in lo..hi {
        unsafe {
            let px = &mut *pv.x.get().add(p);
            let py = &mut *pv.y.get().add(p);
            let hl = half_width::<S>(&pv, p, inv_dx);
            let (bi, wx, dwx) = S::eval_l((*px - g.x0) * inv_dx, hl[0]);
            let (bj, wy, dwy) = S::eval_l((*py - g.y0) * inv_dx, hl[1]);
            let base = g.index(bi, bj);
            let mut l = [0.0; 4];
            for jb in 0..S::N {
                let row = g2.add(base + jb * rl);
                for ia in 0..S::N {
                    let v = &*row.add(ia);
                    let gx = dwx[ia] * wy[jb] * inv_dx;
                    let gy = wx[ia] * dwy[jb] * inv_dx;
                    l[0] += v[0] * gx;
                    l[1] += v[0] * gy;
                    l[2] += v[1] * gx;
                    l[3] += v[1] * gy;
                }
            }
            let s = &mut *pv.stress.get().add(p);
            let mat = &mats[*pv.mat.get().add(p) as usize];
            match point_update(
                mat,
                &Stiff::of(mat),
                s,
                &mut *pv.ncr.get().add(p),
                &mut *pv.cracks.get().add(p),
                &*pv.len.get().add(p),
                &*pv.conc.get().add(p),
                &*pv.thick.get().add(p),
                l,
                dt,
                cfg.objective,
            ) {
                Ok(tr) => *pv.area.get().add(p) *= 1.0 + tr,
                Err(e) => out.fail(p, Fault::Material(e)),
            }
            if !stress_ok(s) {
                out.fail(p, Fault::NonFinite("stress"));
            }
            if MOVE {
                *px += dt * *pv.gvx.get().add(p);
                *py += dt * *pv.gvy.get().add(p);
                check_moved::<S>(
                    g,
                    &mut out,
                    p,
                    *px,
                    *py,
                    hl[1],
                    *pv.vx.get().add(p),
                    *pv.vy.get().add(p),
                    band,
                    band_rows,
                    inv_dx,
                    remove,
                    false,
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in [0, 1) from a xorshift64 generator seeded with `seed` (reproducible).
    fn uniform(mut r: u64) -> impl FnMut() -> f64 {
        move || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn spin_rotates_a_prestressed_point_objectively() {
        // rigid spin w (1/s): L = [[0, -w], [w, 0]]; after total angle theta the stress must be
        // R(theta) sigma_0 R(theta)^T, with no change of invariants
        let mat = Material::preset("elastic").unwrap();
        let mut st = PointState {
            stress: Sym2::new(-1000.0, 0.0, 0.0),
            ..Default::default()
        };
        let w = 1e-3;
        let dt = 1.0;
        let nsteps = (std::f64::consts::FRAC_PI_2 / (w * dt)).round() as usize;
        for _ in 0..nsteps {
            advance_state(&mat, &mut st, [0.0, -w, w, 0.0], dt, 1.0, true).unwrap();
        }
        let th = nsteps as f64 * w * dt;
        let exact = Sym2::new(-1000.0, 0.0, 0.0).rotated(th);
        assert!(
            (st.stress - exact).norm() < 1e-9,
            "{:?} vs {:?}",
            st.stress,
            exact
        );
        assert!((st.stress.yy + 1000.0).abs() < 1e-3);
        // without the rotation the stress would not turn
        let mut st2 = PointState {
            stress: Sym2::new(-1000.0, 0.0, 0.0),
            ..Default::default()
        };
        for _ in 0..nsteps {
            advance_state(&mat, &mut st2, [0.0, -w, w, 0.0], dt, 1.0, false).unwrap();
        }
        assert_eq!(st2.stress, Sym2::new(-1000.0, 0.0, 0.0));
    }

    #[test]
    fn intact_rotation_is_the_exact_rotation_to_round_off() {
        let s0 = Sym2::new(-1234.5, 678.25, -321.125);
        let scale = s0.norm();
        // on both sides of the polynomial's range |2 dth| < 1e-4, against R sigma R^T by sin_cos
        for &dth in &[
            1e-12,
            -3e-9,
            2e-7,
            -1e-6,
            4.9e-5,
            -4.99999e-5,
            5.0e-5,
            5.1e-5,
            -1e-3,
            0.3,
            -2.0,
        ] {
            let r = rotate_intact(s0, dth);
            let exact = s0.rotated(dth);
            assert!(
                (r - exact).norm() <= 4.0 * f64::EPSILON * scale,
                "dth {dth}: {r:?} vs {exact:?}"
            );
        }
        // zero spin: bit for bit unchanged (also a negative zero)
        assert_eq!(rotate_intact(s0, 0.0), s0);
        assert_eq!(rotate_intact(s0, -0.0), s0);
        // many small turns: the invariants stay (orthogonal to round-off) and the angle adds up
        let (n, dth) = (100_000, 1.5e-5);
        let mut s = s0;
        for _ in 0..n {
            s = rotate_intact(s, dth);
        }
        let exact = s0.rotated(n as f64 * dth);
        assert!((s - exact).norm() < 1e-10 * scale, "{s:?} vs {exact:?}");
        assert!((s.trace() - s0.trace()).abs() < 1e-10 * scale);
    }

    /// A model of `mpm/leads-parallel.toml` (800 points with cracks) with `solver.threads = t`;
    /// `team`: give it a 2-thread team whatever the machine has.
    /// The benchmark's block (`mpm/bench-block.toml`) with cells of `cell` m and `threads`.
    fn block_model(cell: f64, threads: usize) -> Mpm {
        let text = include_str!("../../mpm/bench-block.toml");
        let path = std::path::Path::new("mpm/bench-block.toml");
        let sets = [
            format!("grid.cell={cell:e}"),
            format!("solver.threads={threads}"),
        ];
        let s = crate::scene::load_scene_text(text, path, &sets).unwrap();
        crate::mpm::run::build(&s, None).unwrap()
    }

    /// `m` with a second, identical material for every other point: its steps take the general
    /// G2P (several materials), with the whole grid width.
    fn with_general_g2p(mut m: Mpm) -> Mpm {
        m.materials.push(m.materials[0]);
        for p in (0..m.particles.len()).step_by(2) {
            m.particles.mat[p] = 1;
        }
        m
    }

    /// `k` plain steps of `m` at its stable time step.
    fn run_steps(m: &mut Mpm, k: usize) {
        for _ in 0..k {
            let dt = m.stable_dt();
            m.step(dt).unwrap();
        }
    }

    fn leads_model(t: usize, team: bool) -> Mpm {
        let text = include_str!("../../mpm/leads-parallel.toml");
        let path = std::path::Path::new("mpm/leads-parallel.toml");
        let s =
            crate::scene::load_scene_text(text, path, &[format!("solver.threads={t}")]).unwrap();
        let mut m = crate::mpm::run::build(&s, None).unwrap();
        if team {
            m.team = Some(Team::new(2).unwrap());
        }
        m
    }

    #[test]
    fn automatic_threads_follow_the_cost_of_a_serial_step() {
        let (slow, fast) = (4.0 * AUTO_PARALLEL_SECONDS, 0.25 * AUTO_PARALLEL_SECONDS);
        let mut m = leads_model(0, true);
        let n = m.particles.len();
        assert!(n < AUTO_PARALLEL_POINTS);
        assert!(!m.parallel, "a small model starts serial");
        // single slow steps (noise) do not switch; a run of them does
        for _ in 0..10 {
            m.choose_threads(slow, n);
            m.choose_threads(fast, n);
        }
        assert!(!m.parallel);
        for k in 0..AUTO_SLOW_STEPS {
            assert!(!m.parallel, "switched after {k} slow steps");
            m.choose_threads(slow, n);
        }
        assert!(m.parallel);
        // in parallel, one serial step in AUTO_PROBE_EVERY re-measures ...
        for _ in 0..AUTO_PROBE_EVERY - 1 {
            m.choose_threads(fast, n);
            assert!(m.parallel);
        }
        m.choose_threads(fast, n);
        assert!(!m.parallel, "no probe step");
        // ... and a cheap serial step keeps the run serial
        m.choose_threads(fast, n);
        assert!(!m.parallel);
        // many points: always the team
        m.choose_threads(0.0, AUTO_PARALLEL_POINTS);
        assert!(m.parallel);
        // explicit counts are not touched
        let mut one = leads_model(1, false);
        for _ in 0..2 * AUTO_SLOW_STEPS {
            one.choose_threads(slow, n);
        }
        assert!(!one.parallel && one.team.is_none());
        let mut two = leads_model(2, false);
        assert!(two.parallel);
        for _ in 0..2 * AUTO_PROBE_EVERY {
            two.choose_threads(fast, n);
        }
        assert!(two.parallel);
    }

    #[test]
    fn the_general_g2p_over_pieces_matches_the_bilinear_fast_path_bitwise() {
        // the throughput block at 51,200 points: bands of 2,560 points, more than one PIECE
        let mut fast = block_model(5e-3, 2);
        let mut general = with_general_g2p(block_model(5e-3, 2));
        let n = general.particles.len();
        assert_eq!(n, 51_200);
        for _ in 0..5 {
            let dt = fast.stable_dt();
            fast.step(dt).unwrap();
            general.step(dt).unwrap();
        }
        assert!(fast.bands.windows(2).any(|w| w[1] - w[0] > PIECE));
        let state = |q: &Particles, p: usize| {
            let st = q.stress[p];
            [
                q.x[p], q.y[p], q.vx[p], q.vy[p], q.area[p], st.xx, st.yy, st.xy,
            ]
            .map(f64::to_bits)
        };
        for p in 0..n {
            let (a, b) = (state(&fast.particles, p), state(&general.particles, p));
            assert_eq!(a, b, "point {p}");
        }
    }

    /// The streams of the points a step writes, bit for bit, and their cracks (`Debug` prints
    /// each `f64` exactly).
    fn point_bits(m: &Mpm) -> (Vec<u64>, String) {
        let p = &m.particles;
        let mut v = Vec::with_capacity(9 * p.len());
        for k in 0..p.len() {
            let s = p.stress[k];
            v.extend(
                [
                    p.x[k], p.y[k], p.vx[k], p.vy[k], p.area[k], s.xx, s.yy, s.xy, p.len[k],
                ]
                .map(f64::to_bits),
            );
            v.push(p.id[k] as u64);
        }
        let cracked = (0..p.len())
            .filter(|&k| p.n_cracks[k] > 0)
            .map(|k| format!("{} {:?}", p.n_cracks[k], p.cracks[k]))
            .collect();
        (v, cracked)
    }

    #[test]
    fn ordered_bands_start_an_odd_band_after_its_even_neighbours_only() {
        use std::sync::Mutex;
        use std::sync::atomic::AtomicUsize;
        let team = Team::new(2).unwrap();
        for nb in [1, 2, 7, 10] {
            for t in [None, Some(&team)] {
                let done: Vec<AtomicBool> = (0..nb).map(|_| AtomicBool::new(true)).collect();
                let clock = AtomicUsize::new(0);
                let log = Mutex::new(vec![(0, 0); nb]);
                let out = Mpm::over_bands_ordered(t, &done, |b| {
                    let start = clock.fetch_add(1, Ordering::SeqCst);
                    if b % 2 == 0 {
                        // slow even bands: an odd band that did not wait would start first
                        std::thread::sleep(std::time::Duration::from_millis(3 + b as u64));
                    }
                    let end = clock.fetch_add(1, Ordering::SeqCst);
                    log.lock().unwrap()[b] = (start, end);
                    BandOut {
                        vmax: b as f64,
                        ..BandOut::ID
                    }
                });
                assert_eq!(out.vmax, (nb - 1) as f64, "every band ran");
                let log = log.into_inner().unwrap();
                for b in (1..nb).step_by(2) {
                    for e in [b - 1, b + 1] {
                        if e < nb {
                            assert!(
                                log[b].0 > log[e].1,
                                "{nb} bands: band {b} began before {e} ended: {log:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn fused_steps_match_plain_steps_bitwise() {
        // the throughput block at 51,200 points, 1 and 2 threads, every vector level the CPU
        // has: fused steps (Stepper) against plain ones, with changes to the points between
        // runs of fused steps (which must not see a stale grid, nor a stale uniform mass and
        // thickness: one for all points in the first run, not after it)
        for threads in [1, 2] {
            for simd in [Simd::Off, Simd::Avx2, Simd::Avx512] {
                if simd > simd_level() {
                    continue;
                }
                let mut plain = block_model(5e-3, threads);
                let mut fused = block_model(5e-3, threads);
                plain.simd = simd;
                fused.simd = simd;
                for round in 0..3 {
                    let mut st = fused.stepper();
                    assert_eq!(st.uniform.is_some(), round == 0, "round {round}");
                    for k in 0..12 {
                        let dt = plain.stable_dt();
                        assert_eq!(dt.to_bits(), st.stable_dt().to_bits());
                        plain.step(dt).unwrap();
                        st.step(dt).unwrap();
                        assert_eq!(plain.nodes.len(), st.nodes.len());
                        assert_eq!(
                            point_bits(&plain),
                            point_bits(&st),
                            "{threads} threads, {simd:?}, round {round}, step {k}"
                        );
                    }
                    drop(st);
                    // between runs: a kick to some points (the next step must see it), and
                    // thicker and heavier ice at others
                    for p in (round..plain.particles.len()).step_by(97) {
                        plain.particles.vx[p] += 0.01;
                        fused.particles.vx[p] += 0.01;
                    }
                    for p in (round..plain.particles.len()).step_by(89) {
                        for m in [&mut plain, &mut fused] {
                            m.particles.thick[p] *= 1.5;
                            m.particles.mass[p] *= 1.25;
                        }
                    }
                }
                // the fused path ran: most steps started from a P2G summed the step before
                assert!(
                    fused.fused_steps() >= 24,
                    "{} fused steps of 36",
                    fused.fused_steps()
                );
                assert_eq!(plain.fused_steps(), 0);
            }
        }
    }

    #[test]
    fn the_column_window_follows_points_that_leave_it_sideways() {
        // the benchmark's block (8,192 points) and two clusters of 16 points above it, in one
        // cell each (so that the vector passes take them), thrown left and right at 200 m/s (a
        // cluster alone on its nodes moves with its own velocity): they leave the column window
        // of the first sort within a few dozen steps and stop at the side walls. The windowed
        // fused steps must give the results of the general G2P (a second, identical material for
        // half the points: no window) at every vector level, and no node outside the bounds may
        // hold a value after any step.
        for (threads, simd) in [(1, Simd::Off), (1, Simd::Avx2), (2, Simd::Avx512)] {
            if simd > simd_level() {
                continue;
            }
            let mut fast = block_model(0.0125, threads);
            let mut general = with_general_g2p(block_model(0.0125, threads));
            for m in [&mut fast, &mut general] {
                m.simd = simd;
                for k in 0..32 {
                    let p = 97 * k;
                    let right = k < 16;
                    let q = (k % 16) as f64;
                    m.particles.x[p] = if right { 0.88 } else { 0.12 } + 4e-4 * (q % 4.0);
                    m.particles.y[p] = if right { 0.8 } else { 0.9 } + 4e-4 * (q / 4.0).floor();
                    m.particles.vx[p] = if right { 200.0 } else { -200.0 };
                    m.particles.vy[p] = 0.0;
                }
            }
            let rl = fast.grid.row_len();
            let mut st = fast.stepper();
            let mut windows = vec![];
            for k in 0..90 {
                let what = format!("{threads} threads, {simd:?}, step {k}");
                step_alike(&mut general, &mut st, &what);
                grid_invariants(st.mpm);
                if windows.last() != Some(&st.cols) {
                    windows.push(st.cols);
                }
            }
            let fused = st.fused_steps();
            drop(st);
            assert_eq!(
                general.cols,
                (0, rl),
                "the general G2P's window is the whole width"
            );
            // the block alone spans storage columns 9..74 (of 83), the clusters 71..12
            assert!(windows[0].1 - windows[0].0 < rl - 6, "{windows:?}");
            let last = windows[windows.len() - 1];
            assert!(
                last.0 < windows[0].0 && last.1 > windows[0].1,
                "the window did not follow the points: {windows:?}"
            );
            // a step whose points left the window is followed by one that sums its own P2G
            assert!(fused > 60 && fused < 89, "{fused} fused steps of 90");
        }
    }

    #[test]
    fn points_changed_through_particles_mut_are_checked_and_sorted_before_the_next_step() {
        let mut m = block_model(0.0125, 2);
        run_steps(&mut m, 5);
        // every point in the band of its stencil row, and the grid's bookkeeping
        let banded = |m: &Mpm| {
            let per_band = (m.band_rows * m.grid.row_len()) as u32;
            (0..m.bands.len() - 1).all(|b| {
                (m.bands[b]..m.bands[b + 1]).all(|p| {
                    let k = m.stencil_key(
                        m.particles.x[p],
                        m.particles.y[p],
                        m.particles.half_width[p],
                    );
                    (k / per_band) as usize == b
                })
            })
        };
        // points moved across bands and sideways out of the column window, between steps
        let dx = m.grid.dx;
        let n = m.particles().len();
        for p in (0..n).step_by(7) {
            let q = m.particles_mut();
            q.y[p] += 5.0 * dx;
            q.x[p] -= 3.0 * dx;
        }
        assert!(!banded(&m));
        let dt = m.stable_dt();
        m.step(dt).unwrap();
        assert!(banded(&m), "the step did not sort the moved points");
        grid_invariants(&mut m);
        // points the kernels cannot take: a setup error naming them, before anything runs
        let id = m.particles().id[3];
        let x = m.particles().x[3];
        let steps = m.counters.steps;
        m.particles_mut().x[3] = m.grid.x1() + 1.0;
        let e = m.step(dt).unwrap_err().to_string();
        assert!(
            e.contains(&format!("material point {id} at")) && e.contains("outside the grid"),
            "{e}"
        );
        m.particles_mut().x[3] = f64::NAN;
        let e = m.step(dt).unwrap_err().to_string();
        assert!(e.contains("outside the grid"), "{e}");
        m.particles_mut().x[3] = x;
        let a = m.particles_mut().area.pop().unwrap();
        let e = m.step(dt).unwrap_err().to_string();
        assert!(
            e.contains("`area`") && e.contains(&format!("{n} points")),
            "{e}"
        );
        m.particles_mut().area.push(a);
        m.particles_mut().mat[5] = 7;
        let e = m.step(dt).unwrap_err().to_string();
        assert!(e.contains("names material 7 of 1"), "{e}");
        m.particles_mut().mat[5] = 0;
        m.particles_mut().n_cracks[9] = (MAX_CRACKS + 1) as u8;
        let e = m.step(dt).unwrap_err().to_string();
        assert!(e.contains("cracks: at most"), "{e}");
        m.particles_mut().n_cracks[9] = 0;
        assert_eq!(m.counters.steps, steps, "a refused step ran");
        m.step(dt).unwrap();
        assert!(banded(&m));
    }

    #[test]
    fn a_step_after_a_failed_step_checks_and_sorts_the_points_first() {
        // a time step far too long blows the block out of the box: the step fails with its
        // points' new positions written, some outside the grid; the next step must refuse them
        // (not run the kernels on them)
        let mut m = block_model(0.0125, 1);
        let dt = m.stable_dt();
        m.step(dt).unwrap();
        let e = m.step(10.0).unwrap_err();
        assert!(matches!(e, MpmError::LeftGrid { .. }), "{e}");
        let g = m.grid;
        assert!((0..m.particles.len()).any(|p| !g.contains(m.particles.x[p], m.particles.y[p])));
        for _ in 0..2 {
            let e = m.step(dt).unwrap_err().to_string();
            assert!(e.contains("outside the grid"), "{e}");
        }

        // a failed constitutive update ends a step after another point left the column window
        // (but not the grid): the next step sorts, so its window holds that point's nodes
        let text = include_str!("../../mpm/bench-block.toml");
        let path = std::path::Path::new("mpm/bench-block.toml");
        let sets = [
            "grid.cell=0.0125".to_string(),
            "solver.threads=1".to_string(),
            "ice.0.material={ model = \"decohesive\", youngs_modulus = 1.0e4, poisson_ratio = 0.3, tau_nf = 1.0e3, tau_sf = 6.0e2, u0 = 1.0, s_m = 4.0, fc = 5.0e3 }".to_string(),
        ];
        let sc = crate::scene::load_scene_text(text, path, &sets).unwrap();
        let mut m = crate::mpm::run::build(&sc, None).unwrap();
        let dt = m.stable_dt();
        m.step(dt).unwrap();
        let n = m.particles.len();
        {
            let q = m.particles_mut();
            // above the block, thrown 0.47 m left in one step: out of the window, in the grid
            q.x[0] = 0.5;
            q.y[0] = 0.95;
            q.vx[0] = -0.47 / dt;
            q.vy[0] = 0.0;
            // past its strength with an invalid length: its update in the G2P fails
            q.stress[n / 2] = Sym2::new(5.0e3, 0.0, 0.0);
            q.len[n / 2] = -1.0;
        }
        let before = m.cols;
        assert!(m.step(dt).is_err());
        // stepping on after the error, the points untouched: the step sorts first (the window
        // now reaches the thrown point's column, 3) and the grids stay consistent
        assert!(m.step(dt).is_err());
        assert!(before.0 > 3 && m.cols.0 <= 3, "{before:?} -> {:?}", m.cols);
        grid_invariants(&mut m);
    }

    #[test]
    fn restore_sorts_by_the_restored_points_and_sets_their_window() {
        // a state whose bands do not fit its points (the same points 20 cells higher), restored
        // with `needs_sort = false`: the next step sorts them all the same
        let mut m = block_model(0.0125, 2);
        run_steps(&mut m, 3);
        let mut st = m.solver_state();
        assert!(!st.needs_sort);
        let mut p = Particles::default();
        p.copy_from(&m.particles);
        for y in p.y.iter_mut() {
            *y += 20.0 * m.grid.dx;
        }
        st.needs_sort = false;
        m.restore(p, st).unwrap();
        let dt = m.stable_dt();
        m.step(dt).unwrap();
        grid_invariants(&mut m);

        // a roll-back into a model whose window has moved on since the checkpoint: the restored
        // points get their own window
        let mut m = block_model(0.0125, 2);
        run_steps(&mut m, 3);
        let st = m.solver_state();
        let mut p = Particles::default();
        p.copy_from(&m.particles);
        let dx = m.grid.dx;
        for x in m.particles_mut().x.iter_mut() {
            *x += 8.0 * dx;
        }
        let dt = m.stable_dt();
        m.step(dt).unwrap();
        m.restore(p, st).unwrap();
        let mut s = m.stepper();
        for _ in 0..3 {
            let dt = s.stable_dt();
            s.step(dt).unwrap();
            grid_invariants(s.mpm);
        }
    }

    #[test]
    fn the_column_window_holds_for_points_thrown_at_random() {
        // 24 points at random places above the block, thrown sideways at random speeds (up to
        // 200 m/s either way; both edges of the window, in no fixed order): fused steps against
        // the general G2P bit for bit, and the grids' bounds after every step
        let mut seed = 12345u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (threads, simd) in [
            (1, Simd::Off),
            (2, Simd::Avx2),
            (1, Simd::Avx512),
            (2, Simd::Avx512),
        ] {
            if simd > simd_level() {
                continue;
            }
            for trial in 0..3 {
                let mut fast = block_model(0.0125, threads);
                let mut general = with_general_g2p(block_model(0.0125, threads));
                let pts: Vec<_> = (0..24)
                    .map(|k| {
                        (
                            131 * k + trial,
                            0.15 + 0.7 * rnd(),
                            0.75 + 0.2 * rnd(),
                            (rnd() - 0.5) * 400.0,
                        )
                    })
                    .collect();
                for m in [&mut fast, &mut general] {
                    m.simd = simd;
                    for &(p, x, y, v) in &pts {
                        let q = m.particles_mut();
                        (q.x[p], q.y[p], q.vx[p], q.vy[p]) = (x, y, v, 0.0);
                    }
                }
                let mut st = fast.stepper();
                for k in 0..60 {
                    let what = format!("{threads} threads, {simd:?}, trial {trial}, step {k}");
                    step_alike(&mut general, &mut st, &what);
                    grid_invariants(st.mpm);
                }
            }
        }
    }

    #[test]
    fn fused_steps_with_cracks_band_changes_and_removed_points_match_plain_steps() {
        // cracked decohesive points (the G2P's full update), points crossing bands (sorts) and
        // points leaving the grid (removed): the fused steps give the plain steps' results
        for threads in [1, 2] {
            let mut plain = leads_model(threads, false);
            let mut fused = leads_model(threads, false);
            for m in [&mut plain, &mut fused] {
                m.cfg.on_exit = ExitPolicy::Remove;
                // some points thrown across bands, and a few set just below the open top side,
                // moving out
                let n = m.particles.len();
                for p in (0..n).step_by(53) {
                    m.particles.vy[p] = 40.0;
                    m.particles.vx[p] = 25.0;
                }
                let top = m.grid.y1();
                for (k, p) in (7..n).step_by(131).enumerate() {
                    m.particles.y[p] = top - 300.0 - 1000.0 * k as f64;
                    m.particles.vy[p] = 60.0;
                }
            }
            let mut st = fused.stepper();
            let mut checked = 0;
            for k in 0..150 {
                step_alike(&mut plain, &mut st, &format!("{threads} threads, step {k}"));
                // the grids' bookkeeping, and a summed P2G equal to a fresh one
                checked += usize::from(grid_invariants(st.mpm));
            }
            let f = st.fused_steps();
            drop(st);
            assert!(plain.counters.removed > 0, "no point left the grid");
            assert!(plain.counters.sorts > 10, "too few band changes");
            assert!(
                plain.particles.n_cracks.iter().any(|&c| c > 0),
                "no cracked points"
            );
            assert!(f > 30 && f < 150, "{f} fused steps of 150");
            assert!(checked > 30, "{checked} summed grids checked");
        }
    }

    /// One step of `plain` and of the stepper `st` with the same `dt`: their points are bit for
    /// bit the same after it.
    fn step_alike(plain: &mut Mpm, st: &mut Stepper, what: &str) {
        let dt = plain.stable_dt();
        assert_eq!(dt.to_bits(), st.stable_dt().to_bits(), "{what}: dt");
        plain.step(dt).unwrap();
        st.step(dt).unwrap();
        assert_eq!(point_bits(plain), point_bits(st), "{what}");
    }

    fn node_bits(n: &Node) -> [u64; 6] {
        [n.m, n.a, n.px, n.py, n.fx, n.fy].map(f64::to_bits)
    }

    /// The grids' invariants after a step: nodes outside `dirty` (`next_dirty`) are zero in
    /// `nodes` (`next_nodes`); if `prescattered`, `next_nodes` is bit for bit the P2G of the
    /// points as they are, summed afresh in the coloured order (scalar). Returns `prescattered`.
    fn grid_invariants(m: &mut Mpm) -> bool {
        let rl = m.grid.row_len();
        let zero_outside = |nodes: &[Node], rect: NodeRect, what: &str| {
            let ((r0, r1), (c0, c1)) = (rect.rows, rect.cols);
            for k in 0..nodes.len() {
                let (r, c) = (k / rl, k % rl);
                if !((r0..r1).contains(&r) && (c0..c1).contains(&c)) {
                    assert_eq!(
                        node_bits(&nodes[k]),
                        [0; 6],
                        "{what}: node ({r}, {c}) outside rows {r0}..{r1} x columns {c0}..{c1}"
                    );
                }
            }
        };
        zero_outside(&m.nodes, m.dirty, "nodes");
        zero_outside(&m.next_nodes, m.next_dirty, "next nodes");
        if !m.prescattered {
            return false;
        }
        let mut fresh = vec![Node::default(); m.nodes.len()];
        let nb = m.bands.len() - 1;
        let inv_dx = 1.0 / m.grid.dx;
        let pv = PView::new(&mut m.particles);
        let np = Ptr(fresh.as_mut_ptr());
        for b in (0..nb).step_by(2).chain((1..nb).step_by(2)) {
            // SAFETY: serial; the points lie in the domain
            let o = unsafe {
                p2g_linear(
                    &m.grid,
                    np,
                    pv,
                    m.bands[b],
                    m.bands[b + 1],
                    inv_dx,
                    Simd::Off,
                )
            };
            assert!(o.err.is_none());
        }
        for k in 0..fresh.len() {
            assert_eq!(
                node_bits(&fresh[k]),
                node_bits(&m.next_nodes[k]),
                "summed node {k}"
            );
        }
        true
    }

    #[test]
    fn points_that_leave_their_band_in_a_fused_step_are_not_summed() {
        // the ice's top band thrown upwards by three cells in one step: out of its band and
        // past the rows the step's P2G touched. Its runs must not be summed (they would write
        // rows of other bands, and rows outside the tracked ones); the next step sorts
        for threads in [1, 2] {
            let mut plain = leads_model(threads, false);
            let mut fused = leads_model(threads, false);
            let dt = plain.stable_dt();
            plain.step(dt).unwrap();
            fused.step(dt).unwrap();
            let last = (0..fused.bands.len() - 1)
                .rev()
                .find(|&b| fused.bands[b] < fused.bands[b + 1])
                .unwrap();
            let v = 3.0 * fused.grid.dx / dt;
            for m in [&mut plain, &mut fused] {
                for p in m.bands[last]..m.bands[last + 1] {
                    m.particles.vy[p] = v;
                }
            }
            let mut st = fused.stepper();
            for k in 0..3 {
                step_alike(&mut plain, &mut st, &format!("{threads} threads, step {k}"));
                let pre = grid_invariants(st.mpm);
                if k == 0 {
                    assert!(!pre, "the summed P2G of the step is kept");
                    assert!(st.needs_sort, "no point left its band");
                }
            }
        }
    }

    #[test]
    fn a_fault_only_the_fused_p2g_sees_leaves_the_next_step_its_own_p2g() {
        // a non-finite thickness, which the G2P does not read: the fused P2G finds it, and its
        // sums are not kept (the next step's own P2G names the point)
        let mut m = leads_model(1, false);
        let dt = m.stable_dt();
        m.step(dt).unwrap();
        let p = m.particles.len() / 2;
        m.particles.thick[p] = f64::NAN;
        let b = (0..m.bands.len() - 1)
            .find(|&b| m.bands[b] <= p && p < m.bands[b + 1])
            .unwrap();
        let mut next = vec![Node::default(); m.nodes.len()];
        let (grid, band_rows, inv_dx) = (m.grid, m.band_rows, 1.0 / m.grid.dx);
        let (cfg, mat, simd) = (m.cfg, m.materials[0], m.simd);
        let (lo, hi) = (m.bands[b], m.bands[b + 1]);
        let np = Ptr(m.nodes.as_mut_ptr());
        let pv = PView::new(&mut m.particles);
        let abandon = AtomicBool::new(false);
        // SAFETY: serial; the grid holds the last step's solve, the points lie in the domain
        let out = unsafe {
            g2p_p2g_linear(
                &grid,
                np,
                Ptr(next.as_mut_ptr()),
                pv,
                (lo, hi),
                Reach::new(b, band_rows, m.cols),
                inv_dx,
                dt,
                &cfg,
                &mat,
                simd,
                &abandon,
            )
        };
        assert!(out.err.is_none() && !out.moved, "{out:?}");
        assert!(
            out.unscattered && abandon.load(Ordering::Relaxed),
            "{out:?}"
        );
        // through the stepper: the step after faults at the point, as a plain step does
        let mut plain = leads_model(1, false);
        let mut fused = leads_model(1, false);
        let mut st = fused.stepper();
        for k in 0..3 {
            let dt = plain.stable_dt();
            assert_eq!(
                format!("{:?}", plain.step(dt)),
                format!("{:?}", st.step(dt)),
                "step {k}"
            );
        }
        drop(st);
        plain.particles.thick[p] = f64::NAN;
        fused.particles.thick[p] = f64::NAN;
        let mut st = fused.stepper();
        let dt = plain.stable_dt();
        let (a, b) = (plain.step(dt), st.step(dt));
        assert!(a.is_err());
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }

    #[test]
    fn a_panicking_band_does_not_leave_the_ordered_bands_waiting() {
        let team = Team::new(2).unwrap();
        for nb in [2usize, 3, 7] {
            let done: Vec<AtomicBool> = (0..nb).map(|_| AtomicBool::new(false)).collect();
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                Mpm::over_bands_ordered(Some(&team), &done, |b| {
                    if b == 0 {
                        std::thread::sleep(std::time::Duration::from_millis(5));
                        panic!("band 0 fails");
                    }
                    BandOut::ID
                })
            }));
            assert!(r.is_err(), "{nb} bands: the panic is passed on");
        }
    }

    #[test]
    fn switching_between_serial_and_parallel_steps_leaves_the_results_bitwise() {
        let mut serial = leads_model(1, false);
        let mut mixed = leads_model(0, true);
        // and fused steps switching too (the summed P2G of a serial step used by a parallel one)
        let mut fused_mixed = leads_model(0, true);
        let mut st = fused_mixed.stepper();
        for k in 0..150 {
            // runs of parallel and serial steps, as the automatic choice makes them
            mixed.parallel = (k / 7) % 2 == 0;
            st.mpm.parallel = (k / 5) % 2 == 0;
            let dt = serial.stable_dt();
            assert_eq!(dt.to_bits(), mixed.stable_dt().to_bits(), "dt of step {k}");
            serial.step(dt).unwrap();
            mixed.step(dt).unwrap();
            st.step(dt).unwrap();
            assert_eq!(point_bits(&serial), point_bits(&st), "fused, step {k}");
        }
        assert!(st.fused_steps() > 100, "{} fused steps", st.fused_steps());
        drop(st);
        assert!(mixed.parallel_steps() > 0 && mixed.parallel_steps() < 150);
        let (p, q) = (&serial.particles, &mixed.particles);
        assert!(p.n_cracks.iter().any(|&c| c > 0), "no cracked points");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&p.x), bits(&q.x));
        assert_eq!(bits(&p.y), bits(&q.y));
        assert_eq!(bits(&p.vx), bits(&q.vx));
        assert_eq!(bits(&p.vy), bits(&q.vy));
        assert_eq!(bits(&p.area), bits(&q.area));
        for k in 0..p.len() {
            assert_eq!(p.stress[k], q.stress[k], "stress of point {k}");
            assert_eq!(p.cracks[k], q.cracks[k], "cracks of point {k}");
        }
    }

    #[test]
    fn bilinear_g2p_matches_the_general_g2p_bitwise_scalar_and_vectorised() {
        use crate::mpm::grid::{Boundary, Sides};
        use crate::mpm::particles::NewPoint;
        let grid = Grid {
            x0: -1.0,
            y0: 2.0,
            dx: 0.5,
            nx: 9,
            ny: 7,
            sides: Sides {
                left: Boundary::Slip,
                right: Boundary::Slip,
                bottom: Boundary::Slip,
                top: Boundary::Slip,
            },
        };
        let mut u = uniform(0x9e37_79b9_7f4a_7c15u64);
        // random nodal velocities and FLIP increments (m/s): velocity gradients of order 1/s
        let mut nodes = vec![Node::default(); grid.len()];
        for nd in nodes.iter_mut() {
            (nd.px, nd.py, nd.fx, nd.fy) = (u() - 0.5, u() - 0.5, 0.1 * (u() - 0.5), u() - 0.5);
        }
        // the nodes on the right wall move outwards: a point there leaves the domain
        for row in nodes.chunks_mut(grid.row_len()) {
            row[grid.nx + 1].px = 0.3 + 0.2 * u();
        }
        // 403 points (chunks of 64 and a tail that is not a multiple of 4), inside the domain by
        // a margin; stresses up to 25 kPa, so that some intact points of `table2` (tau_nf 15 kPa)
        // fail and crack while the others pass the elastic check. Points 96..160 come in runs of
        // four in one cell (aligned with the four-wide groups and the halves of the eight-wide
        // ones: the shared-stencil loads), 200..250 in runs of five (across those boundaries: a
        // group of eight with one half in one cell and the other not); the rest anywhere.
        let mut p0 = Particles::default();
        for k in 0..403 {
            let (x, y) = match k {
                96..160 | 200..250 => {
                    let cell = if k < 160 { k / 4 } else { k / 5 };
                    let (ci, cj) = (cell % grid.nx, (cell / grid.nx) % grid.ny);
                    (
                        grid.x0 + (ci as f64 + 0.05 + 0.9 * u()) * grid.dx,
                        grid.y0 + (cj as f64 + 0.05 + 0.9 * u()) * grid.dx,
                    )
                }
                _ => (
                    grid.x0 + 0.05 + (grid.nx as f64 * grid.dx - 0.1) * u(),
                    grid.y0 + 0.05 + (grid.ny as f64 * grid.dx - 0.1) * u(),
                ),
            };
            p0.push(NewPoint {
                x,
                y,
                area: 0.01 + 0.05 * u(),
                thick: 0.5 + u(),
                compactness: 1.0,
                density: 900.0,
                mat: 0,
            });
            p0.vx[k] = u() - 0.5;
            p0.vy[k] = u() - 0.5;
            let a = if k % 3 == 0 { 2.5e4 } else { 5e3 };
            p0.stress[k] = Sym2::new(a * (u() - 0.5), a * (u() - 0.5), a * (u() - 0.5));
        }
        let inv_dx = 1.0 / grid.dx;
        let n = p0.len();
        // band 0 of `rows` rows: all points in their band, or of 4 rows: the upper points "moved"
        // the points lo..n in band 0 of `rows` rows (4 rows for dt < 1e-4, else all)
        let run_from = |p: &mut Particles, cfg: &SolverConfig, mat: &Material, dt, way, lo| {
            let pv = PView::new(p);
            let np = Ptr(nodes.as_ptr() as *mut Node);
            let rows = if dt < 1e-4 { 4 } else { grid.rows() };
            // SAFETY: serial; every point lies in the domain; nodes are only read
            let out = unsafe {
                match way {
                    0 => g2p_usl::<Linear>(
                        &grid,
                        np,
                        pv,
                        lo,
                        n,
                        0,
                        rows,
                        inv_dx,
                        dt,
                        cfg,
                        std::slice::from_ref(mat),
                    ),
                    _ => {
                        let simd = [Simd::Off, Simd::Avx2, Simd::Avx512][way as usize - 1];
                        g2p_usl_linear(
                            &grid,
                            np,
                            pv,
                            lo,
                            n,
                            Reach::new(0, rows, (0, grid.row_len())),
                            inv_dx,
                            dt,
                            cfg,
                            mat,
                            simd,
                        )
                    }
                }
            };
            format!(
                "{:x} {} {} {:?}",
                out.vmax.to_bits(),
                out.moved,
                out.n_out,
                out.err
            )
        };
        let run = |p: &mut Particles, cfg: &SolverConfig, mat: &Material, dt: f64, way: u8| {
            run_from(p, cfg, mat, dt, way, 0)
        };
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let same = |a: &Particles, b: &Particles, what: &str| {
            assert_eq!(bits(&a.x), bits(&b.x), "{what}");
            assert_eq!(bits(&a.y), bits(&b.y), "{what}");
            assert_eq!(bits(&a.vx), bits(&b.vx), "{what}");
            assert_eq!(bits(&a.vy), bits(&b.vy), "{what}");
            assert_eq!(bits(&a.area), bits(&b.area), "{what}");
            for k in 0..n {
                let (sa, sb) = (a.stress[k], b.stress[k]);
                assert_eq!(
                    bits(&[sa.xx, sa.yy, sa.xy]),
                    bits(&[sb.xx, sb.yy, sb.xy]),
                    "{what}: stress of point {k}"
                );
                assert_eq!(a.n_cracks[k], b.n_cracks[k], "{what}: point {k}");
                assert_eq!(a.cracks[k], b.cracks[k], "{what}: point {k}");
            }
        };
        // 0: the general G2P; 1, 2, 3: the bilinear one, scalar, four and eight lanes wide
        let ways: &[u8] = [&[1u8][..], &[1, 2], &[1, 2, 3]][simd_level() as usize];
        for (name, objective, flip) in [
            ("elastic", true, 1.0),
            ("elastic", false, 0.95),
            ("table2", true, 0.98),
            ("table2", false, 1.0),
            ("hibler", true, 1.0),
        ] {
            let mat = Material::preset(name).unwrap();
            let cfg = SolverConfig {
                objective,
                flip,
                ..Default::default()
            };
            let mut p = p0.clone();
            let mut fast_and_slow = (0, 0);
            // spins below and above the small-angle range, then a step of the cracked points
            for dt in [2e-5, 1e-3, 1e-3] {
                let mut a = p.clone();
                let oa = run(&mut a, &cfg, &mat, dt, 0);
                assert_eq!(oa.contains(" true "), dt < 1e-4, "{name}: moved flag, {oa}");
                for &way in ways {
                    let mut b = p.clone();
                    let ob = run(&mut b, &cfg, &mat, dt, way);
                    let what = format!("{name}, objective {objective}, dt {dt}, way {way}");
                    assert_eq!(oa, ob, "{what}");
                    same(&a, &b, &what);
                }
                let changed = (0..n).filter(|&k| a.stress[k] != p.stress[k]).count();
                let cracked = a.n_cracks.iter().filter(|&&c| c > 0).count();
                fast_and_slow = (fast_and_slow.0 + changed, fast_and_slow.1 + cracked);
                p = a;
            }
            assert!(fast_and_slow.0 > 0, "{name}: no stress changed");
            if name == "table2" {
                let cracked = p.n_cracks.iter().filter(|&&c| c > 0).count();
                assert!(
                    cracked > 20 && cracked < n - 20,
                    "{name}: {cracked} cracked"
                );
                // unstressed cracked points would pass the intact elastic check: their cracks
                // send them to the full update in every lane
                let mut q = p.clone();
                for k in 0..n {
                    if q.n_cracks[k] > 0 {
                        q.stress[k] = Sym2::ZERO;
                    }
                }
                let mut a = q.clone();
                let oa = run(&mut a, &cfg, &mat, 1e-3, 0);
                for &way in ways {
                    let mut b = q.clone();
                    let what =
                        format!("{name}, objective {objective}, unstressed cracked, way {way}");
                    assert_eq!(run(&mut b, &cfg, &mat, 1e-3, way), oa, "{what}");
                    same(&a, &b, &what);
                }
                assert!((0..n).any(|k| q.n_cracks[k] > 0 && a.stress[k] != Sym2::ZERO));
            }
        }
        // the band test of the points the vectorised pass finishes: every point in the lowest
        // rows of band 0 (4 rows), then one of them (an intact elastic point in a vector lane)
        // outside it
        let mat = Material::preset("elastic").unwrap();
        let cfg = SolverConfig::default();
        // (points 10, 13, 63: lanes 2, 5 and 7 of a group of eight, 63 the last bit of a chunk)
        for outside in [None, Some(10), Some(13), Some(63)] {
            let mut q = p0.clone();
            for k in 0..n {
                q.y[k] = grid.y0 + grid.dx * (0.1 + 1.5 * (k as f64 / n as f64));
            }
            if let Some(k) = outside {
                q.y[k] = grid.y0 + 4.0 * grid.dx;
            }
            let oa = run(&mut q.clone(), &cfg, &mat, 2e-5, 0);
            assert_eq!(oa.contains(" true "), outside.is_some(), "{oa}");
            for &way in ways {
                let o = run(&mut q.clone(), &cfg, &mat, 2e-5, way);
                assert_eq!(o, oa, "{outside:?}, way {way}");
            }
        }
        // faults in any lane, named at the first point in order: a non-finite velocity (point 13:
        // lane 5), a non-finite stress before a non-finite velocity (14, 17), a point that leaves
        // the domain (13, on the right wall: an error, or counted and kept for removal), over all
        // points and from point 5 (scalar tails of 6 and 2 points); a step short enough for the
        // vector pass to finish intact points (spin below the small-angle range)
        let inf = Sym2::new(f64::INFINITY, 0.0, 0.0);
        let mut cases = Vec::new();
        let mut q = p0.clone();
        q.vx[13] = f64::NAN;
        cases.push((q, "Some((13, NonFinite(\"velocity\")))", 0));
        let mut q = p0.clone();
        q.stress[14] = inf;
        q.vx[17] = f64::NAN;
        cases.push((q, "Some((14, NonFinite(\"stress\")))", 0));
        let mut q = p0.clone();
        q.x[13] = grid.x1() - 1e-9;
        cases.push((q.clone(), "Some((13, Left))", 0));
        cases.push((q, "None", 1));
        for (q, want, remove) in cases {
            let cfg = SolverConfig {
                on_exit: [ExitPolicy::Error, ExitPolicy::Remove][remove],
                ..SolverConfig::default()
            };
            for lo in [0, 5] {
                let mut a = q.clone();
                let oa = run_from(&mut a, &cfg, &mat, 2e-5, 0, lo);
                assert!(oa.ends_with(want), "{want}: {oa}");
                assert_eq!(oa.contains(" 1 "), remove == 1, "{oa}");
                for &way in ways {
                    let mut b = q.clone();
                    let what = format!("{want}, from {lo}, way {way}");
                    assert_eq!(run_from(&mut b, &cfg, &mat, 2e-5, way, lo), oa, "{what}");
                    if want == "None" {
                        same(&a, &b, &what);
                    }
                }
            }
        }
    }

    #[test]
    fn vector_grid_solve_matches_the_scalar_node_solve_bitwise() {
        use crate::mpm::forcing::WaterDrag;
        let mut u = uniform(0x9e37_79b9_7f4a_7c15u64);
        let mtol = 0.3;
        // every third node empty, some below the mass guard, masses over six decades
        let nodes: Vec<Node> = (0..64)
            .map(|k| Node {
                m: match k % 6 {
                    0 | 3 => 0.0,
                    1 => mtol * u(),
                    _ => 10f64.powf(6.0 * u() - 1.0),
                },
                a: u(),
                px: u() - 0.5,
                py: 1e3 * (u() - 0.5),
                fx: u() - 0.5,
                fy: 1e-3 * (u() - 0.5),
            })
            .collect();
        let forcings = [
            Forcing::NONE,
            Forcing {
                wind_stress: [0.03, -0.05],
                water: Some(WaterDrag::Linear { k: 5.5 }),
                current: [0.01, -0.02],
                coriolis: 1.46e-4,
                tilt_accel: [1e-5, 2e-6],
            },
        ];
        if !simd_level().on() {
            return;
        }
        for forcing in &forcings {
            for fixed in [(false, false), (true, false), (false, true), (true, true)] {
                for dt in [0.7, 3.3e4] {
                    let mut scalar = nodes.clone();
                    scalar
                        .iter_mut()
                        .for_each(|nd| solve_node(nd, forcing, mtol, dt, fixed, None));
                    let mut vector = nodes.clone();
                    // SAFETY: the CPU has AVX2 (checked above)
                    unsafe { solve_nodes_avx2(&mut vector, forcing, mtol, dt, fixed) };
                    for (k, (s, v)) in scalar.iter().zip(&vector).enumerate() {
                        let bits = |n: &Node| [n.m, n.a, n.px, n.py, n.fx, n.fy].map(f64::to_bits);
                        assert_eq!(
                            bits(s),
                            bits(v),
                            "node {k}, {fixed:?}, dt {dt}, {forcing:?}"
                        );
                    }
                    assert!(scalar.iter().zip(&nodes).any(|(s, n)| s.px != n.px));
                }
            }
        }
    }

    #[test]
    fn bilinear_p2g_matches_the_general_p2g_bitwise() {
        use crate::mpm::grid::{Boundary, Sides};
        use crate::mpm::particles::NewPoint;
        let grid = Grid {
            x0: -1.0,
            y0: 2.0,
            dx: 0.37,
            nx: 9,
            ny: 7,
            sides: Sides {
                left: Boundary::Slip,
                right: Boundary::Slip,
                bottom: Boundary::Slip,
                top: Boundary::Slip,
            },
        };
        let mut p = Particles::default();
        // pseudo-random points over the whole closed domain, edges and corners included
        let mut u = uniform(0x2545_f491_4f6c_dd1du64);
        // points 96..160 in runs of four in one cell, 200..250 in runs of five (the vector
        // loop's stencil held over a run), the rest anywhere
        for k in 0..403 {
            let (fx, fy) = match k {
                0 => (0.0, 0.0),
                1 => (1.0, 1.0),
                2 => (0.0, 1.0),
                96..160 | 200..250 => {
                    let cell = if k < 160 { k / 4 } else { k / 5 };
                    let (ci, cj) = (cell % grid.nx, (cell / grid.nx) % grid.ny);
                    (
                        (ci as f64 + 0.05 + 0.9 * u()) / grid.nx as f64,
                        (cj as f64 + 0.05 + 0.9 * u()) / grid.ny as f64,
                    )
                }
                _ => (u(), u()),
            };
            p.push(NewPoint {
                x: grid.x0 + fx * grid.nx as f64 * grid.dx,
                y: grid.y0 + fy * grid.ny as f64 * grid.dx,
                area: 0.01 + 0.05 * u(),
                thick: 0.5 + u(),
                compactness: 1.0,
                density: 900.0,
                mat: 0,
            });
            p.vx[k] = u() - 0.5;
            p.vy[k] = u() - 0.5;
            // every fifth point unstressed (signed zeros in the force terms)
            if k % 5 != 3 {
                p.stress[k] = Sym2::new(1e3 * (u() - 0.5), 1e3 * (u() - 0.5), 1e3 * (u() - 0.5));
            }
        }
        let n = p.len();
        let inv_dx = 1.0 / grid.dx;
        let pv = PView::new(&mut p);
        let mut a = vec![Node::default(); grid.len()];
        let mut b = vec![Node::default(); grid.len()];
        // SAFETY: serial; every point lies in the domain
        unsafe { p2g::<Linear, true, true>(&grid, Ptr(a.as_mut_ptr()), pv, 0, n, inv_dx) };
        let bits = |v: &[Node]| {
            v.iter()
                .flat_map(|d| [d.m, d.a, d.px, d.py, d.fx, d.fy].map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert!(a.iter().filter(|d| d.m > 0.0).count() > 50);
        // the scalar loop, and (where the CPU has them) the vector loops, four lanes with a
        // scalar tail of 3, eight with one of 3 and of 4, over all points and over a range that
        // starts and ends inside a run of four
        let levels = [Simd::Off, Simd::Avx2, Simd::Avx512];
        let levels = levels.iter().copied().filter(|&l| l <= simd_level());
        for simd in levels.clone() {
            b.fill(Node::default());
            // SAFETY: as above
            let o = unsafe { p2g_linear(&grid, Ptr(b.as_mut_ptr()), pv, 0, n, inv_dx, simd) };
            assert!(o.err.is_none());
            assert_eq!(bits(&a), bits(&b), "simd {simd:?}");
            let mut c = vec![Node::default(); grid.len()];
            let mut d = vec![Node::default(); grid.len()];
            // SAFETY: as above
            unsafe {
                p2g::<Linear, true, true>(&grid, Ptr(c.as_mut_ptr()), pv, 5, n - 2, inv_dx);
                p2g_linear(&grid, Ptr(d.as_mut_ptr()), pv, 5, n - 2, inv_dx, simd);
            }
            assert_eq!(bits(&c), bits(&d), "simd {simd:?}, points 5..{}", n - 2);
        }
        // a non-finite point is named (the first one) by every path (the cases from 398 and 399
        // by the scalar tail of the eight-wide path)
        p.vy[397] = f64::NAN;
        p.stress[398] = Sym2::new(f64::INFINITY, 0.0, 0.0);
        p.stress[401] = Sym2::new(f64::NAN, 0.0, 0.0);
        let pv = PView::new(&mut p);
        for simd in levels {
            for (lo, want) in [
                (0, (397, "velocity")),
                (390, (397, "velocity")),
                (398, (398, "stress")),
                (399, (401, "stress")),
            ] {
                b.fill(Node::default());
                // SAFETY: as above
                let o = unsafe { p2g_linear(&grid, Ptr(b.as_mut_ptr()), pv, lo, n, inv_dx, simd) };
                match o.err {
                    Some((p, Fault::NonFinite(q))) => assert_eq!((p, q), want, "simd {simd:?}"),
                    e => panic!("simd {simd:?}, from {lo}: {e:?}"),
                }
            }
        }
        // a non-finite stress alone, in lanes 5 and 7 of a group of eight (from 200 and 198)
        p.stress[205] = Sym2::new(0.0, 0.0, f64::NAN);
        let pv = PView::new(&mut p);
        for simd in [Simd::Off, Simd::Avx2, Simd::Avx512] {
            if simd > simd_level() {
                continue;
            }
            for lo in [200, 198] {
                b.fill(Node::default());
                // SAFETY: as above
                let o = unsafe { p2g_linear(&grid, Ptr(b.as_mut_ptr()), pv, lo, n, inv_dx, simd) };
                match o.err {
                    Some((205, Fault::NonFinite("stress"))) => {}
                    e => panic!("simd {simd:?}, from {lo}: {e:?}"),
                }
            }
        }
    }

    #[test]
    fn strain_increment_uses_tensor_shear() {
        let (de, th) = strain_and_spin([1.0, 2.0, 4.0, 3.0], 0.5);
        assert_eq!(de, Sym2::new(0.5, 1.5, 1.5));
        assert_eq!(th, 0.5);
    }
}
