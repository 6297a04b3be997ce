//! The static FE reference near the four corners of calc 1 (validation/calc1.md, "Corner regions"):
//! the recovered sigma_yy at points approaching each corner on meshes of 500 to 62.5 m, and
//! sigma_xx, sigma_xy on the finest. `cargo run --release --example fe_corners`
use seaice::material::Elastic;
use seaice::reference::static_fe::StaticFe;
fn main() {
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    let m: Vec<StaticFe> = [(50, 100), (100, 200), (200, 400), (400, 800)]
        .iter()
        .map(|&(nx, ny)| StaticFe::solve(25e3, 50e3, nx, ny, Elastic::seed(), [0.0, by]).unwrap())
        .collect();
    // points at distance d from each corner along the diagonal into the ice; element centres of
    // the 400x800 mesh (62.5 m) are at 31.25 + k 62.5
    for (name, cx, cy, sx, sy) in [
        ("bottom-left (0,0)", 0.0, 0.0, 1.0, 1.0),
        ("bottom-right (25,0)", 25e3, 0.0, -1.0, 1.0),
        ("top-left (0,50)", 0.0, 50e3, 1.0, -1.0),
        ("top-right (25,50)", 25e3, 50e3, -1.0, -1.0),
    ] {
        println!("{name}: d (m), syy on meshes 50x100 .. 400x800, sxx, sxy on the finest");
        for k in [0usize, 1, 3, 7, 15, 31, 79] {
            let d = 31.25 + 62.5 * k as f64;
            let (x, y) = (cx + sx * d, cy + sy * d);
            let s: Vec<f64> = m.iter().map(|f| f.stress_recovered(x, y).yy).collect();
            let f = m[3].stress_recovered(x, y);
            println!(
                "  {d:7.1} {:9.3} {:9.3} {:9.3} {:9.3}   {:8.3} {:8.3}",
                s[0], s[1], s[2], s[3], f.xx, f.xy
            );
        }
    }
}
