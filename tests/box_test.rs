//! The Mehlmann et al. (2021) box test's forcing and ice state (issue 22): analytic wind and
//! current fields reach the nodes as `src/mpm/surface_stress.rs` computes them; through that
//! per-node path a strengthless block reaches the analytic free drift (`seaice::mpm::free_drift`);
//! the box scenes (`mpm/mehlmann-box.toml`, `mpm/mehlmann-box-vp.toml`) at 32 km run a few steps with
//! finite states, `F <= 1e-10` at every decohesive point, mass and ice volume conserved.
mod common;
use common::*;
use seaice::field::VectorField;
use seaice::mpm::forcing_fields::{FieldForcing, VelocitySource, WindFile};
use seaice::mpm::free_drift::FreeDrift;
use seaice::mpm::run::{build, fill_field_forcing};
use seaice::mpm::surface_stress::air_stress;
use seaice::mpm::{Mpm, WaterDrag};
use seaice::scene::{Scene, load_scene_text};
use std::path::Path;

fn box_scene(which: &str, sets: &[&str]) -> Scene {
    let (text, file) = match which {
        "vp" => (
            include_str!("../mpm/mehlmann-box-vp.toml"),
            "mpm/mehlmann-box-vp.toml",
        ),
        _ => (
            include_str!("../mpm/mehlmann-box.toml"),
            "mpm/mehlmann-box.toml",
        ),
    };
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene_text(text, Path::new(file), &sets).unwrap_or_else(|e| panic!("{e}"))
}

/// Every stored node (ghosts at the domain's edge) takes the wind stress
/// `rho_a C_a |u_a| u_a` of the Mehlmann wind at its position and the step's time, and the
/// ocean current there.
#[test]
fn nodes_receive_the_air_stress_of_the_wind_at_their_position() {
    let s = box_scene("decohesive", &["grid.cell=64000.0"]);
    let mut m = build(&s, Some(1)).unwrap();
    let (wind, ocean) = (
        VectorField::mehlmann2021_wind(),
        VectorField::mehlmann2021_ocean(),
    );
    let g = *m.grid();
    for t in [0.0, 30_000.5, 150_000.0] {
        fill_field_forcing(&s, m.node_data_mut(), t).unwrap();
        let d = m.node_data();
        assert_eq!(d.wind_stress().len(), g.len());
        let mut largest: f64 = 0.0;
        for j in -1..=g.ny as i32 + 1 {
            for i in -1..=g.nx as i32 + 1 {
                let k = g.index(i, j);
                let x = g.x0 + i.clamp(0, g.nx as i32) as f64 * g.dx;
                let y = g.y0 + j.clamp(0, g.ny as i32) as f64 * g.dx;
                let want = air_stress(1.3, 1.2e-3, wind.at(x, y, t), 0.0);
                let got = d.wind_stress()[k];
                for c in 0..2 {
                    assert!(
                        (got[c] - want[c]).abs() <= 1e-15,
                        "node ({i}, {j}) at {t} s: {got:?} vs {want:?}"
                    );
                }
                let uo = ocean.at(x, y, t);
                assert_eq!(d.current()[k], uo, "node ({i}, {j})");
                largest = largest.max(got[0].hypot(got[1]));
            }
        }
        // the cyclone's peak stress rho_a C_a (30/e)^2 = 0.19 N/m2 is sampled near its ring
        assert!(largest > 0.1 && largest < 0.1901, "{largest}");
    }
}

