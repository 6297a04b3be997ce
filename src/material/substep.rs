//! Sub-stepping with error control of a constitutive update (as MFront's MTest and Sloan-type
//! integrators do): an increment is cut into sub-increments until the update's local error
//! estimate is below a tolerance, so that the result does not depend on how the caller sliced the
//! loading.
//!
//! # Error estimate (step doubling)
//! A sub-increment of size `h` (a fraction of the whole increment) is taken once as one update
//! (`a`) and once as two updates of `h/2` (`b`). The return mapping is backward Euler, first order,
//! so `b - a` estimates the local error of `a` (and bounds that of `b`, which is kept). The error
//! is the largest of the mixed absolute/relative measures
//!
//! - stress: `|sigma_a - sigma_b|_max / (s + |sigma_b|_max)`, with the material's stress scale
//!   `s` ([`stress_scale`]: the smallest strength of a decohesive material, `P*` of the
//!   viscous-plastic one) (Pa/Pa);
//! - jumps of every crack: `|u_a - u_b| / (s L/D + |u_b|)` for `u_n`, `u_t` and `u_c` (m/m; `s L/D`
//!   is the jump whose decohesion strain changes the stress by `s`);
//! - crack normals: the angle between them (rad, modulo pi);
//! - a different number of cracks counts as [`DISCRETE`] (rejected until the step is
//!   [`Substepping::min_fraction`] small, then taken);
//! - where the crack state changes discretely in the sub-increment ([`crack_event`]: a crack
//!   created, fully open, closing or reopening), also its elastic stress increment
//!   `|C : de|_max / (s + |sigma_b|_max)`: the event is located by smaller steps to within the
//!   tolerance (both estimates can take it the same way in their first half, where step
//!   doubling sees no difference).
//!
//! A sub-increment is accepted when the error is at most [`Substepping::tolerance`]; the next size
//! is `h 0.9 sqrt(tol/err)` (local error of order `h^2`), at most 4 times larger and at least 10
//! times smaller. A sub-increment the update rejects (an error, e.g. a mixed-control solve that does
//! not converge in a large step) is retried 4 times smaller. At the smallest size
//! ([`Substepping::min_fraction`]) a sub-increment is taken whatever its estimate (a discontinuity
//! of the model, e.g. a crack that loses its cohesion at once, cannot be resolved by smaller
//! steps), and where the update fails even there, the smallest single update 4, 16, ... times
//! larger that succeeds is taken without an estimate (the return mapping can fail on some tiny
//! increments near the compressive cap of `F_n` where larger ones succeed).
//!
//! The generic [`integrate`] does the bookkeeping for any state (the single-point driver integrates
//! its mixed-control state with it); [`update`] is the strain-driven update the MPM calls in place
//! of [`Material::update`], which sub-steps only when the increment is large
//! ([`Substepping::trigger`]).

use super::{Material, MaterialError, PointState};
use crate::tensor::{Sym2, wrap_line_angle};

/// Error value of two results with a different number of cracks (-).
pub const DISCRETE: f64 = 1e30;

/// Settings of the sub-stepping.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Substepping {
    /// Largest accepted local error estimate (-, see the module documentation).
    pub tolerance: f64,
    /// Increments whose elastic stress increment `|C : de|_max` is at most `trigger` times the
    /// material's stress scale are taken as one update without an estimate (0: always estimate).
    pub trigger: f64,
    /// Smallest sub-increment, as a fraction of the increment: at this size a sub-increment is
    /// taken whatever its error estimate (an update that fails there fails the increment).
    pub min_fraction: f64,
    /// Largest number of accepted sub-increments of one increment.
    pub max_substeps: u32,
}

impl Substepping {
    /// The single-point driver's default: every increment estimated, tolerance 1e-5 (path-file key
    /// `substep_tolerance`). Uniaxial tension of Table 3 to e_xx = 0.05 in 1 or 2,000 steps then
    /// ends at the same stress to 1e-5 and the same lead normal to 1e-3 deg (tests/point_paths.rs).
    pub const DRIVER: Substepping = Substepping {
        tolerance: 1e-5,
        trigger: 0.0,
        min_fraction: 1e-9,
        max_substeps: 1_000_000,
    };

