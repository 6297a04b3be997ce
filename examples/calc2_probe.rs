//! Probe of a calc-2 run: per-step largest point speed, the worst `F` over the points' cracks and
//! the smallest crack dissipation; prints the steps where the speed jumps above a threshold, with
//! the state of the fastest point.
//!
//! `cargo run --release --example calc2_probe -- SCENE [KEY=VALUE ...]`
use seaice::material::{Material, failure};
use seaice::mpm::run::build;
use seaice::scene::load_scene;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = load_scene(Path::new(&args[1]), &args[2..]).expect("scene");
    let mut m = build(&scene, Some(1)).expect("build");
    let (mut fmax, mut dmin) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut reported = 0;
    while m.time < scene.end - 1e-9 {
        let dt = m.stable_dt().min(scene.end - m.time);
        let pre = m.particles().clone();
        if let Err(e) = m.step(dt) {
            println!("error: {e}");
            break;
        }
        let p = m.particles();
        let mut vmax = (0.0, 0usize);
        for k in 0..p.len() {
            let v = p.vx[k].hypot(p.vy[k]);
            if v > vmax.0 {
                vmax = (v, k);
            }
            if let Material::Decohesive { params, .. } = &m.materials()[p.mat[k] as usize] {
                for c in &p.cracks[k][..p.n_cracks[k] as usize] {
                    fmax = fmax.max(failure::f_n(
                        params,
                        p.stress[k],
                        c.angle,
                        c.softening(params),
                    ));
                    dmin = dmin.min(c.dissipation);
                }
            }
        }
        if vmax.0 > 0.05 && reported < 6 {
            reported += 1;
            let k = vmax.1;
            let j = (0..pre.len()).find(|&j| pre.id[j] == p.id[k]).unwrap();
            println!(
                "step {} t {:.0}: |v| {:.3} at id {} ({:.0},{:.0}) area/A0 {:.3} ncr {} cracks {:?} stress {:?}\n   before: v ({:.4},{:.4}) ncr {} cracks {:?} stress {:?}",
                m.counters.steps,
                m.time,
                vmax.0,
                p.id[k],
                p.x[k],
                p.y[k],
                p.area[k] / (p.len[k] * p.len[k]),
                p.n_cracks[k],
                &p.cracks[k][..p.n_cracks[k] as usize],
                p.stress[k],
                pre.vx[j],
                pre.vy[j],
                pre.n_cracks[j],
                &pre.cracks[j][..pre.n_cracks[j] as usize],
                pre.stress[j]
            );
        }
    }
    let p = m.particles();
    let neg = (0..p.len())
        .filter(|&k| {
            p.cracks[k][..p.n_cracks[k] as usize]
                .iter()
                .any(|c| c.dissipation < 0.0)
        })
        .count();
    let free = 0.0012 * 1.2 * 5.98 * 5.98 / (0.00536 * 1026.0);
    let vmean = (0..p.len()).map(|k| p.vx[k].hypot(p.vy[k])).sum::<f64>() / p.len() as f64;
    println!(
        "steps {} max F over cracks {:.3e} min crack dissipation {:.3e} Pa; points with a crack of negative dissipation at the end: {} of {}; mean |v| {:.4} m/s (free drift {:.4})",
        m.counters.steps,
        fmax,
        dmin,
        neg,
        p.len(),
        vmean,
        free
    );
}
