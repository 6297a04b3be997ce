//! The constitutive step of a material point inside the MPM step: the objective rotation by the
//! spin increment, then [`Material::update`] with the strain increment (seed "The material-point
//! method", step 3).
//!
//! [`point_update`] is the one place a point's state advances; [`advance_state`] is the same for a
//! [`PointState`] (the single-point driver, tests). The kernels take an intact point whose
//! update is elastic through [`IntactStep`] over [`Lanes`], branch-free, and every other point
//! through [`point_update`] (bit for bit the same stress, since both take the same operations in
//! the same order). The update of a point that is not elastic over the step is sub-stepped
//! where the step's elastic stress increment is large ([`crate::material::substep::update`] with
//! [`crate::material::substep::Substepping::MPM`]); the lanes path takes only points elastic over
//! the whole step (their trial stress inside a convex elastic domain), for which one update is
//! exact. The reference step ([`advance_state`]) goes through the same [`point_update`].

use super::simd::Lanes;
use crate::material::{Crack, DecohesiveParams, MAX_CRACKS, Material, MaterialError, PointState};
use crate::tensor::Sym2;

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
#[derive(Copy, Clone, Debug)]
pub(crate) struct Stiff {
    /// `D (1 - nu)`, `D nu` with `D = E / (1 - nu^2)`.
    pub(crate) a: f64,
    pub(crate) dnu: f64,
}