    /// The MPM's: only increments whose elastic stress increment exceeds 10 % of the material's
    /// stress scale are estimated, to 1e-3; at most 4096 sub-increments, down to 2^-16 of the step.
    /// In calc 2 with L = 5 km (mpm/schulkes-calc2-L5km.toml) 2.3 % of the cracked points' updates
    /// are estimated, at about 8 % of the step time; in calc 2 with L = 625 m 0.007 %.
    pub const MPM: Substepping = Substepping {
        tolerance: 1e-3,
        trigger: 0.1,
        min_fraction: 1.0 / 65536.0,
        max_substeps: 4096,
    };
}

/// What [`integrate`] did.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Sub-increments accepted (each made of two half updates).
    pub accepted: u32,
    /// Sub-increments rejected (error above the tolerance, or an update that failed).
    pub rejected: u32,
    /// Single updates without an estimate, taken where the update failed at the smallest size.
    pub forced: u32,
}

/// Why [`integrate`] stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum SubstepError<E> {
    /// The update failed at the smallest sub-increment (at fraction `at` of the increment).
    Update { at: f64, error: E },
    /// More than [`Substepping::max_substeps`] sub-increments were needed.
    TooMany { at: f64, substeps: u32 },
}

/// Integrates an increment over its fraction `[0, 1]` from `start` with error control.
/// `step(s, a, b)` advances the state `s` (at fraction `a`) to fraction `b`;
/// `error(start, one, two, h)` compares the result of one step over a sub-increment of size `h`
/// from `start` with that of two half steps (the module documentation). Returns the final state (made of the two-half results) and the counts.
pub fn integrate<S: Clone, E>(
    start: &S,
    ctl: &Substepping,
    mut step: impl FnMut(&S, f64, f64) -> Result<S, E>,
    error: impl Fn(&S, &S, &S, f64) -> f64,
) -> Result<(S, Stats), SubstepError<E>> {
    let mut s = start.clone();
    let mut a = 0.0f64;
    let mut h = 1.0f64;
    let mut st = Stats::default();
    let hmin = ctl.min_fraction.clamp(f64::MIN_POSITIVE, 1.0);
    while a < 1.0 {
        let last = h >= 1.0 - a;
        let b = if last { 1.0 } else { a + h };
        let hh = b - a;
        let m = a + 0.5 * hh;
        let tried = step(&s, a, b).and_then(|one| {
            let mid = step(&s, a, m)?;
            step(&mid, m, b).map(|two| (one, two))
        });
        let smallest = hh <= hmin * (1.0 + 1e-12);
        match tried {
            Err(e) if smallest => {
                // the update fails at the smallest size: step over the spot with the smallest
                // single update (no estimate) that succeeds, 4, 16, ... times larger, at most the
                // rest of the increment
                let mut hf = hh;
                let mut last = e;
                loop {
                    if a + hf >= 1.0 {
                        return Err(SubstepError::Update { at: a, error: last });
                    }
                    hf = (4.0 * hf).min(1.0 - a);
                    let b = if a + hf >= 1.0 { 1.0 } else { a + hf };
                    match step(&s, a, b) {
                        Ok(n) => {
                            s = n;
                            a = b;
                            st.forced += 1;
                            h = hf;
                            break;
                        }
                        Err(e) => last = e,
                    }
                }
            }
            Err(_) => {
                st.rejected += 1;
                h = (0.25 * hh).max(hmin);
            }
            Ok((one, two)) => {
                let err = error(&s, &one, &two, hh);
                let err = if err.is_nan() { f64::INFINITY } else { err };
                if err <= ctl.tolerance || smallest {
                    s = two;
                    a = b;
                    st.accepted += 1;
                    if st.accepted > ctl.max_substeps && a < 1.0 {
                        return Err(SubstepError::TooMany {
                            at: a,
                            substeps: st.accepted,
                        });
                    }
                    let grow = if err > 0.0 {
                        (0.9 * (ctl.tolerance / err).sqrt()).clamp(0.1, 4.0)
                    } else {
                        4.0
                    };
                    h = (hh * grow).max(hmin);
                } else {
                    st.rejected += 1;
                    let shrink = (0.9 * (ctl.tolerance / err).sqrt()).clamp(0.1, 0.5);
                    h = (hh * shrink).max(hmin);
                }
            }
        }
    }
    Ok((s, st))
}

