//! netCDF files: a dataset built in memory and written as netCDF-3 (64-bit offset, the pure-Rust
//! `netcdf3` crate: no system library), and variables read back from netCDF-3 files (always) or
//! netCDF-4/HDF5 files (the `netcdf4` cargo feature, through libnetcdf).
//!
//! Written files go to a temporary name and are renamed into place ([`crate::output::write_atomic`]):
//! a reader never sees half a file. Variables are read whole, as f64, with the CF packing
//! (`scale_factor`, `add_offset`) applied and `_FillValue` / `missing_value` read as NaN.

use std::collections::BTreeMap;
use std::path::Path;

/// An attribute value.
#[derive(Clone, Debug, PartialEq)]
pub enum Attr {
    Text(String),
    F64(Vec<f64>),
    I32(Vec<i32>),
}

impl Attr {
    /// The value as text, if it is text.
    pub fn text(&self) -> Option<&str> {
        match self {
            Attr::Text(s) => Some(s),
            _ => None,
        }
    }
    /// The first number, if it is numeric.
    pub fn number(&self) -> Option<f64> {
        match self {
            Attr::F64(v) => v.first().copied(),
            Attr::I32(v) => v.first().map(|&x| x as f64),
            Attr::Text(_) => None,
        }
    }
}

/// Text attribute.
pub fn text(name: &str, v: impl Into<String>) -> (String, Attr) {
    (name.to_string(), Attr::Text(v.into()))
}

/// Values of a variable to write.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    I32(Vec<i32>),
}

/// A variable to write: its dimensions (names, outermost first), values (row-major) and attributes.
#[derive(Clone, Debug, PartialEq)]
pub struct OutVar {
    pub name: String,
    pub dims: Vec<String>,
    pub values: Values,
    pub attrs: Vec<(String, Attr)>,
}

/// A dataset to write.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutFile {
    /// Fixed dimensions, in order.
    pub dims: Vec<(String, usize)>,
    /// The record (unlimited) dimension and its length, if any.
    pub record: Option<(String, usize)>,
    pub vars: Vec<OutVar>,
    pub attrs: Vec<(String, Attr)>,
}

/// Fill value of the f64 variables (netCDF's default double fill, `NC_FILL_DOUBLE`).
pub const FILL_F64: f64 = netcdf3::NC_FILL_F64;
/// Fill value of the i32 variables (`NC_FILL_INT`).
pub const FILL_I32: i32 = netcdf3::NC_FILL_I32;

fn invalid(e: impl std::fmt::Debug) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, format!("netCDF: {e:?}"))
}

impl OutFile {
    /// Adds a variable with attributes `units`, `long_name`, `standard_name` (if not empty) and
    /// any `extra`.
    pub fn var(
        &mut self,
        name: &str,
        dims: &[&str],
        values: Values,
        units: &str,
        long_name: &str,
        standard_name: &str,
    ) -> &mut OutVar {
        let mut attrs = vec![];
        if !standard_name.is_empty() {
            attrs.push(text("standard_name", standard_name));
        }
        attrs.push(text("long_name", long_name));
        if !units.is_empty() {
            attrs.push(text("units", units));
        }
        self.vars.push(OutVar {
            name: name.into(),
            dims: dims.iter().map(|s| s.to_string()).collect(),
            values,
            attrs,
        });
        self.vars.last_mut().expect("just pushed")
    }

