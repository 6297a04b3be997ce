//! Material points, struct-of-arrays for the hot data.
//!
//! Each point carries position `x, y` (m), velocity `vx, vy` (m/s), mass `m = rho h A` (kg, constant),
//! area `A` (m2, updated with the areal strain), thickness `h` (m, constant: the seed neglects its
//! variation), compactness `c` (-, in (0, 1], constant here; the viscous-plastic strength depends on
//! it), the constitutive state (stress (Pa) and cracks, split so that an uncracked point
//! moves only its stress through memory; together they are a [`PointState`]), the material's
//! regularisation length `L` (m, the point's initial size `sqrt(A_0)`), its half-width per axis
//! (m, half its initial size: the domain GIMP spreads it over), the index of its material and a
//! stable id (its index at seeding), which names it in errors and outputs.

use crate::material::{Crack, MAX_CRACKS, PointState};
use crate::tensor::Sym2;

/// The material points of a run.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub mass: Vec<f64>,
    pub area: Vec<f64>,
    pub thick: Vec<f64>,
    /// Ice compactness (-), in (0, 1].
    pub conc: Vec<f64>,
    pub len: Vec<f64>,
    /// Half-widths `l_x`, `l_y` (m) of the point's domain: half its initial size along each axis
    /// (a point seeded on a spacing `h_x x h_y` has `h_x/2`, `h_y/2`), kept over the run (uGIMP,
    /// [`super::shape::Gimp`]); read by GIMP only. Two streams, so that the kernels load them
    /// as lanes.
    pub half_width_x: Vec<f64>,
    pub half_width_y: Vec<f64>,
    pub stress: Vec<Sym2>,
    pub n_cracks: Vec<u8>,
    pub cracks: Vec<[Crack; MAX_CRACKS]>,
    pub mat: Vec<u16>,
    pub id: Vec<u32>,
    /// Scratch (MUSL only): grid velocity interpolated at the point, for the deferred position update.
    pub(crate) gvx: Vec<f64>,
    pub(crate) gvy: Vec<f64>,
}

/// One point to add.
#[derive(Copy, Clone, Debug)]
pub struct NewPoint {
    pub x: f64,
    pub y: f64,
    pub area: f64,
    pub thick: f64,
    /// Ice compactness (-), in (0, 1].
    pub compactness: f64,
    pub density: f64,
    pub mat: u16,
}

macro_rules! each_array {
    ($s:ident, $f:ident $(, $a:expr)*) => {{
        $s.x.$f($($a),*); $s.y.$f($($a),*); $s.vx.$f($($a),*); $s.vy.$f($($a),*);
        $s.mass.$f($($a),*); $s.area.$f($($a),*); $s.thick.$f($($a),*); $s.conc.$f($($a),*);
        $s.len.$f($($a),*); $s.half_width_x.$f($($a),*); $s.half_width_y.$f($($a),*);
        $s.stress.$f($($a),*); $s.n_cracks.$f($($a),*); $s.cracks.$f($($a),*); $s.mat.$f($($a),*);
        $s.id.$f($($a),*);
    }};
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a point at rest and unstressed: `m = rho h A`, `L = sqrt(A)`, half-width
    /// `sqrt(A)/2` on both axes (a square point; a scene seeding on a rectangular spacing sets it).
    pub fn push(&mut self, p: NewPoint) {
        let id = self.id.len() as u32;
        self.x.push(p.x);
        self.y.push(p.y);
        self.vx.push(0.0);
        self.vy.push(0.0);
        self.mass.push(p.density * p.thick * p.area);
        self.area.push(p.area);
        self.thick.push(p.thick);
        self.conc.push(p.compactness);
        self.len.push(p.area.sqrt());
        self.half_width_x.push(0.5 * p.area.sqrt());
        self.half_width_y.push(0.5 * p.area.sqrt());
        self.stress.push(Sym2::ZERO);
        self.n_cracks.push(0);
        self.cracks.push([Crack::default(); MAX_CRACKS]);
        self.mat.push(p.mat);
        self.id.push(id);
    }

    /// The full constitutive state of point `p`.
    #[inline]
    pub fn state(&self, p: usize) -> PointState {
        let n = self.n_cracks[p];
        PointState {
            stress: self.stress[p],
            n_cracks: n,
            cracks: if n > 0 {
                self.cracks[p]
            } else {
                Default::default()
            },
            compactness: self.conc[p],
            thickness: self.thick[p],
        }
    }

    /// Copies `src` into `self`, reusing allocations.
    pub fn copy_from(&mut self, src: &Particles) {
        macro_rules! cp {
            ($($f:ident),*) => { $( self.$f.clear(); self.$f.extend_from_slice(&src.$f); )* };
        }
        cp!(
            x,
            y,
            vx,
            vy,
            mass,
            area,
            thick,
            conc,
            len,
            half_width_x,
            half_width_y,
            stress,
            n_cracks,
            cracks,
            mat,
            id
        );
    }

    /// Reorders all arrays by `perm` (new position k holds old point `perm[k]`).
    pub fn permute(&mut self, perm: &[u32], scratch: &mut Particles) {
        macro_rules! pm {
            ($($f:ident),*) => { $(
                scratch.$f.clear();
                scratch.$f.extend(perm.iter().map(|&k| self.$f[k as usize]));
                std::mem::swap(&mut self.$f, &mut scratch.$f);
            )* };
        }
        pm!(
            x,
            y,
            vx,
            vy,
            mass,
            area,
            thick,
            conc,
            len,
            half_width_x,
            half_width_y,
            stress,
            n_cracks,
            cracks,
            mat,
            id
        );
    }

    /// Removes the points whose `keep` flag is false, preserving the order of the rest.
    pub fn retain(&mut self, keep: &[bool]) {
        macro_rules! rt {
            ($($f:ident),*) => { $( { let mut k = 0; self.$f.retain(|_| { let r = keep[k]; k += 1; r }); } )* };
        }
        rt!(
            x,
            y,
            vx,
            vy,
            mass,
            area,
            thick,
            conc,
            len,
            half_width_x,
            half_width_y,
            stress,
            n_cracks,
            cracks,
            mat,
            id
        );
    }

    /// Reserves room for `n` more points.
    pub fn reserve(&mut self, n: usize) {
        each_array!(self, reserve, n);
    }
}
