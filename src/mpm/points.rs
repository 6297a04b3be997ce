//! The material points as the step's kernels see them: raw views through which the tasks of a
//! parallel phase write disjoint points ([`PView`]), the checks a point must pass before a step
//! ([`check_points`]) and after it moves ([`check_point`], [`PointLimits`]), and the per-task result
//! the phases merge ([`BandOut`]).

use super::config::MpmError;
use super::grid::Grid;
use super::particles::Particles;
use super::shape::{HalfWidth, Shape, ShapeKind};
use super::simd::Lanes;
use super::team::Ptr;
use crate::material::{Crack, MAX_CRACKS, Material, MaterialError};
use crate::tensor::Sym2;

/// The result of one task of a phase (a band or a piece of one); the phase merges its tasks' in
/// task order ([`BandOut::merge`]).
#[derive(Clone, Debug)]
pub(crate) struct BandOut {
    /// Largest squared point speed (m2/s2).
    pub vmax: f64,
    /// A point left the band or column window its step's sums assumed: the next step sorts.
    pub moved: bool,
    /// Points that left the grid, to be removed (`ExitPolicy::Remove`).
    pub n_out: usize,
    /// The first fault, by point index.
    pub err: Option<(usize, Fault)>,
}

#[derive(Clone, Debug)]
pub(crate) enum Fault {
    NonFinite(&'static str),
    Left,
    Material(MaterialError),
}

impl BandOut {
    pub const ID: BandOut = BandOut {
        vmax: 0.0,
        moved: false,
        n_out: 0,
        err: None,
    };
    pub fn merge(a: BandOut, b: BandOut) -> BandOut {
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
        }
    }
    /// Records fault `f` of point `p` unless an earlier one is recorded.
    pub fn fail(&mut self, p: usize, f: Fault) {
        if self.err.is_none() {
            self.err = Some((p, f));
        }
    }
}

/// Raw views of the particle arrays, so that disjoint points can be updated from several threads.
#[derive(Copy, Clone)]
pub(crate) struct PView {
    pub x: Ptr<f64>,
    pub y: Ptr<f64>,
    pub vx: Ptr<f64>,
    pub vy: Ptr<f64>,
    pub mass: Ptr<f64>,
    pub area: Ptr<f64>,
    pub thick: Ptr<f64>,
    pub conc: Ptr<f64>,
    pub len: Ptr<f64>,
    /// Half-widths (m) along x and y (read by GIMP only: [`Shape::HALF_WIDTH`]).
    pub hwx: Ptr<f64>,
    pub hwy: Ptr<f64>,
    /// The first point's half-widths `[x, y]` in cell units and their reciprocals
    /// ([`super::shape::reciprocals`]): every point's, for a shape that takes one width
    /// ([`Shape::PER_POINT`] false; the model checks, [`gimp_widths`]).
    pub ul: [f64; 2],
    pub uinv: [[f64; 3]; 2],
    pub stress: Ptr<Sym2>,
    pub ncr: Ptr<u8>,
    pub cracks: Ptr<[Crack; MAX_CRACKS]>,
    pub mat: Ptr<u16>,
    pub gvx: Ptr<f64>,
    pub gvy: Ptr<f64>,
}

impl PView {
    /// The views of the points `p` on `grid`.
    pub fn new(p: &mut Particles, grid: &Grid) -> Self {
        let ul = if p.is_empty() {
            [0.25; 2]
        } else {
            [p.half_width_x[0] / grid.dx, p.half_width_y[0] / grid.dx]
        };
        PView {
            ul,
            uinv: ul.map(super::shape::reciprocals),
            x: Ptr(p.x.as_mut_ptr()),
            y: Ptr(p.y.as_mut_ptr()),
            vx: Ptr(p.vx.as_mut_ptr()),
            vy: Ptr(p.vy.as_mut_ptr()),
            mass: Ptr(p.mass.as_mut_ptr()),
            area: Ptr(p.area.as_mut_ptr()),
            thick: Ptr(p.thick.as_mut_ptr()),
            conc: Ptr(p.conc.as_mut_ptr()),
            len: Ptr(p.len.as_mut_ptr()),
            hwx: Ptr(p.half_width_x.as_mut_ptr()),
            hwy: Ptr(p.half_width_y.as_mut_ptr()),
            stress: Ptr(p.stress.as_mut_ptr()),
            ncr: Ptr(p.n_cracks.as_mut_ptr()),
            cracks: Ptr(p.cracks.as_mut_ptr()),
            mat: Ptr(p.mat.as_mut_ptr()),
            gvx: Ptr(p.gvx.as_mut_ptr()),
            gvy: Ptr(p.gvy.as_mut_ptr()),
        }
    }

    /// The `f64` stream `s` from point `p` on.
    ///
    /// # Safety
    /// Point `p` exists.
    #[inline(always)]
    pub unsafe fn at(s: Ptr<f64>, p: usize) -> *mut f64 {
        unsafe { s.get().add(p) }
    }

    /// The half-widths `[x, y]` of the points `p..p + L::N` in the cell units of a grid of
    /// spacing `dx` (m), as shape `S` reads them: loaded from the points' streams
    /// ([`Shape::half_width`]) for a shape that reads each point's, broadcast from the one width of
    /// a shape that takes one (the model's points share it), nothing for a shape that reads none.
    ///
    /// # Safety
    /// The points `p..p + L::N` exist.
    #[inline(always)]
    pub unsafe fn half_widths<S: Shape, L: Lanes>(&self, p: usize, dx: f64) -> [HalfWidth<L>; 2] {
        if S::HALF_WIDTH && !S::PER_POINT {
            let [ux, uy] = self.uinv;
            [
                HalfWidth::splat(self.ul[0], ux),
                HalfWidth::splat(self.ul[1], uy),
            ]
        } else if S::HALF_WIDTH {
            let dx = L::splat(dx);
            // SAFETY: (caller)
            let (hx, hy) = unsafe {
                (
                    L::load(Self::at(self.hwx, p)),
                    L::load(Self::at(self.hwy, p)),
                )
            };
            [S::half_width(hx, dx), S::half_width(hy, dx)]
        } else {
            [HalfWidth::none(), HalfWidth::none()]
        }
    }
}

