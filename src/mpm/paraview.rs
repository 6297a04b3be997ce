//! ParaView files: the points of a snapshot as VTK XML polydata (`particles_t...s.vtp`, every
//! column of the particle CSV as point data) and the time series over the snapshots as `.pvd`
//! collections (`particles.pvd`, and `fields.pvd` over the gridded fields' image data
//! `fields_t...s.vti`, [`super::fields`]). ParaView's PVD reader opens XML VTK files only,
//! which is why the points are written as `.vtp`. Every file carries its time as the field
//! `TimeValue` (ParaView shows it without the series too). All files are written atomically.

use super::particles::Particles;
use crate::material::MAX_CRACKS;
use crate::output::{fmt_f64, write_atomic};
use std::fmt::Write as _;
use std::path::Path;

/// The particle fields of the `.vtp`, in the CSV's order (after `id, x, y, vx, vy`): name and
/// value of point `k`.
type Scalar<'a> = (String, Box<dyn Fn(usize) -> f64 + 'a>);

fn scalars(p: &Particles) -> Vec<Scalar<'_>> {
    let mut s: Vec<Scalar<'_>> = vec![
        ("sxx".into(), Box::new(|k| p.stress[k].xx)),
        ("syy".into(), Box::new(|k| p.stress[k].yy)),
        ("sxy".into(), Box::new(|k| p.stress[k].xy)),
        ("mass".into(), Box::new(|k| p.mass[k])),
        ("area".into(), Box::new(|k| p.area[k])),
        ("thickness".into(), Box::new(|k| p.thick[k])),
        ("compactness".into(), Box::new(|k| p.conc[k])),
        ("n_cracks".into(), Box::new(|k| p.n_cracks[k] as f64)),
    ];
    for c in 0..MAX_CRACKS {
        // an absent crack's columns are 0, as in the CSV
        let get = move |k: usize, f: fn(&crate::material::Crack) -> f64| {
            if c < p.n_cracks[k] as usize {
                f(&p.cracks[k][c])
            } else {
                0.0
            }
        };
        s.push((
            format!("crack{}_angle_deg", c + 1),
            Box::new(move |k| get(k, |cr| cr.angle.to_degrees())),
        ));
        s.push((
            format!("crack{}_un", c + 1),
            Box::new(move |k| get(k, |cr| cr.un)),
        ));
        s.push((
            format!("crack{}_ut", c + 1),
            Box::new(move |k| get(k, |cr| cr.ut)),
        ));
    }
    s
}

/// Writes the points as VTK XML polydata (one vertex per point, id order): position, the velocity
/// as a vector and every other column of the particle CSV as point data, the time (s) as the field
/// `TimeValue`. The format has no empty value, so a point with a non-finite field (which the solver
/// never leaves: it stops at the first one) is an `InvalidData` error naming the point and the
/// field, and nothing is written.
pub fn write_particles_vtp(path: &Path, p: &Particles, time: f64) -> std::io::Result<()> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&k| p.id[k]);
    let n = order.len();
    let sc = scalars(p);
    let coords: [(&str, &[f64]); 4] = [("x", &p.x), ("y", &p.y), ("vx", &p.vx), ("vy", &p.vy)];
    for &k in &order {
        let bad = coords
            .iter()
            .map(|&(name, v)| (name.to_string(), v[k]))
            .chain(sc.iter().map(|(name, f)| (name.clone(), f(k))))
            .find(|(_, v)| !v.is_finite());
        if let Some((name, v)) = bad {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "material point {}: {name} = {v} is not finite; {} not written",
                    p.id[k],
                    path.display()
                ),
            ));
        }
    }
    let mut s = String::with_capacity(n * (40 * sc.len() + 120) + 2048);
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>"
    );
    time_value(&mut s, time);
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      <PointData Scalars=\"syy\" Vectors=\"velocity\">"
    );
    array(
        &mut s,
        "velocity",
        3,
        order
            .iter()
            .map(|&k| format!("{} {} 0", fmt_f64(p.vx[k]), fmt_f64(p.vy[k]))),
    );
    array(&mut s, "id", 1, order.iter().map(|&k| p.id[k].to_string()));
    for (name, f) in &sc {
        array(&mut s, name, 1, order.iter().map(|&k| fmt_f64(f(k))));
    }
    let _ = writeln!(s, "      </PointData>\n      <Points>");
    array(
        &mut s,
        "position",
        3,
        order
            .iter()
            .map(|&k| format!("{} {} 0", fmt_f64(p.x[k]), fmt_f64(p.y[k]))),
    );
    let _ = writeln!(s, "      </Points>\n      <Verts>");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    );
    lines(&mut s, (0..n).map(|i| i.to_string()));
    let _ = writeln!(
        s,
        "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    );
    lines(&mut s, (1..=n).map(|i| i.to_string()));
    let _ = writeln!(
        s,
        "        </DataArray>\n      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>"
    );
    write_atomic(path, s.as_bytes())
}

