//! The seed's discussion cases: intact ice (Table 2) with pre-existing leads parallel and
//! perpendicular to the wind (mpm/leads-*.toml, 2.5 km cells, as shipped).

use seaice::mpm::Mpm;
use seaice::mpm::run::build;
use seaice::reference::{rel_l2, sigma_yy_1d};
use seaice::scene::{Scene, load_scene_text};
use std::path::Path;

const PARALLEL: &str = include_str!("../mpm/leads-parallel.toml");
const PERPENDICULAR: &str = include_str!("../mpm/leads-perpendicular.toml");

fn scene(text: &str) -> Scene {
    load_scene_text(text, Path::new("test.toml"), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// sigma_yy relative L2 distance from the seed's 1D calc-1 profile at the points' initial positions.
fn syy_vs_1d(m: &Mpm, s: &Scene) -> f64 {
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    let p = m.particles();
    let num: Vec<f64> = p.stress.iter().map(|s| s.yy).collect();
    let r: Vec<f64> = (0..p.len())
        .map(|k| sigma_yy_1d(s.particles.y[p.id[k] as usize], 50e3, by))
        .collect();
    rel_l2(&num, &r)
}

fn openings(m: &Mpm) -> Vec<f64> {
    let p = m.particles();
    (0..p.len())
        .filter(|&k| p.n_cracks[k] > 0)
        .map(|k| p.cracks[k][0].un)
        .collect()
}

#[test]
fn leads_parallel_to_the_wind_do_not_evolve() {
    let s = scene(PARALLEL);
    let mut m = build(&s, Some(1)).unwrap();
    let cracked0 = openings(&m).len();
    assert!(cracked0 > 0);
    while m.time < s.end {
        let dt = m.stable_dt().min(s.end - m.time);
        m.step(dt).unwrap();
    }
    let un = openings(&m);
    // no new cracks anywhere, the leads keep their opening (within the lateral Poisson squeeze)
    assert_eq!(un.len(), cracked0, "new cracks appeared");
    assert!(m.particles().n_cracks.iter().all(|&n| n <= 1));
    for u in &un {
        assert!(
            (u - 10.0).abs() < 1.5,
            "a parallel lead changed its opening to {u} m"
        );
    }
    // elastic response as in calc 1: the 1D profile within 5% (the free leads remove most of the
    // Poisson coupling that makes calc 1 differ from 1D by 3%)
    let e = syy_vs_1d(&m, &s);
    assert!(e < 0.05, "sigma_yy differs from the calc-1 profile by {e}");
    assert!(m.max_speed() < 1e-5, "not static: {} m/s", m.max_speed());
}

#[test]
fn leads_perpendicular_to_the_wind_close_before_the_elastic_profile_builds() {
    let s = scene(PERPENDICULAR);
    let mut m = build(&s, Some(1)).unwrap();
    let mut t_closed = None;
    let mut t_profile = None;
    let mut err_when_closed = f64::NAN;
    let mut k = 0u64;
    while m.time < s.end {
        let dt = m.stable_dt().min(s.end - m.time);
        m.step(dt).unwrap();
        k += 1;
        if !k.is_multiple_of(20) {
            continue;
        }
        let un = openings(&m);
        let e = syy_vs_1d(&m, &s);
        if t_closed.is_none() && un.iter().all(|&u| u == 0.0) {
            t_closed = Some(m.time);
            err_when_closed = e;
        }
        if t_profile.is_none() && e < 0.1 {
            t_profile = Some(m.time);
        }
    }
    let t_closed = t_closed.expect("the perpendicular leads never closed");
    let t_profile = t_profile.expect("the stress never approached the calc-1 profile");
    assert!(
        t_closed < t_profile,
        "closed at {t_closed} s, profile within 10% at {t_profile} s"
    );
    assert!(
        err_when_closed > 0.1,
        "profile already built when the leads closed: {err_when_closed}"
    );
    // afterwards: elastic, like calc 1
    let e = syy_vs_1d(&m, &s);
    assert!(
        e < 0.05,
        "final sigma_yy differs from the calc-1 profile by {e}"
    );
    assert!(openings(&m).iter().all(|&u| u == 0.0));
}
