//! A plane elastic wave travels at the plane-stress P-wave speed sqrt(E/((1-nu^2) rho)).
mod common;
use common::*;

/// A strip between two slip walls (uniaxial strain, plane stress) with a velocity jump at
/// x = 20 km: the right-going compression front moves at c = sqrt(E/((1-nu^2) rho)) and its
/// plateau is sigma_xx = -rho c dv / 2 (linear acoustics).
#[test]
fn wave_front_travels_at_the_plate_speed() {
    let text = r#"
[grid]
cell = 250.0
x0 = -5000.0
width = 105000.0
height = 1000.0
[grid.boundary]
bottom = "slip"
top = "slip"
[time]
end = 1.0
cfl = 0.3
[solver]
flip = 0.95
[[ice]]
x0 = 0.0
x1 = 20000.0
y0 = 0.0
y1 = 1000.0
material = "elastic"
thickness = 2.0
density = 917.0
velocity = [0.01, 0.0]
[[ice]]
x0 = 20000.0
x1 = 100000.0
y0 = 0.0
y1 = 1000.0
material = "elastic"
thickness = 2.0
density = 917.0
[output]
times = []
"#;
    let s = scene(text, &[]);
    let el = *s.materials[0].elastic();
    let c = el.wave_speed(917.0);
    assert!((c - (1.0e6 / ((1.0 - 0.36f64 * 0.36) * 917.0)).sqrt()).abs() < 0.01);
    let plateau = -917.0 * c * 0.01 / 2.0;
    let mut m = model(&s);
    // front position: the right-most point whose sigma_xx is below half the plateau
    let front = |m: &seaice::mpm::Mpm| {
        let p = m.particles();
        (0..p.len())
            .filter(|&k| p.stress[k].xx < 0.5 * plateau)
            .map(|k| p.x[k])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (t1, t2) = (300.0, 1200.0);
    advance(&mut m, t1);
    let x1 = front(&m);
    advance(&mut m, t2);
    let x2 = front(&m);
    let measured = (x2 - x1) / (t2 - t1);
    assert!(
        (measured - c).abs() < 0.02 * c,
        "front speed {measured:.3} m/s vs c = {c:.3} m/s"
    );
    // plateau between the fronts (behind the right-going one, ahead of the left-going one)
    let p = m.particles();
    let mid: Vec<f64> = (0..p.len())
        .filter(|&k| (p.x[k] - (20000.0 + 0.5 * c * t2)).abs() < 2000.0)
        .map(|k| p.stress[k].xx)
        .collect();
    let mean = mid.iter().sum::<f64>() / mid.len() as f64;
    assert!(
        (mean - plateau).abs() < 0.03 * plateau.abs(),
        "plateau {mean:.2} Pa vs {plateau:.2} Pa"
    );
    eprintln!(
        "front speed {measured:.3} m/s, c = {c:.3} m/s; plateau {mean:.2} Pa vs {plateau:.2} Pa"
    );
}