    /// The file's bytes (netCDF-3, 64-bit offset). Non-finite f64 values are written as
    /// [`FILL_F64`], and every f64 variable that holds one gets `_FillValue`.
    pub fn to_bytes(&self) -> std::io::Result<Vec<u8>> {
        use netcdf3::{DataSet, DataType, FileWriter, Version};
        let mut ds = DataSet::new();
        for (n, len) in &self.dims {
            ds.add_fixed_dim(n, *len).map_err(invalid)?;
        }
        if let Some((n, len)) = &self.record {
            ds.set_unlimited_dim(n, *len).map_err(invalid)?;
        }
        let mut cleaned: Vec<Option<Vec<f64>>> = Vec::with_capacity(self.vars.len());
        for v in &self.vars {
            let dt = match v.values {
                Values::F64(_) => DataType::F64,
                Values::I32(_) => DataType::I32,
            };
            ds.add_var(&v.name, &v.dims, dt).map_err(invalid)?;
            let mut has_fill = false;
            cleaned.push(match &v.values {
                Values::F64(x) if x.iter().any(|v| !v.is_finite()) => {
                    has_fill = true;
                    Some(
                        x.iter()
                            .map(|&v| if v.is_finite() { v } else { FILL_F64 })
                            .collect(),
                    )
                }
                _ => None,
            });
            for (an, a) in &v.attrs {
                match a {
                    Attr::Text(s) => ds.add_var_attr_string(&v.name, an, s),
                    Attr::F64(x) => ds.add_var_attr_f64(&v.name, an, x.clone()),
                    Attr::I32(x) => ds.add_var_attr_i32(&v.name, an, x.clone()),
                }
                .map_err(invalid)?;
                has_fill &= an != "_FillValue";
            }
            if has_fill {
                ds.add_var_attr_f64(&v.name, "_FillValue", vec![FILL_F64])
                    .map_err(invalid)?;
            }
        }
        for (an, a) in &self.attrs {
            match a {
                Attr::Text(s) => ds.add_global_attr_string(an, s),
                Attr::F64(x) => ds.add_global_attr_f64(an, x.clone()),
                Attr::I32(x) => ds.add_global_attr_i32(an, x.clone()),
            }
            .map_err(invalid)?;
        }
        let buf = SharedBuf::default();
        {
            let mut w =
                FileWriter::open_seek_write("memory.nc", Box::new(buf.clone())).map_err(invalid)?;
            w.set_def(&ds, Version::Offset64Bit, 0).map_err(invalid)?;
            for (v, c) in self.vars.iter().zip(&cleaned) {
                match (&v.values, c) {
                    (_, Some(x)) => w.write_var_f64(&v.name, x),
                    (Values::F64(x), None) => w.write_var_f64(&v.name, x),
                    (Values::I32(x), None) => w.write_var_i32(&v.name, x),
                }
                .map_err(invalid)?;
            }
            w.close().map_err(invalid)?;
        }
        Ok(buf.take())
    }

    /// Writes the file atomically (temporary name, fsync, rename).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let bytes = self.to_bytes()?;
        crate::output::write_atomic(path, &bytes)
    }
}

/// A growable in-memory file the netCDF-3 writer seeks in (shared, so the bytes can be taken
/// back after the writer, which owns its output, is closed).
#[derive(Clone, Default)]
struct SharedBuf(std::rc::Rc<std::cell::RefCell<std::io::Cursor<Vec<u8>>>>);

impl SharedBuf {
    fn take(&self) -> Vec<u8> {
        std::mem::take(self.0.borrow_mut().get_mut())
    }
}

impl std::io::Write for SharedBuf {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for SharedBuf {
    fn seek(&mut self, p: std::io::SeekFrom) -> std::io::Result<u64> {
        self.0.borrow_mut().seek(p)
    }
}

/// A variable read from a file: dimensions (name, length; outermost first), values as f64
/// (unpacked; fill and missing values as NaN), attributes.
#[derive(Clone, Debug, PartialEq)]
pub struct InVar {
    pub dims: Vec<(String, usize)>,
    pub values: Vec<f64>,
    pub attrs: BTreeMap<String, Attr>,
}

impl InVar {
    /// A text attribute.
    pub fn text_attr(&self, name: &str) -> Option<&str> {
        self.attrs.get(name).and_then(|a| a.text())
    }
    /// The dimension names.
    pub fn dim_names(&self) -> Vec<&str> {
        self.dims.iter().map(|d| d.0.as_str()).collect()
    }
}

/// The storage format of a file, from its first bytes.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Format {
    /// netCDF-3 classic or 64-bit offset (`CDF\x01`, `CDF\x02`).
    Classic,
    /// netCDF-3 64-bit data (`CDF\x05`), which the pure-Rust reader does not read.
    Cdf5,
    /// netCDF-4 (HDF5).
    Hdf5,
}

/// A netCDF file open for reading variables.
pub struct NcIn {
    /// The file's name in messages.
    pub file: String,
    backend: Backend,
}

