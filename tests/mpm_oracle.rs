//! Every fast path of the MPM step against the plain reference step (`seaice::mpm::reference`),
//! bit for bit: each vector level the CPU has, 1 and 2 threads, every shape function (linear, GIMP
//! at 4 and 9 points per cell, quadratic B-spline) and update scheme (USL, USF, MUSL), on random
//! point clouds with points on cell edges, band edges (every second node row) and the grid's
//! edges and corners, with each kind of wall and forcing, cracked and intact points, several
//! materials, and points that leave the grid (removed, or an error named alike by both); and the
//! box test's additions: wind and current fields per node (Coriolis relative to the current), the
//! concentration-weighted stress area and the evolving thickness and concentration.

use seaice::field::{VectorField, Vortex, VortexProfile};
use seaice::material::Material;
use seaice::mpm::forcing_fields::{FieldForcing, VelocitySource, WindFile};
use seaice::mpm::{
    Boundary, ExitPolicy, Forcing, Grid, IceStateMode, Mpm, NewPoint, Particles, ShapeKind, Sides,
    Simd, SolverConfig, StressWeight, UpdateOrder, WaterDrag, simd_level,
};
use seaice::tensor::Sym2;

/// Uniform numbers in [0, 1) (xorshift64, reproducible).
fn uniform(mut r: u64) -> impl FnMut() -> f64 {
    move || {
        r ^= r << 13;
        r ^= r >> 7;
        r ^= r << 17;
        (r >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A case: the cloud's seed, the sides, the forcing, the materials and what they take.
struct Case {
    seed: u64,
    sides: Sides,
    forcing: Forcing,
    materials: &'static [&'static str],
    /// Stress scale (Pa): table 2's strengths are tens of kPa.
    stress: f64,
    exit: ExitPolicy,
}

fn sides(l: Boundary, r: Boundary, b: Boundary, t: Boundary) -> Sides {
    Sides {
        left: l,
        right: r,
        bottom: b,
        top: t,
    }
}

fn cases() -> Vec<Case> {
    use Boundary::*;
    let drag = Forcing {
        wind_stress: [0.3, -0.5],
        water: Some(WaterDrag::Linear { k: 5.5 }),
        current: [0.01, -0.02],
        coriolis: 1.46e-4,
        tilt_accel: [1e-3, 2e-4],
    };
    let quadratic = Forcing {
        water: Some(WaterDrag::Quadratic {
            k: 5.5,
            turning: 0.3,
        }),
        ..drag
    };
    vec![
        Case {
            seed: 0x9e37_79b9_7f4a_7c15,
            sides: sides(Slip, Slip, Slip, Slip),
            forcing: drag,
            materials: &["elastic"],
            stress: 5e3,
            exit: ExitPolicy::Error,
        },
        Case {
            seed: 0x2545_f491_4f6c_dd1d,
            sides: sides(NoSlip, Open, Contact, Slip),
            forcing: quadratic,
            materials: &["table2"],
            stress: 2.5e4,
            exit: ExitPolicy::Remove,
        },
        Case {
            seed: 0x1234_5678_9abc_def1,
            sides: sides(Contact, Contact, NoSlip, Open),
            forcing: drag,
            materials: &["table2", "elastic", "hibler"],
            stress: 2e4,
            exit: ExitPolicy::Remove,
        },
    ]
}

const NX: usize = 12;
const NY: usize = 10;

/// The grid of every case: 12 x 10 cells of 0.5 m from (-1, 2) (13 node rows with the ghosts: bands
/// of 2 rows).
fn grid(s: Sides) -> Grid {
    Grid {
        x0: -1.0,
        y0: 2.0,
        dx: 0.5,
        nx: NX,
        ny: NY,
        sides: s,
    }
}

/// 300 points: a third anywhere, a third on node lines (cell, band and grid edges) in one or both
/// coordinates, a third in runs of four in one cell (the lanes' shared stencils); velocities of
/// order 0.3 m/s (some points thrown at 40 m/s), stresses up to `scale` (some unstressed).
fn cloud(c: &Case) -> Particles {
    let g = grid(c.sides);
    let mut u = uniform(c.seed);
    let mut p = Particles::default();
    let (w, h) = (NX as f64 * g.dx, NY as f64 * g.dx);
    for k in 0..300 {
        let on_line = |f: f64, n: usize| (f * n as f64).round() / n as f64;
        let (fx, fy) = match k % 3 {
            0 => (u(), u()),
            1 => {
                let (a, b) = (u(), u());
                match k % 4 {
                    0 => (on_line(a, NX), b),
                    1 => (a, on_line(b, NY)),
                    _ => (on_line(a, NX), on_line(b, NY)),
                }
            }
            _ => {
                let cell = k / 12;
                let (ci, cj) = (cell % NX, (cell / NX) % NY);
                (
                    (ci as f64 + 0.05 + 0.9 * u()) / NX as f64,
                    (cj as f64 + 0.05 + 0.9 * u()) / NY as f64,
                )
            }
        };
        let mat = (k % c.materials.len()) as u16;
        p.push(NewPoint {
            x: g.x0 + fx * w,
            y: g.y0 + fy * h,
            area: 0.02 + 0.05 * u(),
            thick: 0.5 + u(),
            compactness: 0.6 + 0.4 * u(),
            density: 900.0,
            mat,
        });
        let fast = if k % 37 == 5 { 40.0 } else { 0.3 };
        p.vx[k] = fast * (u() - 0.5);
        p.vy[k] = fast * (u() - 0.5);
        if k % 5 != 3 {
            let a = c.stress;
            p.stress[k] = Sym2::new(a * (u() - 0.5), a * (u() - 0.5), a * (u() - 0.5));
        }
    }
    p
}

/// GIMP's half-widths in a test model.
#[derive(Copy, Clone, Debug, PartialEq)]
enum Widths {
    /// A quarter cell for every point (4 points per cell: the exact reciprocals of `GimpExact`).
    Quarter,
    /// 0.3 and 0.2 cells for every point (one width per axis, divided by: `GimpUniform`).
    Uniform,
    /// Widths that differ per point and per axis, in `(0.1, 0.5]` cells (`Gimp`).
    PerPoint,
}

/// The model of case `c` with GIMP half-widths `widths`.
fn model(c: &Case, shape: ShapeKind, widths: Widths, order: UpdateOrder, threads: usize) -> Mpm {
    model_with(c, shape, widths, order, threads, |cfg| cfg)
}

/// [`model`] with the solver settings changed by `more`.
fn model_with(
    c: &Case,
    shape: ShapeKind,
    widths: Widths,
    order: UpdateOrder,
    threads: usize,
    more: impl Fn(SolverConfig) -> SolverConfig,
) -> Mpm {
    let mats: Vec<Material> = c
        .materials
        .iter()
        .map(|m| Material::preset(m).unwrap())
        .collect();
    let rho = vec![900.0; mats.len()];
    let cfg = SolverConfig {
        shape,
        order,
        flip: 0.97,
        mass_guard: 0.3,
        threads,
        on_exit: c.exit,
        ..Default::default()
    };
    let (g, mut p) = (grid(c.sides), cloud(c));
    for k in 0..p.len() {
        let f = |a: usize| 0.1 + 0.4 * ((a * k) % 17) as f64 / 16.0;
        (p.half_width_x[k], p.half_width_y[k]) = match widths {
            Widths::Quarter => (0.25 * g.dx, 0.25 * g.dx),
            Widths::Uniform => (0.3 * g.dx, 0.2 * g.dx),
            Widths::PerPoint => (f(5) * g.dx, f(11) * g.dx),
        };
    }
    Mpm::new(g, p, mats, &rho, c.forcing, more(cfg)).unwrap()
}

/// The points' streams as bits, the cracks (`Debug` prints each `f64` exactly).
fn bits(p: &Particles) -> (Vec<u64>, String) {
    let mut v = Vec::new();
    for k in 0..p.len() {
        let s = p.stress[k];
        v.extend(
            [
                p.x[k], p.y[k], p.vx[k], p.vy[k], p.area[k], s.xx, s.yy, s.xy, p.thick[k],
                p.conc[k],
            ]
            .map(f64::to_bits),
        );
        v.push(p.id[k] as u64);
        v.push(p.n_cracks[k] as u64);
    }
    let cracks = (0..p.len())
        .filter(|&k| p.n_cracks[k] > 0)
        .map(|k| format!("{:?}", p.cracks[k]))
        .collect();
    (v, cracks)
}

fn node_bits(m: &Mpm) -> Vec<u64> {
    m.nodes()
        .iter()
        .flat_map(|n| [n.m, n.a, n.px, n.py, n.fx, n.fy].map(f64::to_bits))
        .collect()
}

/// `steps` steps of `m` against the reference, each from the model's state; returns how many
/// steps ran and whether some point cracked or left.
fn against_reference(m: &mut Mpm, steps: usize, what: &str) -> (usize, bool) {
    against_reference_with(m, steps, what, None)
}

/// As [`against_reference`], the nodes' forcing filled from `ff` at each step's midpoint.
fn against_reference_with(
    m: &mut Mpm,
    steps: usize,
    what: &str,
    ff: Option<&FieldForcing>,
) -> (usize, bool) {
    let mut events = false;
    for k in 0..steps {
        let dt = m.stable_dt().min(2e-3);
        if let Some(ff) = ff {
            let (g, t) = (*m.grid(), m.time + 0.5 * dt);
            ff.fill(&g, t, 1.0, m.node_data_mut()).unwrap();
        }
        let want = m.reference_step(dt);
        let got = m.step(dt);
        match (want, got) {
            (Ok((p, nodes)), Ok(())) => {
                assert_eq!(bits(&p), bits(m.particles()), "{what}, step {k}: points");
                let want: Vec<u64> = nodes
                    .iter()
                    .flat_map(|n| [n.m, n.a, n.px, n.py, n.fx, n.fy].map(f64::to_bits))
                    .collect();
                assert_eq!(want, node_bits(m), "{what}, step {k}: nodes");
                events |= p.n_cracks.iter().any(|&c| c > 0) || m.counters.removed > 0;
            }
            (Err(a), Err(b)) => {
                assert_eq!(a.to_string(), b.to_string(), "{what}, step {k}: the fault");
                return (k, true);
            }
            (a, b) => panic!(
                "{what}, step {k}: reference {:?}, step {:?}",
                a.map(|_| ()),
                b
            ),
        }
    }
    (steps, events)
}

fn levels() -> Vec<Simd> {
    [Simd::Off, Simd::Avx2, Simd::Avx512]
        .into_iter()
        .filter(|&l| l <= simd_level())
        .collect()
}

#[test]
fn every_shape_scheme_level_and_thread_count_matches_the_reference_bitwise() {
    let shapes = [
        (ShapeKind::Linear, Widths::Quarter),
        (ShapeKind::Gimp, Widths::Quarter),
        (ShapeKind::Gimp, Widths::Uniform),
        (ShapeKind::Gimp, Widths::PerPoint),
        (ShapeKind::Bspline2, Widths::Quarter),
    ];
    let mut cracked_or_left = 0;
    for (ci, c) in cases().iter().enumerate() {
        for (shape, q) in shapes {
            for order in [UpdateOrder::Usl, UpdateOrder::Usf, UpdateOrder::Musl] {
                for threads in [1, 2] {
                    for &level in &levels() {
                        let mut m = model(c, shape, q, order, threads);
                        m.set_simd(level);
                        let what = format!(
                            "case {ci}, {shape:?} (widths {q:?}), {order:?}, {threads} threads, {level:?}"
                        );
                        let (_, ev) = against_reference(&mut m, 4, &what);
                        cracked_or_left += usize::from(ev);
                    }
                }
            }
        }
    }
    assert!(
        cracked_or_left > 50,
        "{cracked_or_left} runs cracked or lost points"
    );
}

#[test]
fn a_fault_is_named_alike_at_every_level() {
    // a non-finite velocity, stress and thickness, each in a lane of its own, and a time step so
    // long that points leave the closed box
    let c = &cases()[0];
    for level in levels() {
        for (what, k) in [
            ("velocity", 21usize),
            ("stress", 30),
            ("thick", 45),
            ("left", 0),
        ] {
            let mut m = model(c, ShapeKind::Linear, Widths::Quarter, UpdateOrder::Usl, 1);
            m.set_simd(level);
            let p = m.particles_mut();
            let dt = match what {
                "velocity" => {
                    p.vy[k] = f64::NAN;
                    1e-3
                }
                "stress" => {
                    p.stress[k] = Sym2::new(f64::INFINITY, 0.0, 0.0);
                    1e-3
                }
                "thick" => {
                    p.thick[k] = f64::NAN;
                    1e-3
                }
                _ => 50.0,
            };
            let (a, b) = (m.reference_step(dt).map(|_| ()), m.step(dt));
            let e = format!("{:?}", a.as_ref().err().map(|e| e.to_string()));
            assert_eq!(
                e,
                format!("{:?}", b.as_ref().err().map(|e| e.to_string())),
                "{what}, {level:?}"
            );
            let want = if what == "left" {
                "left the grid"
            } else {
                what
            };
            let want = if what == "thick" { "stress" } else { want };
            assert!(e.contains(want), "{what}, {level:?}: {e}");
        }
    }
}

#[test]
fn the_benchmark_block_matches_the_reference_over_pieces_and_threads() {
    // 51,200 points: bands of 2,560 points, more than one piece each (2,048)
    let text = include_str!("../mpm/bench-block.toml");
    let path = std::path::Path::new("mpm/bench-block.toml");
    for (threads, shape) in [(1, "linear"), (2, "linear"), (2, "gimp"), (2, "bspline2")] {
        let sets = [
            "grid.cell=5e-3".to_string(),
            format!("solver.threads={threads}"),
            format!("solver.shape=\"{shape}\""),
        ];
        let s = seaice::scene::load_scene_text(text, path, &sets).unwrap();
        let mut m = seaice::mpm::run::build(&s, None).unwrap();
        assert_eq!(m.particles().len(), 51_200);
        against_reference(&mut m, 3, &format!("block, {shape}, {threads} threads"));
    }
}

/// The box test's additions against the reference: a moving vortex wind and a gyre current per
/// node with Coriolis relative to the current, the stress area weighted by the concentration, and
/// `ice_state = "evolve"` (Hibler's law at the viscous-plastic points, the leads law at the
/// others), over every shape, scheme, thread count and level.
#[test]
fn field_forcing_and_evolving_ice_match_the_reference_bitwise() {
    let c = &cases()[2];
    let g = grid(c.sides);
    let centre = [
        g.x0 + 0.4 * NX as f64 * g.dx,
        g.y0 + 0.55 * NY as f64 * g.dx,
    ];
    let ff = FieldForcing {
        wind: Some(WindFile {
            field: VelocitySource::Field(VectorField::Vortex(Vortex {
                centre,
                centre_velocity: [30.0, 20.0],
                profile: VortexProfile::PeakedExp {
                    max_speed: 18.0,
                    radius: 1.5,
                },
                angle: 108f64.to_radians(),
            })),
            c_a: 1.2e-3,
            rho_a: 1.3,
            alpha: 0.1,
        }),
        current: Some(VelocitySource::Field(VectorField::Vortex(Vortex {
            centre,
            centre_velocity: [0.0; 2],
            profile: VortexProfile::SolidBody { rate: 0.1 },
            angle: -std::f64::consts::FRAC_PI_2,
        }))),
        relative_to_current: true,
    };
    let evolve = |cfg: SolverConfig| SolverConfig {
        ice_state: IceStateMode::Evolve,
        stress_weight: StressWeight::Concentration,
        ..cfg
    };
    let shapes = [
        (ShapeKind::Linear, Widths::Quarter),
        (ShapeKind::Gimp, Widths::PerPoint),
        (ShapeKind::Bspline2, Widths::Quarter),
    ];
    let mut changed = 0;
    for (shape, q) in shapes {
        for order in [UpdateOrder::Usl, UpdateOrder::Usf, UpdateOrder::Musl] {
            for threads in [1, 2] {
                for &level in &levels() {
                    let mut m = model_with(c, shape, q, order, threads, evolve);
                    m.set_simd(level);
                    let before = m.particles().clone();
                    let what =
                        format!("fields, {shape:?}, {order:?}, {threads} threads, {level:?}");
                    against_reference_with(&mut m, 4, &what, Some(&ff));
                    let p = m.particles();
                    // h and A moved with the points (by id: the points are sorted)
                    let moved = (0..p.len()).any(|k| {
                        let i = p.id[k] as usize;
                        p.thick[k] != before.thick[i] || p.conc[k] != before.conc[i]
                    });
                    changed += usize::from(moved);
                    assert!(!m.node_data().wind_stress().is_empty(), "{what}");
                }
            }
        }
    }
    assert!(changed > 0, "h and A never changed");
}
