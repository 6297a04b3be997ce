//! Thickness and concentration given as fields of space in a scene (issue 22): the points carry
//! the field's value at their centres, the masses follow, bad fields are named errors.

use seaice::scene::load_scene_text;
use std::path::Path;

const SCENE: &str = r#"
[grid]
cell = 64000.0
width = 512000.0
height = 512000.0
[grid.boundary]
left = "no-slip"
right = "no-slip"
bottom = "no-slip"
top = "no-slip"
[time]
end = 3600.0
[[ice]]
x0 = 0.0
x1 = 512000.0
y0 = 0.0
y1 = 512000.0
material = "hibler"
thickness = { preset = "mehlmann2021-thickness" }
compactness = { mean = 0.9, sines = [[0.05, 0.0, 1e-5, 0.0]] }
density = 900.0
"#;

#[test]
fn points_carry_the_fields_at_their_centres() {
    let s = load_scene_text(SCENE, Path::new("box.toml"), &[]).unwrap();
    let p = &s.particles;
    assert_eq!(p.len(), 8 * 8 * 4);
    for k in 0..p.len() {
        let (x, y) = (p.x[k], p.y[k]);
        let h = 0.3 + 0.005 * ((6e-5 * x).sin() + (3e-5 * y).sin());
        let a = 0.9 + 0.05 * (1e-5 * y).sin();
        assert!((p.thick[k] - h).abs() < 1e-15 && (p.conc[k] - a).abs() < 1e-15);
        // mass rho h area (the compactness enters the strength only, mpm/README.md)
        assert!((p.mass[k] - 900.0 * h * p.area[k]).abs() < 1e-9 * p.mass[k]);
    }
    // the same thickness written out as sines
    let t = load_scene_text(
        SCENE,
        Path::new("box.toml"),
        &["ice.0.thickness={ mean = 0.3, sines = [[0.005, 6e-5, 0.0, 0.0], [0.005, 0.0, 3e-5, 0.0]] }".into()],
    )
    .unwrap();
    assert_eq!(t.particles.thick, p.thick);
}

#[test]
fn bad_fields_are_named() {
    for (set, want) in [
        (
            "ice.0.thickness={ mean = 0.3, sines = [[0.4, 1e-5, 0.0, 0.0]] }",
            "ice.0.thickness",
        ),
        (
            "ice.0.thickness={ mean = 0.3, waves = 2 }",
            "ice.0.thickness.waves",
        ),
        (
            "ice.0.compactness={ mean = 0.98, sines = [[0.05, 1e-5, 0.0, 0.0]] }",
            "(0, 1]",
        ),
        (
            "ice.0.compactness={ preset = \"mehlmann2021-thickness\", mean = 1.0 }",
            "ice.0.compactness.preset",
        ),
        ("ice.0.thickness=\"thin\"", "invalid type"),
    ] {
        let e = load_scene_text(SCENE, Path::new("box.toml"), &[set.into()])
            .err()
            .unwrap_or_else(|| panic!("{set} accepted"))
            .to_string();
        assert!(
            e.starts_with("box.toml: ") && e.contains(want) && !e.contains('\n'),
            "{set}: {e}"
        );
    }
}
