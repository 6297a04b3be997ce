//! How a material point's ice thickness `h` (m) and concentration `A` (-) follow the motion: the
//! point-local part of the continuity equations (no thermodynamics). The choice per rheology
//! (`solver.ice_state = "evolve"`, [`after_step`]): mpm/README.md, "Thickness and concentration".
//!
//! A point carries its area `a` (m2, updated each step as `a' = a (1 + tr(de))`, `de = dt sym(L)`),
//! its ice volume `V = h A a` (m3, constant: the mass `rho V` is conserved), `h` (the thickness of
//! the ice where there is ice) and `A` (the ice-covered fraction of `a`).
//!
//! **Hibler's continuity (viscous-plastic ice, [`IceStateLaw::Hibler`]).** Hibler (1979) advects
//! the mean thickness `H = h A` and `A` with the velocity, `dH/dt + H div u = 0`,
//! `dA/dt + A div u = 0`, and caps `A <= 1` (the excess converging area goes into ridges: it
//! thickens the ice). For a point whose area changes by `J = a'/a` over a step: `H' = H / J`,
//! `A' = min(1, A / J)`, `h' = H' / A'`. Divergence opens water at constant `h`; convergence closes
//! the open water first, then (at `A = 1`) thickens the ice. `h' A' a' = h A a` exactly up to
//! rounding ([`hibler_step`]).
//!
//! **Leads (decohesive and elastic ice, [`IceStateLaw::Leads`]).** The open water is that of the
//! open leads, resolved by the cracks: a crack's normal jump `u_n` (m) opens the decohesion strain
//! `e_d = sym([u] (x) n) / L` (seed eq 7), whose trace `u_n / L` is the area the lead adds to the
//! point per unit area. The ice between the leads (the continuum) changes its area by the rest of
//! the areal strain, `tr(de) - sum_c d<u_n>/L`: it is elastic, so it neither opens water nor ridges.
//! With `W = sum_c <u_n,c> / L` (the lead strain of the point) the concentration is
//! `A = A_c exp(-W)`, `A_c` the concentration of the continuum (the scene's initial `A`, constant):
//! path-independent (a lead that closes to `u_n = 0` returns `A` to `A_c` exactly), `A <= A_c <= 1`
//! and, to first order in the strain, the ice area `A a` changes only with the continuum's strain.
//! Stepped as `A' = A exp(-(W' - W))` ([`leads_step`]), then `h = V / (A a)`
//! ([`thickness_from_volume`]): the ice thickens or thins only with the (small, reversible) elastic
//! areal strain of the continuum; no ridging (the seed's closing model has none). The open-water
//! area of the point's leads is `a A_c (1 - exp(-W))` ([`lead_open_water`]), `~ a W = a u_n / L`
//! (`= u_n d` for `L = d = sqrt(a)`, the point's side: the lead's opening times its length across
//! an axis-aligned square; `src/mpm/leads.rs` counts `u_n d / max(|cos|, |sin|)`, up to sqrt 2 more
//! for a diagonal lead).
//!
//! **Strength scaling.** Stresses here are Cauchy (per unit thickness, Pa) and the MPM's internal
//! force multiplies them by the point's ice volume factor `h a` (seed eq 1: `div(sigma h)`): the
//! force per unit length the ice transmits scales with `h` for every model. Viscous-plastic: the
//! strength per unit thickness is `P/h = P* A exp(-C (1 - A))` (Hibler's `P = P* H exp(-C(1-A))`,
//! `H = h A`, divided by `h`), so the thickness-integrated strength is `P* H exp(-C (1 - A))` with
//! the point's current `A` and `H = V/a`. Decohesive: the strengths (`tau_nf`, `tau_sf`, `f'_c`)
//! are those of the ice between the leads and do not depend on `A`: the open water is in the cracks
//! (a fully open crack carries no traction), and scaling the strength by `A` again would count it
//! twice; the thickness-integrated strength is `h tau` with the point's `h`.

use super::particles::Particles;
use crate::material::Material;