/// Uniform wind and current given as fields (the per-node path: `FieldForcing` filled into the
/// nodes each step, Coriolis relative to the current) drive a rigidly drifting block to the
/// analytic steady free drift with the geostrophic tilt.
#[test]
fn free_drift_through_the_field_path_matches_the_analytic_drift() {
    let s = scene(
        DRIFT,
        &[
            "grid.cell=2000.0",
            "forcing.wind.velocity=[8.0, -6.5]",
            "forcing.water.law=\"quadratic\"",
            "forcing.water.density=1026.0",
            "forcing.water.drag_coefficient=5.5e-3",
            "forcing.water.current=[0.0, 0.0]",
            "forcing.coriolis={ parameter = 1.46e-4 }",
            "ice.0.thickness=0.3",
            "ice.0.density=900.0",
        ],
    );
    let (ua, uo) = ([8.0, -6.5], [0.05, -0.03]);
    let ff = FieldForcing {
        wind: Some(WindFile {
            field: VelocitySource::Field(VectorField::Uniform(ua)),
            c_a: 1.2e-3,
            rho_a: 1.3,
            alpha: 0.0,
        }),
        current: Some(VelocitySource::Field(VectorField::Uniform(uo))),
        relative_to_current: true,
    };
    let p = FreeDrift {
        air_stress: air_stress(1.3, 1.2e-3, ua, 0.0),
        water: WaterDrag::Quadratic {
            k: 1026.0 * 5.5e-3,
            turning: 0.0,
        },
        current: uo,
        mass_per_area: 900.0 * 0.3,
        coriolis: 1.46e-4,
        tilt: true,
        stress_factor: 1.0,
    };
    let want = p.steady_velocity().unwrap();
    let tr = p.relaxation_time().unwrap();
    let mut m: Mpm = model(&s);
    // nothing uniform left: only the node data drives the block
    m.forcing.wind_stress = [0.0; 2];
    let g = *m.grid();
    let rel = (want[0] - uo[0]).hypot(want[1] - uo[1]);
    while m.time < 15.0 * tr {
        let dt = m.stable_dt().min(15.0 * tr - m.time);
        ff.fill(&g, m.time + 0.5 * dt, 1.0, m.node_data_mut())
            .unwrap();
        m.step(dt).unwrap();
    }
    // without the tilt the drift differs by more than the tolerance
    let no_tilt = FreeDrift { tilt: false, ..p }.steady_velocity().unwrap();
    assert!((no_tilt[0] - want[0]).hypot(no_tilt[1] - want[1]) > 1e-3 * rel);
    for k in 0..m.particles().len() {
        let v = [m.particles().vx[k], m.particles().vy[k]];
        assert!(
            (v[0] - want[0]).hypot(v[1] - want[1]) < 1e-5 * rel,
            "point {k}: {v:?} vs {want:?}"
        );
    }
}

/// Total mass and total ice volume `sum h A a_p` of the points.
fn totals(m: &Mpm) -> (f64, f64) {
    let p = m.particles();
    let mass = p.mass.iter().sum();
    let vol = (0..p.len())
        .map(|k| p.thick[k] * p.conc[k] * p.area[k])
        .sum();
    (mass, vol)
}

/// The box scenes at 32 km (1,024 points) for 12 steps (about 75 min), with `ice_state =
/// "evolve"`: finite states, `F <= 1e-10` at the decohesive points, mass and ice volume kept,
/// and h and A changed by the motion.
#[test]
fn box_scenes_at_32_km_keep_mass_and_volume() {
    for which in ["decohesive", "vp"] {
        let s = box_scene(which, &["grid.cell=32000.0"]);
        let mut m = build(&s, Some(1)).unwrap();
        let (m0, v0) = totals(&m);
        let h0 = m.particles().thick.clone();
        for _ in 0..12 {
            let dt = m.stable_dt();
            let t = m.time + 0.5 * dt;
            fill_field_forcing(&s, m.node_data_mut(), t).unwrap();
            m.step(dt).unwrap_or_else(|e| panic!("{which}: {e}"));
            let p = m.particles();
            for k in 0..p.len() {
                let st = p.state(k);
                let vals = [p.x[k], p.vx[k], p.vy[k], p.thick[k], p.conc[k], p.area[k]];
                assert!(vals.iter().all(|v| v.is_finite()), "{which}: point {k}");
                assert!(
                    p.conc[k] > 0.0 && p.conc[k] <= 1.0,
                    "{which}: A {}",
                    p.conc[k]
                );
                let mat = &m.materials()[p.mat[k] as usize];
                if which == "decohesive" {
                    let f = seaice::driver::point_f(mat, &st);
                    assert!(f <= 1e-10, "{which}: point {k}: F = {f:e}");
                }
            }
            let (m1, v1) = totals(&m);
            assert!((m1 - m0).abs() <= 1e-14 * m0, "{which}: mass {m1} vs {m0}");
            assert!(
                (v1 - v0).abs() <= 1e-12 * v0,
                "{which}: volume {v1} vs {v0}"
            );
        }
        let p = m.particles();
        let dh = (0..p.len())
            .map(|k| (p.thick[k] - h0[k]).abs())
            .fold(0.0, f64::max);
        assert!(dh > 1e-9, "{which}: h unchanged");
        let vmax = (0..p.len())
            .map(|k| p.vx[k].hypot(p.vy[k]))
            .fold(0.0, f64::max);
        assert!(vmax > 0.05 && vmax < 0.5, "{which}: {vmax}");
    }
}

