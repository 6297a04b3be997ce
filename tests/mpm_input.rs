//! Bad scene input gives errors that name the file, the key, the value and what is allowed.
use seaice::scene::{DEFAULT_SCENE, load_scene_text};
use std::path::Path;

fn err(sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match load_scene_text(DEFAULT_SCENE, Path::new("bad.toml"), &sets) {
        Ok(_) => panic!("{sets:?} accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_key() {
    let e = err(&["grid.cel=100"]);
    assert!(e.contains("bad.toml") && e.contains("cel"), "{e}");
    let text = DEFAULT_SCENE.replace("[time]", "[time]\nbegin = 3.0");
    let e = load_scene_text(&text, Path::new("bad.toml"), &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("begin") && e.contains("unknown"), "{e}");
    // `time.start` is a date
    let e = err(&["time.start=3.0"]);
    assert!(
        e.contains("time.start") && e.contains("expected a string"),
        "{e}"
    );
    let e = err(&["time.start=\"2021-02-30\""]);
    assert!(
        e.contains("time.start") && e.contains("is not a date"),
        "{e}"
    );
}

#[test]
fn negative_cell_size() {
    let e = err(&["grid.cell=-2500"]);
    assert!(
        e.contains("bad.toml")
            && e.contains("grid.cell")
            && e.contains("-2500")
            && e.contains("> 0"),
        "{e}"
    );
}

#[test]
fn ice_outside_the_grid() {
    let e = err(&["ice.0.x1=60000"]);
    assert!(
        e.contains("ice.0.x1") && e.contains("60000") && e.contains("inside the grid"),
        "{e}"
    );
}

#[test]
fn overlapping_regions() {
    let text = format!(
        "{DEFAULT_SCENE}\n[[ice]]\nx0 = 20000.0\nx1 = 30000.0\ny0 = 40000.0\ny1 = 60000.0\nmaterial = \"elastic\"\nthickness = 1.0\ndensity = 900.0\n"
    );
    let e = load_scene_text(&text, Path::new("bad.toml"), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.toml") && e.contains("regions 0") && e.contains("overlap"),
        "{e}"
    );
    // touching regions are fine
    let ok = text.replace("x0 = 20000.0", "x0 = 25000.0");
    assert!(load_scene_text(&ok, Path::new("ok.toml"), &[]).is_ok());
}

#[test]
fn other_bad_values_are_named() {
    for (set, key) in [
        ("solver.shape=\"cubic\"", "solver.shape"),
        ("grid.boundary.left=\"wall\"", "grid.boundary.left"),
        ("time.cfl=1.5", "time.cfl"),
        ("ice.0.points_per_cell=3", "ice.0.points_per_cell"),
        ("ice.0.material=\"granite\"", "ice.0.material"),
        ("ice.0.thickness=0", "ice.0.thickness"),
        ("output.times=[-1.0]", "output.times[0]"),
        ("solver.flip=2.0", "solver.flip"),
    ] {
        let e = err(&[set]);
        assert!(e.contains(key), "{set}: {e}");
    }
}
