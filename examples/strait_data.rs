//! Writes the data files of `mpm/strait.toml`: the land mask of an idealised strait
//! (`mpm/data/strait-mask.nc`) and its wind (`mpm/data/strait-wind.nc`), netCDF-3 with CF
//! metadata. `cargo run --release --example strait_data` rewrites them (the scene ships them).
//!
//! The channel runs along y, centred on x = 40 km, on 2 km cells over 80 km x 160 km: a northern
//! basin 60 km wide (y >= 100 km) narrows through a funnel to a strait 16 km wide
//! (30 km <= y < 60 km), which opens into open water in the south (y < 30 km). The wind blows
//! down the channel (southward), 10 m/s from t = 12 h on after a linear rise from calm, 20 %
//! stronger in the north than in the south, with a small cross-channel part turning once a day.
use seaice::io::nc::{OutFile, Values, text};

const CELL: f64 = 2000.0;
const NX: usize = 40;
const NY: usize = 80;

/// Half-width (m) of the channel at `y` (m).
fn half_width(y: f64) -> f64 {
    if y >= 100e3 {
        30e3
    } else if y >= 60e3 {
        8e3 + (30e3 - 8e3) * (y - 60e3) / 40e3
    } else if y >= 30e3 {
        8e3
    } else {
        1e9
    }
}

fn main() -> std::io::Result<()> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("mpm/data");
    std::fs::create_dir_all(&dir)?;
    let xs: Vec<f64> = (0..NX).map(|i| (i as f64 + 0.5) * CELL).collect();
    let ys: Vec<f64> = (0..NY).map(|j| (j as f64 + 0.5) * CELL).collect();
    let coords = |o: &mut OutFile, xs: &[f64], ys: &[f64]| {
        o.var(
            "x",
            &["x"],
            Values::F64(xs.to_vec()),
            "m",
            "x",
            "projection_x_coordinate",
        );
        o.var(
            "y",
            &["y"],
            Values::F64(ys.to_vec()),
            "m",
            "y",
            "projection_y_coordinate",
        );
    };
    // the mask on the grid's cells: 1 ocean, 0 land
    let mut m = OutFile {
        dims: vec![("y".into(), NY), ("x".into(), NX)],
        attrs: vec![
            text("Conventions", "CF-1.8"),
            text(
                "title",
                "land mask of the idealised strait of mpm/strait.toml",
            ),
        ],
        ..Default::default()
    };
    coords(&mut m, &xs, &ys);
    let mask: Vec<f64> = ys
        .iter()
        .flat_map(|&y| {
            xs.iter()
                .map(move |&x| ((x - 40e3).abs() < half_width(y)) as u8 as f64)
        })
        .collect();
    m.var(
        "mask",
        &["y", "x"],
        Values::F64(mask),
        "1",
        "ocean (1) or land (0)",
        "sea_binary_mask",
    );
    m.write(&dir.join("strait-mask.nc"))?;
    // the wind on a 10 km grid every 6 hours over 5 days
    let wx: Vec<f64> = (0..=8).map(|i| i as f64 * 10e3).collect();
    let wy: Vec<f64> = (0..=16).map(|j| j as f64 * 10e3).collect();
    let hours: Vec<f64> = (0..=20).map(|k| k as f64 * 6.0).collect();
    let mut w = OutFile {
        dims: vec![("y".into(), wy.len()), ("x".into(), wx.len())],
        record: Some(("time".into(), hours.len())),
        attrs: vec![
            text("Conventions", "CF-1.8"),
            text("title", "wind of the idealised strait of mpm/strait.toml"),
        ],
        ..Default::default()
    };
    w.var(
        "time",
        &["time"],
        Values::F64(hours.clone()),
        "hours since 2021-03-01 00:00:00",
        "time",
        "time",
    )
    .attrs
    .push(text("calendar", "standard"));
    coords(&mut w, &wx, &wy);
    let (mut u, mut v) = (vec![], vec![]);
    for &h in &hours {
        let speed = 10.0 * (h / 12.0).min(1.0);
        for &y in &wy {
            for _ in &wx {
                let along = speed * (0.9 + 0.2 * y / 160e3);
                u.push(0.1 * speed * (2.0 * std::f64::consts::PI * h / 24.0).sin());
                v.push(-along);
            }
        }
    }
    let dims = ["time", "y", "x"];
    w.var(
        "uas",
        &dims,
        Values::F64(u),
        "m s-1",
        "eastward wind at 10 m",
        "x_wind",
    );
    w.var(
        "vas",
        &dims,
        Values::F64(v),
        "m s-1",
        "northward wind at 10 m",
        "y_wind",
    );
    w.write(&dir.join("strait-wind.nc"))?;
    println!("wrote {}/strait-mask.nc and strait-wind.nc", dir.display());
    Ok(())
}
