//! The single-point driver probes the traced failure surface: proportional stress paths
//! `sigma = r (cos beta, sin beta)` (principal axes x, y; all three components stress-controlled)
//! run from zero to a target radius, and a bisection on the target finds the radius where failure
//! starts (the first path whose end state carries a crack, or that cannot be held). The probed radii
//! agree with the traced envelope (`seaice envelope`).

use seaice::driver::{self, PointPath};
use seaice::envelope::{default_r_max, point};
use seaice::material::DecohesiveParams;
use std::path::Path;

/// Whether the proportional stress path to radius `r` (Pa) at angle `beta` fails. One update per
/// increment (`substep_tolerance = 0`): the path is elastic up to the onset, which the driver
/// locates itself, and past the peak the sub-stepper would retry every failing increment down to
/// its smallest size before the path is refused.
fn fails(material: &str, beta: f64, r: f64) -> bool {
    let text = format!(
        "material = \"{material}\"\nlength = 625.0\nsubstep_tolerance = 0.0\n[[leg]]\nduration = 1.0\nsteps = 50\nstress = {{ xx = {:e}, yy = {:e}, xy = 0.0 }}\n",
        r * beta.cos(),
        r * beta.sin()
    );
    let path = PointPath::parse(&text, Path::new("probe.toml")).unwrap();
    match driver::run(&path) {
        Ok(h) => h.last().unwrap().state.n_cracks > 0,
        // past the peak a stress target cannot be held: failure has started
        Err(_) => true,
    }
}

#[test]
fn proportional_stress_paths_find_the_traced_envelope() {
    for (material, p) in [
        ("table3", DecohesiveParams::table3()),
        ("table2", DecohesiveParams::table2()),
    ] {
        for k in 0..8 {
            let beta = 0.3 + 2.0 * std::f64::consts::PI * k as f64 / 8.0;
            let traced = point(&p, beta, default_r_max(&p));
            assert!(traced.in_range);
            let (mut lo, mut hi) = (0.5 * traced.radius, 1.5 * traced.radius);
            assert!(
                !fails(material, beta, lo),
                "{material} beta {beta}: fails at half the envelope"
            );
            assert!(
                fails(material, beta, hi),
                "{material} beta {beta}: no failure at 1.5 x the envelope"
            );
            for _ in 0..40 {
                let m = 0.5 * (lo + hi);
                if fails(material, beta, m) {
                    hi = m
                } else {
                    lo = m
                }
            }
            let rel = (0.5 * (lo + hi) - traced.radius).abs() / traced.radius;
            assert!(
                rel < 1e-6,
                "{material} beta {beta}: probed {} vs traced {}: {rel:e}",
                0.5 * (lo + hi),
                traced.radius
            );
        }
    }
}