impl Stiff {
    #[inline(always)]
    pub(crate) fn of(m: &Material) -> Stiff {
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
pub(crate) fn rotate_intact(s: Sym2, dth: f64) -> Sym2 {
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
/// model) and not written back (`solver.ice_state = "evolve"` updates them after the step:
/// [`super::ice_state::after_step`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn point_update(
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
    // sub-stepped where the step's elastic stress increment is large (src/material/substep.rs:
    // more than 10 % of the smallest strength); one update otherwise
    crate::material::substep::update(
        mat,
        st,
        de,
        dt,
        len,
        &crate::material::substep::Substepping::MPM,
    )
    .map(|_| ())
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

/// Which intact points the lanes path of the G2P updates itself ([`IntactStep`]).
pub(crate) const MODEL_ELASTIC: u8 = 0;
/// Decohesive: intact points whose trial stress passes the exp-free first test of
/// [`crate::material::failure::elastic_bound`].
pub(crate) const MODEL_DECOHESIVE: u8 = 1;
/// Any other model (or several materials): every point takes [`point_update`].
pub(crate) const MODEL_OTHER: u8 = 2;

/// The model code ([`MODEL_ELASTIC`], ...) of a scene's materials.
pub(crate) fn model_code(mats: &[Material]) -> u8 {
    match mats {
        [Material::Elastic { .. }] => MODEL_ELASTIC,
        [Material::Decohesive { .. }] => MODEL_DECOHESIVE,
        _ => MODEL_OTHER,
    }
}

/// The constants of the intact step over lanes: [`point_update`]'s inline branch for an intact point
/// (strain and spin, the small-angle rotation of [`rotate_small`], the elastic trial stress and, for
/// the decohesive model, the first test of [`crate::material::failure::elastic_bound`]), lane by
/// lane in its order.
pub(crate) struct IntactStep<L: Lanes> {
    dt: L,
    half_dt: L,
    a: L,
    dnu: L,
    objective: bool,
    /// `(s_m tau_sf)^2`, `tau_nf`, `kappa`, `1/f'_c^2`, `MIN_KB` (decohesive).
    bound: [L; 5],
}

/// An intact step over lanes: the trial stress, `tr(de)`, and which lanes it finishes.
pub(crate) struct Intact<L: Lanes> {
    pub stress: [L; 3],
    pub trace: L,
    pub ok: L::Mask,
}

impl<L: Lanes> IntactStep<L> {
    #[inline(always)]
    pub fn new(mat: &Material, k: &Stiff, dt: f64, objective: bool) -> Self {
        let prm = match mat {
            Material::Decohesive { params, .. } => *params,
            _ => DecohesiveParams::table2(),
        };
        let sa = prm.s_m * prm.tau_sf;
        IntactStep {
            dt: L::splat(dt),
            half_dt: L::splat(0.5 * dt),
            a: L::splat(k.a),
            dnu: L::splat(k.dnu),
            objective,
            bound: [
                L::splat(sa * sa),
                L::splat(prm.tau_nf),
                L::splat(prm.kappa),
                L::splat(1.0 / (prm.fc * prm.fc)),
                L::splat(crate::material::failure::MIN_KB),
            ],
        }
    }

    /// The step of model `M` from the velocity gradient `g` and stress `s`: `ok` where the point
    /// needs no more (turned by less than the small-angle range and, decohesive, proved elastic);
    /// elsewhere the caller keeps `s` and takes [`point_update`].
    #[inline(always)]
    pub fn run<const M: u8>(&self, g: [L; 4], s: [L; 3]) -> Intact<L> {
        let (one, zero, half) = (L::splat(1.0), L::splat(0.0), L::splat(0.5));
        // strain_and_spin
        let (exx, eyy) = (self.dt.mul(g[0]), self.dt.mul(g[3]));
        let exy = self.half_dt.mul(g[1].add(g[2]));
        let dth = self.half_dt.mul(g[2].sub(g[1]));
        let [sxx, syy, sxy] = s;
        let (r, small) = if self.objective {
            // rotate_small and rotate_by
            let phi = dth.add(dth);
            let p2 = phi.mul(phi);
            let s2 = phi.sub(phi.mul(p2.mul(L::splat(1.0 / 6.0))));
            let cm = L::splat(-0.5).mul(p2);
            let d = half.mul(sxx.sub(syy));
            let dxx = cm.mul(d).sub(s2.mul(sxy));
            let dxy = s2.mul(d).add(cm.mul(sxy));
            (
                [sxx.add(dxx), syy.sub(dxx), sxy.add(dxy)],
                phi.abs().lt(L::splat(1e-4)),
            )
        } else {
            (s, one.ge(zero))
        };
        // trial = s + Stiff::stress(de)
        let tr = exx.add(eyy);
        let dnu_tr = self.dnu.mul(tr);
        let trial = [
            r[0].add(self.a.mul(exx).add(dnu_tr)),
            r[1].add(self.a.mul(eyy).add(dnu_tr)),
            r[2].add(self.a.mul(exy)),
        ];
        let ok = match M {
            MODEL_ELASTIC => small,
            MODEL_DECOHESIVE => L::and(small, self.first_test(trial)),
            _ => zero.gt(one),
        };
        Intact {
            stress: trial,
            trace: tr,
            ok,
        }
    }

    /// The exp-free first test of [`crate::material::failure::elastic_bound`]`(prm, trial, 1.0)`,
    /// lane by lane in its order: true where `kb1 < 1` and `a + kb1 / (1 - kb1) < 0` (the trial is
    /// elastic). A change to that test must be mirrored here (the G2P tests compare the two).
    #[inline(always)]
    fn first_test(&self, [txx, tyy, txy]: [L; 3]) -> L::Mask {
        let (one, zero, half) = (L::splat(1.0), L::splat(0.0), L::splat(0.5));
        let [sa2, tau_nf, kappa, inv_fc2, min_kb] = self.bound;
        let p = half.mul(txx.add(tyy));
        let d = half.mul(txx.sub(tyy));
        let q2 = d.mul(d).add(txy.mul(txy));
        let a = q2.div(sa2);
        let q = q2.sqrt();
        let s1 = p.add(q);
        let m2 = q.sub(p).max(zero);
        let inner = s1
            .div(tau_nf)
            .sub(one)
            .add(one.mul(m2).mul(m2).mul(inv_fc2));
        let kb1 = kappa.mul(inner).max(min_kb);
        let r = a.add(kb1.div(one.sub(kb1)));
        L::and(kb1.lt(one), r.lt(zero))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn strain_increment_uses_tensor_shear() {
        let (de, th) = strain_and_spin([1.0, 2.0, 4.0, 3.0], 0.5);
        assert_eq!(de, Sym2::new(0.5, 1.5, 1.5));
        assert_eq!(th, 0.5);
    }
}
