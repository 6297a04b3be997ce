//! Mesh convergence of the static FE reference (validation/calc1.md): `cargo run --release --example fe_check`.
//! sigma_yy at the 800 calc-1 points, raw element stress and recovered stress, against the 1D
//! solution and against the finest mesh's recovered stress.
use seaice::material::Elastic;
use seaice::reference::{rel_l2, sigma_yy_1d, static_fe::StaticFe};
fn main() {
    let el = Elastic::seed();
    let ta = 0.0012 * 1.2 * 5.98 * 5.98;
    let by = -ta / 2.0;
    let pts: Vec<(f64, f64)> = (0..40)
        .flat_map(|j| (0..20).map(move |i| ((i as f64 + 0.5) * 1250.0, (j as f64 + 0.5) * 1250.0)))
        .collect();
    let finest = StaticFe::solve(25e3, 50e3, 320, 640, el, [0.0, by]).unwrap();
    let fine: Vec<f64> = pts
        .iter()
        .map(|&(x, y)| finest.stress_recovered(x, y).yy)
        .collect();
    for &(nx, ny) in &[
        (10usize, 20usize),
        (20, 40),
        (40, 80),
        (80, 160),
        (160, 320),
    ] {
        let t = std::time::Instant::now();
        let fe = StaticFe::solve(25e3, 50e3, nx, ny, el, [0.0, by]).unwrap();
        let rec: Vec<f64> = pts
            .iter()
            .map(|&(x, y)| fe.stress_recovered(x, y).yy)
            .collect();
        let raw: Vec<f64> = pts.iter().map(|&(x, y)| fe.stress_at(x, y).yy).collect();
        // MPM points of calc 1
        let (mut a, mut b) = (vec![], vec![]);
        let (mut sxx, mut sxy) = (0.0f64, 0.0f64);
        for j in 0..40 {
            for i in 0..20 {
                let x = (i as f64 + 0.5) * 1250.0;
                let y = (j as f64 + 0.5) * 1250.0;
                let s = fe.stress_at(x, y);
                a.push(s.yy);
                b.push(sigma_yy_1d(y, 50e3, by));
                sxx = sxx.max(s.xx.abs());
                sxy = sxy.max(s.xy.abs());
            }
        }
        let ul = fe.displacement_at(0.0, 50e3);
        let ur = fe.displacement_at(25e3, 50e3);
        println!(
            "{nx}x{ny}: it {} rel_l2(fe,1d) raw {:.4} recovered {:.4}; vs 320x640 raw {:.2e} recovered {:.2e}; max|sxx| {:.2} max|sxy| {:.2} uy TL {:.3} TR {:.3} ux TR {:.3} ({:.2}s)",
            fe.iterations,
            rel_l2(&a, &b),
            rel_l2(&rec, &b),
            rel_l2(&raw, &fine),
            rel_l2(&rec, &fine),
            sxx,
            sxy,
            ul[1],
            ur[1],
            ur[0],
            t.elapsed().as_secs_f64()
        );
    }
}