/// The stress scale of a material (Pa) for the error measure: the smallest of the strengths
/// `tau_nf`, `tau_sf`, `f'_c` of a decohesive material, `P*` of a viscous-plastic one, `1e-6 E`
/// for an elastic one (whose update is exact).
pub fn stress_scale(m: &Material) -> f64 {
    match m {
        Material::Decohesive { params: p, .. } => p.tau_nf.min(p.tau_sf).min(p.fc),
        Material::ViscousPlastic { vp, .. } => vp.p_star,
        Material::Elastic { elastic } => 1e-6 * elastic.e,
    }
}

/// Does the crack state change discretely from `a` to `b`: a crack created, a crack fully open,
/// a fully open lead closing (`u_n` to 0) or reopening? Across such an event the update is not
/// smooth in the increment and step doubling can miss its error (both estimates take the event
/// in the same first half), so the step that contains it is made small instead.
pub fn crack_event(a: &PointState, b: &PointState) -> bool {
    a.n_cracks != b.n_cracks
        || a.live_cracks()
            .iter()
            .zip(b.live_cracks())
            .any(|(x, y)| x.broken != y.broken || (x.broken && (x.un > 0.0) != (y.un > 0.0)))
}

/// The error estimate of a sub-increment with the strain increment `de` from `start`, between its
/// results `one` (one step) and `two` (two half steps) at a point of regularisation length `len`
/// (m), as in the module documentation; where a [`crack_event`] happens in either, also the
/// sub-increment's elastic stress increment `|C : de|_max / (s + |sigma|_max)`, so that an event
/// is located to within the tolerance.
pub fn state_error(
    m: &Material,
    len: f64,
    start: &PointState,
    one: &PointState,
    two: &PointState,
    de: Sym2,
) -> f64 {
    let (a, b) = (one, two);
    if a.n_cracks != b.n_cracks {
        return DISCRETE;
    }
    let s = stress_scale(m);
    let scale = s + b.stress.max_abs();
    let mut e = (a.stress - b.stress).max_abs() / scale;
    let el = m.elastic();
    if crack_event(start, a) || crack_event(start, b) {
        e = e.max(el.stress(de).max_abs() / scale);
    }
    let u_scale = s * len / el.plate_modulus();
    for (ca, cb) in a.live_cracks().iter().zip(b.live_cracks()) {
        e = e.max(wrap_line_angle(ca.angle - cb.angle).abs());
        for (x, y) in [(ca.un, cb.un), (ca.ut, cb.ut), (ca.uc, cb.uc)] {
            e = e.max((x - y).abs() / (u_scale + y.abs()));
        }
    }
    e
}