/// The checks the step's kernels need of the points: at least one, every stream as long as `x`,
/// and each point in the (closed) grid, of a known material, with at most [`MAX_CRACKS`] cracks
/// and, for GIMP (`shape`), half-widths in `(0, dx/2]`; the first point that fails is named by
/// its id.
pub(crate) fn check_points(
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
        ("half_width_x", p.half_width_x.len()),
        ("half_width_y", p.half_width_y.len()),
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
        let hw = [p.half_width_x[k], p.half_width_y[k]];
        if shape == ShapeKind::Gimp && !hw.iter().all(|&h| h > 0.0 && h <= 0.5 * grid.dx) {
            return Err(MpmError::Setup(format!(
                "material point {} has the half-widths {:?} m: GIMP needs each in (0, {}] m (half a cell: at least one point per cell)",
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

/// Where the G2P must keep a point for the sums of the step to stay valid: in band `band` (of
/// `band_rows` node rows) and in the storage columns `cols` (the column window, `Bands::cols`).
#[derive(Copy, Clone, Debug)]
pub(crate) struct Reach {
    pub band: usize,
    pub band_rows: usize,
    pub cols: (usize, usize),
}

/// What a moved point is checked against ([`check_point`]): the domain, its band and column window,
/// in the cell units of the stencil coordinate of shape `S` ([`Shape::coord`]: its truncation is
/// the first stencil node's storage row or column), and what to do with a point that leaves the
/// grid.
#[derive(Copy, Clone, Debug)]
pub(crate) struct PointLimits {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
    pub inv_dx: f64,
    /// Band `band` holds the points whose stencil row `trunc(z)` is in `[zlo, zhi) = [band *
    /// band_rows, (band + 1) * band_rows)`: for `z >= 0`, `trunc(z)` is in `[a, b)` (integers)
    /// iff `z` is, so the test needs no conversion.
    pub zlo: f64,
    pub zhi: f64,
    /// The column window `[c0, c1)` as the bounds `[clo, chi) = [c0, c1 - (N - 1))` of the first
    /// stencil node's column (the stencil's last is `N - 1` further).
    pub clo: f64,
    pub chi: f64,
    pub remove: bool,
}

impl PointLimits {
    pub fn new<S: Shape>(g: &Grid, reach: Reach, remove: bool) -> PointLimits {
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
            inv_dx: 1.0 / g.dx,
            zlo: (band * band_rows) as f64,
            zhi: ((band + 1) * band_rows) as f64,
            clo: c0 as f64,
            chi: c1.saturating_sub(S::N - 1) as f64,
            remove,
        }
    }
}

/// The checks of point `p` after it moved, from its new position and velocity `[x, y, vx, vy]`
/// and stress `s`, in the order of the faults: a non-finite stress, then velocity (one test of
/// their sum on the common path: a finite sum proves every term finite); the speed into
/// `out.vmax`; a non-finite position or one outside the grid (an error, or counted for removal);
/// then band and window (`out.moved`). `hw`: the point's half-widths `[x, y]` [`Shape::coord`]
/// reads.
#[inline(always)]
pub(crate) fn check_point<S: Shape>(
    out: &mut BandOut,
    lim: &PointLimits,
    p: usize,
    [x, y, vx, vy]: [f64; 4],
    s: Sym2,
    hw: &[HalfWidth<f64>; 2],
) {
    let sp = vx * vx + vy * vy;
    let finite = finite_f64(sp + (s.xx + s.yy + s.xy));
    if !finite {
        if !s.is_finite() {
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
    let z = S::coord((y - lim.y0) * lim.inv_dx, &hw[1]);
    let zc = S::coord((x - lim.x0) * lim.inv_dx, &hw[0]);
    if !(z >= lim.zlo && z < lim.zhi && zc >= lim.clo && zc < lim.chi) {
        out.moved = true;
    }
}

/// `x.is_finite()` as one compare (`|x| <= MAX` is false for infinities and NaN), which the
/// per-point tests compile to more cheaply than the bit test of `is_finite`.
#[inline(always)]
pub(crate) fn finite_f64(x: f64) -> bool {
    x.abs() <= f64::MAX
}

/// How GIMP takes the points' half-widths ([`super::shape::GimpShape`]): each point's, or one
/// width per axis that every point has (bit for bit), a power of two in cell units or not.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Widths {
    PerPoint,
    Uniform,
    /// Uniform, and a power of two in cell units (`h / dx`, as the kernels compute it): GIMP's
    /// divisions are then exact products ([`super::shape::GimpExact`]).
    Exact,
}

/// The [`Widths`] of the points `p` on `grid`.
pub(crate) fn gimp_widths(grid: &Grid, p: &Particles) -> Widths {
    use super::shape::power_of_two;
    let (hx, hy) = (&p.half_width_x, &p.half_width_y);
    if hx.is_empty() {
        return Widths::PerPoint;
    }
    let one = |h: &[f64]| h.iter().all(|&v| v.to_bits() == h[0].to_bits());
    if !(one(hx) && one(hy)) {
        Widths::PerPoint
    } else if power_of_two(hx[0] / grid.dx) && power_of_two(hy[0] / grid.dx) {
        Widths::Exact
    } else {
        Widths::Uniform
    }
}
