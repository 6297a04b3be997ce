use seaice::material::Elastic;
use seaice::reference::{rel_l2, sigma_yy_1d, static_fe::StaticFe};
fn main() {
    let el = Elastic::seed();
    let ta = 0.0012 * 1.2 * 5.98 * 5.98;
    let by = -ta / 2.0;
    for &(nx, ny) in &[
        (10usize, 20usize),
        (20, 40),
        (40, 80),
        (80, 160),
        (160, 320),
    ] {
        let t = std::time::Instant::now();
        let fe = StaticFe::solve(25e3, 50e3, nx, ny, el, [0.0, by]).unwrap();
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
            "{nx}x{ny}: it {} rel_l2(fe,1d) {:.4} max|sxx| {:.2} max|sxy| {:.2} uy TL {:.3} TR {:.3} ux TR {:.3} ({:.2}s)",
            fe.iterations,
            rel_l2(&a, &b),
            sxx,
            sxy,
            ul[1],
            ur[1],
            ur[0],
            t.elapsed().as_secs_f64()
        );
    }
}
