//! The netCDF-4 (HDF5) reader behind the `netcdf4` feature: libnetcdf through the `netcdf`
//! crate. It reads a variable whole as f64 (libnetcdf converts the numeric types) with its
//! dimensions and attributes; [`super::nc`] applies the CF packing and fill values as for
//! netCDF-3 files.

use super::nc::Attr;
use std::collections::BTreeMap;

type Read = (Vec<(String, usize)>, Vec<f64>, BTreeMap<String, Attr>);

/// Variable `name` of `f`, or `None` if there is none.
pub(super) fn read(f: &netcdf::File, name: &str) -> Result<Option<Read>, String> {
    let Some(v) = f.variable(name) else {
        return Ok(None);
    };
    let dims = v.dimensions().iter().map(|d| (d.name(), d.len())).collect();
    let mut attrs = BTreeMap::new();
    for a in v.attributes() {
        use netcdf::AttributeValue as A;
        let val = match a
            .value()
            .map_err(|e| format!("attribute {}: {e}", a.name()))?
        {
            A::Str(s) => Attr::Text(s),
            A::Strs(s) => Attr::Text(s.join(" ")),
            A::Double(x) => Attr::F64(vec![x]),
            A::Doubles(x) => Attr::F64(x),
            A::Float(x) => Attr::F64(vec![x as f64]),
            A::Floats(x) => Attr::F64(x.into_iter().map(|v| v as f64).collect()),
            A::Int(x) => Attr::I32(vec![x]),
            A::Ints(x) => Attr::I32(x),
            A::Short(x) => Attr::I32(vec![x as i32]),
            A::Shorts(x) => Attr::I32(x.into_iter().map(|v| v as i32).collect()),
            A::Schar(x) => Attr::I32(vec![x as i32]),
            A::Schars(x) => Attr::I32(x.into_iter().map(|v| v as i32).collect()),
            A::Uchar(x) => Attr::I32(vec![x as i32]),
            A::Uchars(x) => Attr::I32(x.into_iter().map(|v| v as i32).collect()),
            A::Ushort(x) => Attr::I32(vec![x as i32]),
            A::Ushorts(x) => Attr::I32(x.into_iter().map(|v| v as i32).collect()),
            A::Uint(x) => Attr::F64(vec![x as f64]),
            A::Uints(x) => Attr::F64(x.into_iter().map(|v| v as f64).collect()),
            A::Longlong(x) => Attr::F64(vec![x as f64]),
            A::Longlongs(x) => Attr::F64(x.into_iter().map(|v| v as f64).collect()),
            A::Ulonglong(x) => Attr::F64(vec![x as f64]),
            A::Ulonglongs(x) => Attr::F64(x.into_iter().map(|v| v as f64).collect()),
        };
        attrs.insert(a.name().to_string(), val);
    }
    let values = v
        .get_values::<f64, _>(..)
        .map_err(|e| format!("cannot read: {e}"))?;
    Ok(Some((dims, values, attrs)))
}

#[cfg(test)]
mod tests {
    use crate::io::nc::NcIn;

    /// A netCDF-4 file written by libnetcdf (packed int16 with scale_factor, add_offset and a
    /// _FillValue, as ERA5's) reads back unpacked, through the same path as netCDF-3 files.
    #[test]
    fn a_netcdf4_file_with_packed_values_reads_back() {
        let dir = std::env::temp_dir().join(format!("seaice-nc4-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("packed.nc");
        {
            let mut f = netcdf::create(&p).unwrap();
            f.add_dimension("x", 3).unwrap();
            let mut v = f.add_variable::<i16>("u", &["x"]).unwrap();
            v.put_attribute("scale_factor", 0.5f64).unwrap();
            v.put_attribute("add_offset", 10.0f64).unwrap();
            v.put_attribute("units", "m s-1").unwrap();
            v.set_fill_value(-32767i16).unwrap();
            v.put_values(&[2i16, -32767, 0], ..).unwrap();
        }
        let head = std::fs::read(&p).unwrap();
        assert_eq!(&head[1..4], b"HDF", "libnetcdf wrote netCDF-4");
        let mut r = NcIn::open(&p).unwrap();
        let u = r.read("u").unwrap().unwrap();
        assert_eq!(u.text_attr("units"), Some("m s-1"));
        assert_eq!(u.values[0], 11.0);
        assert!(u.values[1].is_nan());
        assert_eq!(u.values[2], 10.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// An ERA5-like netCDF-4 wind file (packed int16 winds, `hours since 1900-01-01`, a decreasing
    /// y axis) reads as a forcing field: unpacked, reversed, in the run's time.
    #[test]
    fn an_era5_like_netcdf4_wind_file_is_a_forcing_field() {
        use crate::io::cf_time::parse_date;
        use crate::io::grid_file::{GridFile, Layout};
        let dir = std::env::temp_dir().join(format!("seaice-nc4w-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("era5.nc");
        {
            let mut f = netcdf::create(&p).unwrap();
            f.add_dimension("time", 2).unwrap();
            f.add_dimension("y", 2).unwrap();
            f.add_dimension("x", 3).unwrap();
            let mut t = f.add_variable::<i32>("time", &["time"]).unwrap();
            t.put_attribute("units", "hours since 1900-01-01 00:00:00.0")
                .unwrap();
            t.put_attribute("calendar", "gregorian").unwrap();
            t.put_values(&[1_060_000i32, 1_060_006], ..).unwrap();
            let mut x = f.add_variable::<f64>("x", &["x"]).unwrap();
            x.put_attribute("units", "km").unwrap();
            x.put_values(&[0.0, 10.0, 20.0], ..).unwrap();
            let mut y = f.add_variable::<f64>("y", &["y"]).unwrap();
            y.put_attribute("units", "m").unwrap();
            y.put_values(&[5000.0, 0.0], ..).unwrap();
            let mut u = f.add_variable::<i16>("u10", &["time", "y", "x"]).unwrap();
            u.put_attribute("scale_factor", 0.01f64).unwrap();
            u.put_attribute("add_offset", 0.0f64).unwrap();
            // y = 5 km first (decreasing axis): 2 m/s there, 1 m/s at y = 0; doubled 6 h later
            u.put_values(
                &[
                    200i16, 200, 200, 100, 100, 100, 400, 400, 400, 200, 200, 200,
                ],
                ..,
            )
            .unwrap();
        }
        let start = parse_date("1900-01-01").unwrap();
        let start = crate::io::cf_time::Epoch(start.0 + 1_060_000.0 * 3600.0);
        let layout = Layout {
            time: true,
            start,
            interpolate: true,
        };
        let g = GridFile::open(&p, &["u10"], layout).unwrap();
        assert_eq!(g.x.values, [0.0, 10_000.0, 20_000.0]);
        assert_eq!(g.time, Some(vec![0.0, 21_600.0]));
        let v = g.sample(0, 15_000.0, 2500.0, 10_800.0).unwrap();
        assert!((v - 2.25).abs() < 1e-12, "{v}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