/// The points' streams as bits.
fn point_bits(m: &Mpm) -> Vec<u64> {
    let p = m.particles();
    (0..p.len())
        .flat_map(|k| {
            let s = p.stress[k];
            [
                p.x[k], p.y[k], p.vx[k], p.vy[k], p.area[k], p.thick[k], p.conc[k], s.xx, s.yy,
                s.xy,
            ]
            .map(f64::to_bits)
        })
        .collect()
}

/// Uniform wind and current written as fields (`forcing.wind.field = [vx, vy]`,
/// `current = { type = "uniform", ... }`), `relative_to_current = false`, `stress_weight =
/// "none"` and `ice_state = "constant"` are today's uniform path: the same forcing, no per-node
/// data, and the same bits after a run as the array keys.
#[test]
fn uniform_fields_and_default_keys_run_bitwise_as_the_uniform_forcing() {
    let base = [
        "grid.cell=2000.0",
        "forcing.water.law=\"quadratic\"",
        "forcing.coriolis={ parameter = 1.46e-4 }",
        "ice.0.material=\"table2\"",
    ];
    let plain = [
        &base[..],
        &[
            "forcing.wind.velocity=[8.0, -6.5]",
            "forcing.water.current=[0.01, -0.005]",
        ],
    ]
    .concat();
    let fields = [
        &base[..],
        &[
            "forcing.water.current={ type = \"uniform\", value = [0.01, -0.005] }",
            "forcing.coriolis.relative_to_current=false",
            "forcing.stress_weight=\"none\"",
            "solver.ice_state=\"constant\"",
        ],
    ]
    .concat();
    let a = scene(DRIFT, &plain);
    let text = DRIFT.replace("velocity = [0.0, -5.98]", "field = [8.0, -6.5]");
    assert_ne!(text, DRIFT);
    let b = scene(&text, &fields);
    assert_eq!(a.forcing, b.forcing);
    assert_eq!(a.solver, b.solver);
    assert!(b.files.forcing.is_empty());
    let (mut ma, mut mb) = (model(&a), model(&b));
    assert!(mb.node_data().is_empty());
    advance(&mut ma, 3000.0);
    advance(&mut mb, 3000.0);
    assert_eq!(point_bits(&ma), point_bits(&mb));
    // a uniform current relative to itself is a uniform tilt f k x u_o, no per-node data
    let c = scene(
        DRIFT,
        &[&plain[..], &["forcing.coriolis.relative_to_current=true"]].concat(),
    );
    let t = c.forcing.tilt_accel;
    assert_eq!(t, [1.46e-4 * 0.005, 1.46e-4 * 0.01]);
    assert!(c.files.forcing.is_empty());
}

/// The new keys' errors: one line naming the file, the key, the value and what is allowed.
#[test]
fn bad_field_forcing_keys_are_named() {
    let err = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match load_scene_text(
            include_str!("../mpm/mehlmann-box.toml"),
            Path::new("box.toml"),
            &sets,
        ) {
            Ok(_) => panic!("{sets:?} accepted"),
            Err(e) => e.to_string(),
        }
    };
    for (sets, want) in [
        (
            vec!["forcing.wind.velocity=[1.0, 2.0]"],
            vec![
                "forcing.wind.field",
                "not together with forcing.wind.velocity",
            ],
        ),
        (
            vec!["forcing.wind.reverse_at=3600.0"],
            vec!["forcing.wind.field", "reverse_at"],
        ),
        (
            vec!["forcing.wind.field={ type = \"hurricane\" }"],
            vec!["forcing.wind.field.type", "hurricane", "mehlmann2021-wind"],
        ),
        (
            vec!["forcing.water.current={ type = \"vortex\", centre = [0.0, 0.0] }"],
            vec!["forcing.water.current.angle_deg", "required"],
        ),
        (
            vec!["forcing.water.current=\"gyre\""],
            vec!["forcing.water.current", "gyre", "[vx, vy]"],
        ),
        (
            vec!["solver.ice_state=\"advect\""],
            vec!["solver.ice_state", "advect", "evolve"],
        ),
        (
            vec!["forcing.stress_weight=\"area\""],
            vec!["forcing.stress_weight", "area", "concentration"],
        ),
    ] {
        let e = err(&sets);
        assert!(!e.contains('\n'), "{e}");
        assert!(e.contains("box.toml"), "{e}");
        for w in want {
            assert!(e.contains(w), "{sets:?}: {e}");
        }
    }
}
