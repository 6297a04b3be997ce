//! Free drift with Coriolis and quadratic drag (issue 22): a strengthless-in-effect block (a rigid
//! translation makes no stress) in open water reaches the analytic steady drift of
//! `seaice::mpm::free_drift`, with the box test's constants and uniform forcing (the MPM's nodal
//! scheme, implicit drag and Coriolis with the lagged drag magnitude, has the exact steady state as
//! its fixed point).
mod common;
use common::*;
use seaice::mpm::WaterDrag;
use seaice::mpm::free_drift::FreeDrift;

#[test]
fn block_reaches_the_steady_drift_with_coriolis_and_quadratic_drag() {
    let s = scene(
        DRIFT,
        &[
            "grid.cell=2000.0",
            "forcing.wind.velocity=[8.0, -6.5]",
            "forcing.wind.air_density=1.3",
            "forcing.wind.drag_coefficient=1.2e-3",
            "forcing.water.law=\"quadratic\"",
            "forcing.water.density=1026.0",
            "forcing.water.drag_coefficient=5.5e-3",
            "forcing.water.current=[0.01, -0.005]",
            "forcing.coriolis={ parameter = 1.46e-4 }",
            "ice.0.thickness=0.3",
            "ice.0.density=900.0",
        ],
    );
    let p = FreeDrift {
        air_stress: s.forcing.wind_stress,
        water: WaterDrag::Quadratic {
            k: 1026.0 * 5.5e-3,
            turning: 0.0,
        },
        current: [0.01, -0.005],
        mass_per_area: 900.0 * 0.3,
        coriolis: 1.46e-4,
        tilt: false,
        stress_factor: 1.0,
    };
    let want = p.steady_velocity().unwrap();
    let tr = p.relaxation_time().unwrap();
    // 11 m/s of wind: 0.18 m/s relative to the ocean, turned right of the stress by Coriolis
    let rel = (want[0] - 0.01).hypot(want[1] + 0.005);
    assert!(
        rel > 0.1 && rel < 0.2 && tr > 200.0 && tr < 400.0,
        "{rel} {tr}"
    );
    let mut m = model(&s);
    advance(&mut m, 15.0 * tr);
    for k in 0..m.particles().len() {
        let v = [m.particles().vx[k], m.particles().vy[k]];
        assert!(
            (v[0] - want[0]).hypot(v[1] - want[1]) < 1e-5 * rel,
            "point {k}: {v:?} vs {want:?}"
        );
    }
}
