#![allow(dead_code)]
use seaice::mpm::Mpm;
use seaice::mpm::run::build;
use seaice::scene::{Scene, load_scene_text};
use std::path::Path;

pub fn scene(text: &str, sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene_text(text, Path::new("test.toml"), &sets).unwrap_or_else(|e| panic!("{e}"))
}

pub fn model(s: &Scene) -> Mpm {
    build(s, None).unwrap()
}

/// Steps to `t_end` with the CFL step (the last step shortened).
pub fn advance(m: &mut Mpm, t_end: f64) {
    while m.time < t_end {
        let dt = m.stable_dt().min(t_end - m.time);
        m.step(dt).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// A block in open water with wind and linear drag, no shores.
pub const DRIFT: &str = r#"
name = "drift"
[grid]
cell = 1000.0
x0 = -5000.0
y0 = -40000.0
width = 30000.0
height = 60000.0
[time]
end = 1.0
[forcing.wind]
velocity = [0.0, -5.98]
[forcing.water]
drag_coefficient = 0.00536
[[ice]]
x0 = 0.0
x1 = 10000.0
y0 = 0.0
y1 = 10000.0
material = "elastic"
thickness = 2.0
density = 917.0
[output]
times = []
"#;