/// Which continuity law a point follows.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum IceStateLaw {
    /// Hibler (1979): `H = hA` and `A` advected, `A <= 1` (ridging).
    Hibler,
    /// Open water from the open leads, elastic continuum (decohesive and elastic materials).
    Leads,
}

/// Thickness and concentration of a point.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct IceState {
    /// Ice thickness `h` (m), where there is ice.
    pub h: f64,
    /// Concentration `A` (-), in (0, 1].
    pub a: f64,
}

/// Hibler's continuity over a step whose area ratio is `j = a'/a` (> 0): `H' = hA/j`,
/// `A' = min(1, A/j)`, `h' = H'/A'`.
#[inline]
pub fn hibler_step(s: IceState, j: f64) -> IceState {
    let mean = s.h * s.a / j;
    let a = (s.a / j).min(1.0);
    IceState { h: mean / a, a }
}

/// The lead strain `W = sum_c <u_n,c> / L` (-) of a point's live cracks' normal jumps `u_n` (m),
/// regularisation length `len` (m).
#[inline]
pub fn lead_strain(un: impl IntoIterator<Item = f64>, len: f64) -> f64 {
    un.into_iter().map(|u| u.max(0.0)).sum::<f64>() / len
}

/// Concentration after the lead strain changed from `w_old` to `w_new`: `A exp(-(w_new - w_old))`,
/// at most 1.
#[inline]
pub fn leads_step(a: f64, w_old: f64, w_new: f64) -> f64 {
    if w_new == w_old {
        return a;
    }
    (a * (w_old - w_new).exp()).min(1.0)
}

/// Thickness `h = V / (A a)` (m) of ice volume `volume` (m3) on area `area` (m2) at concentration
/// `a_conc`.
#[inline]
pub fn thickness_from_volume(volume: f64, a_conc: f64, area: f64) -> f64 {
    volume / (a_conc * area)
}

/// Open-water area (m2) of a point's leads: `area A_c (1 - exp(-W))` with `A_c = A exp(W)` the
/// continuum's concentration.
#[inline]
pub fn lead_open_water(area: f64, a_conc: f64, w: f64) -> f64 {
    area * a_conc * w.exp_m1()
}

/// One step of a point's state: `area_old -> area_new` (m2), the lead strain `w_old -> w_new`
/// (ignored by Hibler's law), ice volume `volume` (m3).
pub fn step(
    law: IceStateLaw,
    s: IceState,
    volume: f64,
    (area_old, area_new): (f64, f64),
    (w_old, w_new): (f64, f64),
) -> IceState {
    match law {
        IceStateLaw::Hibler => hibler_step(s, area_new / area_old),
        IceStateLaw::Leads => {
            let a = leads_step(s.a, w_old, w_new);
            IceState {
                h: thickness_from_volume(volume, a, area_new),
                a,
            }
        }
    }
}

/// The law of a material's points: Hibler's for viscous-plastic ice, the open-leads law for the
/// others.
pub fn law_of(m: &Material) -> IceStateLaw {
    match m {
        Material::ViscousPlastic { .. } => IceStateLaw::Hibler,
        _ => IceStateLaw::Leads,
    }
}

/// The lead strain `W` of point `k` of `p` (its live cracks' normal jumps over its length `L`).
#[inline]
pub fn point_lead_strain(p: &Particles, k: usize) -> f64 {
    let n = p.n_cracks[k] as usize;
    if n == 0 {
        return 0.0;
    }
    lead_strain(p.cracks[k][..n].iter().map(|c| c.un), p.len[k])
}

/// What the update after a step needs of the points before it (`solver.ice_state = "evolve"`):
/// their areas `a_p` (m2) and lead strains `W` (-), into `area` and `w`.
pub fn before_step(p: &Particles, area: &mut Vec<f64>, w: &mut Vec<f64>) {
    area.clear();
    area.extend_from_slice(&p.area);
    w.clear();
    w.extend((0..p.len()).map(|k| point_lead_strain(p, k)));
}

