//! The solver's bilinear fast path of USL G2P (one material) against its general path, bit for bit:
//! the same model with its material given twice (points alternating between the two copies) takes
//! the general G2P, and must end in exactly the same state.
use seaice::mpm::Mpm;
use seaice::mpm::run::build;
use seaice::scene::load_scene_text;
use std::path::Path;

fn assert_same(a: &Mpm, b: &Mpm, what: &str) {
    let (p, q) = (a.particles(), b.particles());
    assert_eq!(p.len(), q.len(), "{what}: point count");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (name, u, v) in [
        ("x", &p.x, &q.x),
        ("y", &p.y, &q.y),
        ("vx", &p.vx, &q.vx),
        ("vy", &p.vy, &q.vy),
        ("area", &p.area, &q.area),
    ] {
        assert_eq!(bits(u), bits(v), "{what}: {name}");
    }
    for k in 0..p.len() {
        let (s, t) = (p.stress[k], q.stress[k]);
        assert_eq!(
            [s.xx.to_bits(), s.yy.to_bits(), s.xy.to_bits()],
            [t.xx.to_bits(), t.yy.to_bits(), t.xy.to_bits()],
            "{what}: stress of point {k}"
        );
        assert_eq!(p.n_cracks[k], q.n_cracks[k], "{what}: cracks of point {k}");
        assert_eq!(p.cracks[k], q.cracks[k], "{what}: crack state of point {k}");
    }
}

fn check(file: &str, sets: &[&str], steps: usize) -> usize {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = load_scene_text(&text, &path, &sets).unwrap();
    assert_eq!(scene.materials.len(), 1, "{file}: one material");
    let mut fast = build(&scene, Some(1)).unwrap();
    let mut p = scene.particles.clone();
    for k in 0..p.len() {
        p.mat[k] = (k % 2) as u16;
    }
    let m = scene.materials[0];
    let rho = scene.densities[0];
    let mut general = Mpm::new(
        scene.grid,
        p,
        vec![m, m],
        &[rho, rho],
        scene.forcing,
        *fast.cfg(),
    )
    .unwrap();
    for _ in 0..steps {
        let dt = fast.stable_dt();
        assert_eq!(dt.to_bits(), general.stable_dt().to_bits(), "{file}: dt");
        fast.step(dt).unwrap();
        general.step(dt).unwrap();
    }
    assert_same(&fast, &general, file);
    fast.particles().n_cracks.iter().map(|&c| c as usize).sum()
}

#[test]
fn bilinear_usl_g2p_fast_path_matches_the_general_path_bitwise() {
    // elastic block of the benchmark (8,192 points), then intact decohesive ice
    check("mpm/bench-block.toml", &["grid.cell=0.0125"], 40);
    check(
        "mpm/bench-block.toml",
        &[
            "grid.cell=0.0125",
            "ice.0.material={ model = \"decohesive\", youngs_modulus = 1.0e4, poisson_ratio = 0.3, tau_nf = 1.0e3, tau_sf = 6.0e2, u0 = 1.0, s_m = 4.0, fc = 5.0e3 }",
        ],
        40,
    );
    // cracked points (pre-existing leads, seed Table 2): the slow path of the fast loop
    let cracks = check("mpm/leads-parallel.toml", &[], 100);
    assert!(cracks > 0, "the leads scene kept no cracks");
}