/// [`Material::update`] with sub-stepping where the increment is large: if the elastic stress
/// increment `|C : de|_max` exceeds `ctl.trigger` times [`stress_scale`] (and the material is not
/// elastic), the increment `de` over `dt` (s) is integrated by [`integrate`] (strain increments and
/// time in proportion); otherwise it is one update. On error the state is left unchanged.
pub fn update(
    m: &Material,
    state: &mut PointState,
    de: Sym2,
    dt: f64,
    length: f64,
    ctl: &Substepping,
) -> Result<Stats, MaterialError> {
    let large = !matches!(m, Material::Elastic { .. })
        && m.elastic().stress(de).max_abs() > ctl.trigger * stress_scale(m);
    if !large {
        m.update(state, de, dt, length)?;
        return Ok(Stats {
            accepted: 1,
            ..Default::default()
        });
    }
    let r = integrate(
        state,
        ctl,
        |s: &PointState, a, b| {
            let mut n = *s;
            m.update(&mut n, de * (b - a), dt * (b - a), length)?;
            Ok(n)
        },
        |s0, x, y, h| state_error(m, length, s0, x, y, de * h),
    );
    match r {
        Ok((s, stats)) => {
            *state = s;
            Ok(stats)
        }
        Err(SubstepError::Update { error, .. }) => Err(error),
        // the MPM's limit is reached only with a tolerance no sub-increment meets: take one update
        Err(SubstepError::TooMany { .. }) => {
            m.update(state, de, dt, length)?;
            Ok(Stats::default())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exact integrator (linear growth) is accepted in one sub-increment.
    #[test]
    fn exact_steps_take_one_substep() {
        let ctl = Substepping::DRIVER;
        let (x, st) = integrate(
            &0.0f64,
            &ctl,
            |x: &f64, a, b| Ok::<f64, ()>(x + (b - a)),
            |_, p, q, _| (p - q).abs(),
        )
        .unwrap();
        assert!((x - 1.0).abs() < 1e-15);
        assert_eq!(st.accepted, 1);
    }

    /// Explicit Euler on x' = -10 x (local error h^2): the integrated value approaches exp(-10)
    /// as the tolerance tightens, each time within a small multiple of the tolerance.
    #[test]
    fn error_control_converges_on_an_ode() {
        let exact = (-10.0f64).exp();
        let mut last = f64::INFINITY;
        for tol in [1e-3, 1e-5, 1e-7] {
            let ctl = Substepping {
                tolerance: tol,
                ..Substepping::DRIVER
            };
            let (x, st) = integrate(
                &1.0f64,
                &ctl,
                |x: &f64, a, b| Ok::<f64, ()>(x * (1.0 - 10.0 * (b - a))),
                |_, p, q, _| (p - q).abs(),
            )
            .unwrap();
            let e = (x - exact).abs();
            assert!(e < last, "tol {tol}: error {e} not below {last}");
            assert!(e < 1e3 * tol, "tol {tol}: error {e}");
            assert!(st.accepted > 1);
            last = e;
        }
    }

    /// A step that fails when it is large is retried smaller; one that always fails is reported.
    #[test]
    fn failed_updates_are_retried_smaller() {
        let ctl = Substepping::DRIVER;
        let (x, st) = integrate(
            &0.0f64,
            &ctl,
            |x: &f64, a, b| {
                if b - a > 0.1 {
                    Err("too large")
                } else {
                    Ok(x + (b - a))
                }
            },
            |_, p, q, _| (p - q).abs(),
        )
        .unwrap();
        assert!((x - 1.0).abs() < 1e-12);
        assert!(st.rejected > 0);
        let r = integrate(
            &0.0f64,
            &ctl,
            |_: &f64, _, _| Err::<f64, _>("never"),
            |_, p, q, _| (p - q).abs(),
        );
        assert!(matches!(
            r,
            Err(SubstepError::Update { error: "never", .. })
        ));
    }

    /// The sub-stepped update of Table 3 in one large increment of strain (uniaxial with shear,
    /// through failure to an opening lead) ends where fine plain increments end: with the MPM's
    /// tolerance 10 times closer than one plain update, with the driver's to 0.05 Pa of the
    /// Richardson extrapolation of 10,000 and 20,000 plain updates (the return mapping is first
    /// order: 20,000 plain updates are themselves 0.03 Pa from it).
    #[test]
    fn large_strain_increment_matches_fine_increments() {
        let m = Material::preset("table3").unwrap();
        let de = Sym2::new(2e-3, -0.36 * 2e-3, 4e-4);
        let fine_with = |n: usize| {
            let mut s = PointState::default();
            for _ in 0..n {
                m.update(&mut s, de * (1.0 / n as f64), 1.0 / n as f64, 625.0)
                    .unwrap();
            }
            s
        };
        let fine = fine_with(20_000);
        let mut one = PointState::default();
        m.update(&mut one, de, 1.0, 625.0).unwrap();
        let exact = fine.stress + (fine.stress - fine_with(10_000).stress);
        let d1 = (one.stress - exact).max_abs();
        let d2 = (fine.stress - exact).max_abs();
        let mut d = Vec::new();
        for ctl in [Substepping::MPM, Substepping::DRIVER] {
            let mut s = PointState::default();
            let st = update(&m, &mut s, de, 1.0, 625.0, &ctl).unwrap();
            assert!(st.accepted > 1);
            assert_eq!(s.n_cracks, fine.n_cracks);
            d.push((s.stress - exact).max_abs());
        }
        eprintln!("one update {d1} Pa, sub-stepped {d:?} Pa, 20,000 plain {d2} Pa");
        assert!(d[0] < 0.1 * d1, "{d:?} against {d1} Pa");
        assert!(d[1] < 0.05 && d[1] < d[0], "{d:?} Pa");
    }
}