enum Backend {
    Classic(Box<netcdf3::FileReader>),
    #[cfg(feature = "netcdf4")]
    Lib(netcdf::File),
}

fn sniff(path: &Path) -> Result<Format, String> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut head = [0u8; 8];
    let n = f.read(&mut head).map_err(|e| format!("cannot read: {e}"))?;
    match &head[..n.min(8)] {
        [b'C', b'D', b'F', 1 | 2, ..] => Ok(Format::Classic),
        [b'C', b'D', b'F', 5, ..] => Ok(Format::Cdf5),
        [0x89, b'H', b'D', b'F', b'\r', b'\n', 0x1a, b'\n'] => Ok(Format::Hdf5),
        _ => Err("is not a netCDF file (neither netCDF-3 nor netCDF-4/HDF5)".into()),
    }
}

impl NcIn {
    /// Opens `path`. Errors are one line naming the file.
    pub fn open(path: &Path) -> Result<NcIn, String> {
        let file = path.display().to_string();
        let fmt = sniff(path).map_err(|m| format!("{file}: {m}"))?;
        let backend = match fmt {
            Format::Classic => Backend::Classic(Box::new(
                netcdf3::FileReader::open(path)
                    .map_err(|e| format!("{file}: cannot read the netCDF-3 file: {e:?}"))?,
            )),
            #[cfg(feature = "netcdf4")]
            Format::Hdf5 | Format::Cdf5 => Backend::Lib(
                netcdf::open(path)
                    .map_err(|e| format!("{file}: cannot read the netCDF file: {e}"))?,
            ),
            #[cfg(not(feature = "netcdf4"))]
            Format::Hdf5 | Format::Cdf5 => {
                return Err(format!(
                    "{file}: is netCDF-4 (HDF5) or CDF-5, which this build does not read: build seaice with `--features netcdf4` (needs libnetcdf), or convert the file to netCDF-3 (`nccopy -k nc6 IN OUT`)"
                ));
            }
        };
        Ok(NcIn { file, backend })
    }

    /// The names of the file's variables.
    pub fn var_names(&self) -> Vec<String> {
        match &self.backend {
            Backend::Classic(r) => r.data_set().get_var_names(),
            #[cfg(feature = "netcdf4")]
            Backend::Lib(f) => f.variables().map(|v| v.name()).collect(),
        }
    }

    /// Reads variable `name` whole; `Ok(None)` if the file has no such variable.
    pub fn read(&mut self, name: &str) -> Result<Option<InVar>, String> {
        let file = self.file.clone();
        let (dims, raw, attrs) = match &mut self.backend {
            Backend::Classic(r) => {
                let Some(v) = r.data_set().get_var(name) else {
                    return Ok(None);
                };
                let dims: Vec<(String, usize)> =
                    v.get_dims().iter().map(|d| (d.name(), d.size())).collect();
                let mut attrs = BTreeMap::new();
                for a in v.get_attrs() {
                    let val = if let Some(s) = a.get_as_string() {
                        Attr::Text(s)
                    } else if let Some(x) = a.get_f64() {
                        Attr::F64(x.to_vec())
                    } else if let Some(x) = a.get_f32() {
                        Attr::F64(x.iter().map(|&v| v as f64).collect())
                    } else if let Some(x) = a.get_i32() {
                        Attr::I32(x.to_vec())
                    } else if let Some(x) = a.get_i16() {
                        Attr::I32(x.iter().map(|&v| v as i32).collect())
                    } else if let Some(x) = a.get_i8() {
                        Attr::I32(x.iter().map(|&v| v as i32).collect())
                    } else {
                        continue;
                    };
                    attrs.insert(a.name().to_string(), val);
                }
                let data = r
                    .read_var(name)
                    .map_err(|e| format!("{file}: variable `{name}`: cannot read: {e:?}"))?;
                use netcdf3::DataVector as D;
                let raw: Vec<f64> = match data {
                    D::F64(x) => x,
                    D::F32(x) => x.into_iter().map(|v| v as f64).collect(),
                    D::I32(x) => x.into_iter().map(|v| v as f64).collect(),
                    D::I16(x) => x.into_iter().map(|v| v as f64).collect(),
                    D::I8(x) => x.into_iter().map(|v| v as f64).collect(),
                    D::U8(x) => x.into_iter().map(|v| v as f64).collect(),
                };
                (dims, raw, attrs)
            }
            #[cfg(feature = "netcdf4")]
            Backend::Lib(f) => match super::nc4::read(f, name) {
                Ok(Some(x)) => x,
                Ok(None) => return Ok(None),
                Err(m) => return Err(format!("{file}: variable `{name}`: {m}")),
            },
        };
        Ok(Some(unpack(dims, raw, attrs)))
    }
}