/// The field data `TimeValue` (s) of an XML VTK dataset.
pub(crate) fn time_value(s: &mut String, time: f64) {
    let _ = writeln!(
        s,
        "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>\n    </FieldData>",
        fmt_f64(time)
    );
}

/// A Float64 data array (`id` as Int64) of `comps` components, one tuple per item.
fn array(s: &mut String, name: &str, comps: usize, items: impl Iterator<Item = String>) {
    let ty = if name == "id" { "Int64" } else { "Float64" };
    let _ = writeln!(
        s,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">"
    );
    lines(s, items);
    let _ = writeln!(s, "        </DataArray>");
}

/// Items ten to a line, separated by spaces.
fn lines(s: &mut String, items: impl Iterator<Item = String>) {
    let mut k = 0;
    for it in items {
        if k > 0 {
            s.push(if k % 10 == 0 { '\n' } else { ' ' });
        }
        s.push_str(&it);
        k += 1;
    }
    if k > 0 {
        s.push('\n');
    }
}

/// Writes a ParaView collection (`.pvd`): one dataset per `(time (s), file name)`, in order.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> std::io::Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            fmt_f64(*t),
            xml_escape(f)
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The time (s) a snapshot tag names (`t0000043200s`, `t0000000000.001s`).
pub fn tag_time(tag: &str) -> Option<f64> {
    tag.strip_prefix('t')?.strip_suffix('s')?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpm::particles::NewPoint;

    fn dir() -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("seaice-pv-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn the_vtp_holds_every_csv_column_and_refuses_non_finite_values() {
        let mut p = Particles::default();
        for k in 0..3 {
            p.push(NewPoint {
                x: k as f64,
                y: 1.0,
                area: 1.0,
                thick: 1.0,
                compactness: 1.0,
                density: 900.0,
                mat: 0,
            });
        }
        p.n_cracks[2] = 1;
        p.cracks[2][0].angle = std::f64::consts::FRAC_PI_2;
        p.cracks[2][0].un = 0.25;
        p.cracks[2][0].ut = -0.5;
        let d = dir();
        let path = d.join("p.vtp");
        write_particles_vtp(&path, &p, 3600.0).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let header = crate::mpm::snapshot::csv_header();
        for col in header
            .iter()
            .filter(|c| !["x", "y", "vx", "vy"].contains(&c.as_str()))
        {
            assert!(text.contains(&format!("Name=\"{col}\"")), "no {col}");
        }
        assert!(text.contains("NumberOfPoints=\"3\""));
        let angles = text.split("Name=\"crack1_angle_deg\"").nth(1).unwrap();
        assert!(angles.contains("0 0 90\n"), "{angles}");
        assert!(text.contains(">3600</DataArray>"));
        p.stress[1].yy = f64::NAN;
        std::fs::remove_file(&path).unwrap();
        let e = write_particles_vtp(&path, &p, 0.0).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("material point 1: syy = NaN"), "{e}");
        assert!(!path.exists());
    }

    #[test]
    fn the_series_names_each_file_at_its_time() {
        let d = dir();
        let path = d.join("s.pvd");
        write_pvd(
            &path,
            &[
                (0.0, "a_t0000000000s.vtp".into()),
                (86400.5, "a_t0000086400.5s.vtp".into()),
            ],
        )
        .unwrap();
        let t = std::fs::read_to_string(&path).unwrap();
        assert!(t.contains(
            "<DataSet timestep=\"86400.5\" group=\"\" part=\"0\" file=\"a_t0000086400.5s.vtp\"/>"
        ));
        assert_eq!(tag_time("t0000086400.5s"), Some(86400.5));
        assert_eq!(tag_time("t0000000000s"), Some(0.0));
        assert_eq!(tag_time("last_good_t1s"), None);
    }
}