/// The points' `h` and `A` after a step ([`step`] with the law of each point's material), from
/// their areas and lead strains before it ([`before_step`]); the ice volume `h A a_p` of each
/// point is kept (its mass does not change).
pub fn after_step(p: &mut Particles, mats: &[Material], area: &[f64], w: &[f64]) {
    for k in 0..p.len() {
        let law = law_of(&mats[p.mat[k] as usize]);
        let s = IceState {
            h: p.thick[k],
            a: p.conc[k],
        };
        let w_new = match law {
            IceStateLaw::Hibler => 0.0,
            IceStateLaw::Leads => point_lead_strain(p, k),
        };
        let volume = s.h * s.a * area[k];
        let n = step(law, s, volume, (area[k], p.area[k]), (w[k], w_new));
        p.thick[k] = n.h;
        p.conc[k] = n.a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hibler_opens_water_then_ridges() {
        let s = IceState { h: 0.3, a: 1.0 };
        // 10 % divergence: A = 1/1.1, h unchanged
        let d = hibler_step(s, 1.1);
        assert!((d.a - 1.0 / 1.1).abs() < 1e-15 && (d.h - 0.3).abs() < 1e-15);
        // converge back by 5 %: open water closes, h still 0.3
        let c = hibler_step(d, 1.0 / 1.05);
        assert!((c.a - 1.05 / 1.1).abs() < 1e-15 && (c.h - 0.3).abs() < 1e-15);
        // a further 20 % convergence: A = 1 and the ice ridges to h = V/a
        let r = hibler_step(c, 0.8);
        let want = 0.3 * c.a / 0.8;
        assert!(r.a == 1.0 && (r.h - want).abs() < 1e-15);
        assert!(r.h > 0.3);
    }

    #[test]
    fn leads_return_to_the_continuum_concentration() {
        // L = 2 km, a crack opens to 40 m, then closes
        let (len, a0) = (2000.0, 0.95);
        let mut a = a0;
        let mut w = 0.0;
        for un in [5.0, 20.0, 40.0, 30.0, 10.0, 0.0] {
            let w2 = lead_strain([un], len);
            a = leads_step(a, w, w2);
            w = w2;
            assert!((a - a0 * (-un / len).exp()).abs() < 1e-15, "{un}");
        }
        assert!((a - a0).abs() < 1e-15);
        // a negative u_n (never stored, but clipped) counts as closed
        assert_eq!(lead_strain([-3.0, 10.0], 10.0), 1.0);
        // open water of a 40 m lead across a 2 km square with L = d: ~ u_n d
        let w = lead_strain([40.0], 2000.0);
        let ow = lead_open_water(4e6, (-w).exp(), w);
        assert!((ow - 4e6 * (1.0 - (-w).exp())).abs() < 1e-6);
        assert!((ow - 40.0 * 2000.0).abs() < 0.02 * 40.0 * 2000.0);
    }

    proptest! {
        #[test]
        fn volume_is_conserved_and_a_stays_in_range(
            steps in prop::collection::vec((-0.02f64..0.02, -0.5f64..1.0), 1..200),
            a0 in 0.3f64..=1.0,
            h0 in 0.1f64..3.0,
        ) {
            for law in [IceStateLaw::Hibler, IceStateLaw::Leads] {
                let area0 = 4e6;
                let vol = h0 * a0 * area0;
                let (mut s, mut area, mut un, mut w) = (IceState { h: h0, a: a0 }, area0, 0.0f64, 0.0);
                for &(tr, dun) in &steps {
                    let area2 = area * (1.0 + tr);
                    un = (un + dun).max(0.0);
                    let w2 = lead_strain([un], 2000.0);
                    s = step(law, s, vol, (area, area2), (w, w2));
                    area = area2;
                    w = w2;
                    prop_assert!(s.a > 0.0 && s.a <= 1.0 && s.h > 0.0);
                    let v = s.h * s.a * area;
                    prop_assert!((v - vol).abs() <= 1e-12 * vol, "{law:?}: {v} vs {vol}");
                }
                if law == IceStateLaw::Leads {
                    prop_assert!((s.a - a0 * (-w).exp()).abs() <= 1e-12);
                }
            }
        }
    }
}