/// Applies the CF packing and fill conventions: values equal to `_FillValue` or `missing_value`
/// (packed) become NaN, then `v * scale_factor + add_offset`.
fn unpack(dims: Vec<(String, usize)>, mut raw: Vec<f64>, attrs: BTreeMap<String, Attr>) -> InVar {
    let num = |k: &str| attrs.get(k).and_then(|a| a.number());
    let fills: Vec<f64> = ["_FillValue", "missing_value"]
        .iter()
        .filter_map(|k| num(k))
        .collect();
    let scale = num("scale_factor").unwrap_or(1.0);
    let offset = num("add_offset").unwrap_or(0.0);
    for v in raw.iter_mut() {
        if fills.contains(v) {
            *v = f64::NAN;
        } else if scale != 1.0 || offset != 0.0 {
            *v = *v * scale + offset;
        }
    }
    InVar {
        dims,
        values: raw,
        attrs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_file_reads_back_with_its_attributes_and_fill_values() {
        let mut f = OutFile {
            dims: vec![("x".into(), 3)],
            record: Some(("time".into(), 2)),
            ..Default::default()
        };
        f.var(
            "time",
            &["time"],
            Values::F64(vec![0.0, 10.0]),
            "seconds since 1970-01-01 00:00:00",
            "time",
            "time",
        );
        f.var(
            "u",
            &["time", "x"],
            Values::F64(vec![1.0, f64::NAN, 3.0, 4.0, 5.0, 1e-300]),
            "m s-1",
            "ice velocity",
            "sea_ice_x_velocity",
        );
        f.var("n", &["x"], Values::I32(vec![1, 2, 3]), "1", "count", "");
        f.attrs.push(text("title", "test"));
        let dir = std::env::temp_dir().join(format!("seaice-nc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.nc");
        f.write(&p).unwrap();
        let mut r = NcIn::open(&p).unwrap();
        let mut names = r.var_names();
        names.sort();
        assert_eq!(names, ["n", "time", "u"]);
        let u = r.read("u").unwrap().unwrap();
        assert_eq!(u.dim_names(), ["time", "x"]);
        assert_eq!(u.dims[0].1, 2);
        assert_eq!(u.text_attr("standard_name"), Some("sea_ice_x_velocity"));
        assert_eq!(u.values[0], 1.0);
        assert!(u.values[1].is_nan());
        assert_eq!(&u.values[2..], &[3.0, 4.0, 5.0, 1e-300]);
        assert_eq!(
            u.attrs.get("_FillValue").and_then(|a| a.number()),
            Some(FILL_F64)
        );
        let n = r.read("n").unwrap().unwrap();
        assert_eq!(n.values, [1.0, 2.0, 3.0]);
        assert!(r.read("nothing").unwrap().is_none());
        std::fs::write(dir.join("bad.nc"), b"hello").unwrap();
        let e = NcIn::open(&dir.join("bad.nc")).err().unwrap();
        assert!(e.contains("bad.nc") && e.contains("not a netCDF"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn packed_values_are_unpacked_and_missing_values_are_nan() {
        let mut attrs = BTreeMap::new();
        attrs.insert("scale_factor".into(), Attr::F64(vec![0.5]));
        attrs.insert("add_offset".into(), Attr::F64(vec![10.0]));
        attrs.insert("missing_value".into(), Attr::I32(vec![-32767]));
        let v = unpack(vec![("x".into(), 3)], vec![2.0, -32767.0, 0.0], attrs);
        assert_eq!(v.values[0], 11.0);
        assert!(v.values[1].is_nan());
        assert_eq!(v.values[2], 10.0);
    }
}
