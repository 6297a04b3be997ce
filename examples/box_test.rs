//! The Mehlmann et al. (2021) box test (issue 22): runs `mpm/mehlmann-box.toml` (decohesive ice) and
//! `mpm/mehlmann-box-vp.toml` (Hibler's viscous-plastic ice) for 2 days at each cell size asked for,
//! reads every snapshot's gridded fields (`fields_t...s.csv`; day 2: `fields_t0000172800s.csv`)
//! with `seaice::lkf` and prints their measures: the top-10 % shear share, the connected
//! features of total deformation above 0.1/day and their lengths, mean and largest speed, mean
//! thickness and concentration. One JSON
//! line per snapshot on stdout; the table as `measures.csv` in the output directory, and each run's
//! files in `<out>/<scene>-<cell>m/`. The point cracks and leads of the decohesive runs are in
//! their `leads.csv`.
//!
//! `cargo run --release --example box_test -- [--cells 8000,4000] [--scenes mehlmann-box,mehlmann-box-vp]
//! [--end SECONDS] [--set KEY=VALUE ...] [--out out/box-test]`
//! (cells in m; `--end` shortens the runs, e.g. for a smoke test; `--set` overrides a key of every
//! scene, as `seaice run --set`; e.g. `--set 'output.times=[0.0, 10800.0, ...]'`). A run that stops
//! early (a point's update failing) is reported with its error and its snapshots are measured.
use anyhow::{Context, bail};
use seaice::lkf::{DEFORMATION_THRESHOLD, measures, read_fields_csv};
use seaice::mpm::run::{RunOptions, run};
use seaice::scene::load_scene;
use std::io::Write;
use std::path::{Path, PathBuf};

fn value<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    let i = args.iter().position(|a| a == flag)?;
    args.get(i + 1).map(String::as_str)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    const FLAGS: [&str; 5] = ["--cells", "--scenes", "--end", "--out", "--set"];
    let mut extra: Vec<String> = Vec::new();
    for (i, a) in args.iter().enumerate() {
        let flag = FLAGS.contains(&a.as_str());
        let is_value = i > 0 && FLAGS.contains(&args[i - 1].as_str());
        if !flag && !is_value {
            bail!(
                "unknown argument {a:?}; usage: box_test [--cells 8000,4000] [--scenes mehlmann-box,mehlmann-box-vp] [--end SECONDS] [--set KEY=VALUE ...] [--out DIR]"
            );
        }
        if is_value && args[i - 1] == "--set" {
            extra.push(a.clone());
        }
    }
    let cells: Vec<f64> = value(&args, "--cells")
        .unwrap_or("8000,4000")
        .split(',')
        .map(|c| {
            c.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0 && 512_000.0 / x == (512_000.0 / x).round())
                .with_context(|| format!("--cells {c:?}: a cell size (m) that divides 512 km"))
        })
        .collect::<anyhow::Result<_>>()?;
    let scenes: Vec<&str> = value(&args, "--scenes")
        .unwrap_or("mehlmann-box,mehlmann-box-vp")
        .split(',')
        .collect();
    let end: Option<f64> = match value(&args, "--end") {
        None => None,
        Some(e) => Some(
            e.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .with_context(|| format!("--end {e:?}: a time > 0 (s)"))?,
        ),
    };
    let out = PathBuf::from(value(&args, "--out").unwrap_or("out/box-test"));
    std::fs::create_dir_all(&out).with_context(|| format!("{}", out.display()))?;
    let table = out.join("measures.csv");
    let mut csv = std::fs::File::create(&table).with_context(|| format!("{}", table.display()))?;
    writeln!(
        csv,
        "scene,cell_m,points,time_s,ice_cells,top10_shear_share,features,mean_feature_length_m,max_feature_length_m,total_feature_length_m,deforming_share,mean_speed_m_s,max_speed_m_s,mean_thickness_m,mean_concentration,mean_volume_per_area_m,status"
    )?;
    for name in &scenes {
        let path = Path::new("mpm").join(format!("{name}.toml"));
        for &cell in &cells {
            let mut sets = vec![format!("grid.cell={cell:?}")];
            sets.extend(extra.iter().cloned());
            if let Some(e) = end {
                sets.push(format!("time.end={e:?}"));
                sets.push(format!("output.times=[0.0, {e:?}]"));
            }
            let scene = load_scene(&path, &sets)?;
            let dir = out.join(format!("{name}-{cell}m"));
            let opts = RunOptions {
                out_dir: dir.clone(),
                progress: true,
                write: true,
                threads: None,
            };
            // a run that stops (a point's constitutive update failing) keeps its snapshots:
            // they are measured, and the row says where it stopped
            let (points, status) = match run(&scene, &opts) {
                Ok((_, summary)) => (
                    summary.particles,
                    format!("completed {} steps", summary.steps),
                ),
                Err(e) => {
                    eprintln!("{name}, {cell} m: {e}");
                    (scene.particles.len(), format!("stopped: {e}"))
                }
            };
            // every snapshot's fields, in time order (zero-padded times)
            let mut snaps: Vec<String> = std::fs::read_dir(&dir)?
                .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
                .filter(|n| n.starts_with("fields_t") && n.ends_with("s.csv"))
                .collect();
            snaps.sort();
            if snaps.is_empty() {
                bail!("{}: no fields_t...s.csv", dir.display());
            }
            for snap in &snaps {
                let t: f64 = snap["fields_t".len()..snap.len() - "s.csv".len()]
                    .parse()
                    .with_context(|| format!("{snap}: the time in the name"))?;
                let g = read_fields_csv(&dir.join(snap))?;
                let m = measures(&g, DEFORMATION_THRESHOLD);
                println!(
                    "{{\"scene\": {name:?}, \"cell_m\": {cell}, \"points\": {points}, \"time_s\": {t}, \"status\": {status:?}, \"measures\": {}}}",
                    serde_json::to_string(&m)?
                );
                writeln!(
                    csv,
                    "{name},{cell},{points},{t},{},{},{},{},{},{},{},{},{},{},{},{},{:?}",
                    m.ice_cells,
                    m.top10_shear_share.map_or("".into(), |x| x.to_string()),
                    m.features,
                    m.mean_feature_length,
                    m.max_feature_length,
                    m.total_feature_length,
                    m.deforming_share,
                    m.mean_speed,
                    m.max_speed,
                    m.mean_thickness,
                    m.mean_concentration,
                    m.mean_volume_per_area,
                    status
                )?;
            }
        }
    }
    eprintln!("measures: {}", table.display());
    Ok(())
}
