//! Output files that are never left half written: everything is written to a temporary name in the
//! target directory and renamed into place (rename is atomic on one file system).

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (temporary file + fsync + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = tmp_name(path);
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res.map_err(|e| std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display())))
}

/// Temporary sibling name of `path`: `.NAME.tmp-PID`.
pub fn tmp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Creates the directory `dir` (and parents), with an error that names it.
pub fn ensure_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| {
        std::io::Error::new(
            e.kind(),
            format!("cannot create output directory {}: {e}", dir.display()),
        )
    })
}

/// Creates the directory `dir` and checks that a file can be written into it (a run checks its
/// output directory before its first step).
pub fn ensure_writable_dir(dir: &Path) -> std::io::Result<()> {
    ensure_dir(dir)?;
    let probe = dir.join(".seaice-write-test");
    write_atomic(&probe, b"")?;
    std::fs::remove_file(&probe)
}

/// Builds a CSV in memory from a header and rows, then writes it atomically. Values are written
/// with Rust's shortest round-trip formatting, so a reader recovers the exact f64. A value that is
/// not finite (NaN: undefined, such as the angle to the maximum principal direction of an
/// equibiaxial stress) is written as an empty field, so no output file holds NaN or inf.
pub fn write_csv(
    path: &Path,
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<f64>>,
) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(std::io::Error::other)?;
    let mut buf = Vec::with_capacity(header.len());
    for row in rows {
        buf.clear();
        buf.extend(row.iter().map(|v| {
            if v.is_finite() {
                fmt_f64(*v)
            } else {
                String::new()
            }
        }));
        w.write_record(&buf).map_err(std::io::Error::other)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    write_atomic(path, &bytes)
}

/// Shortest round-trip text of `v`: plain notation for moderate magnitudes, exponent otherwise.
pub fn fmt_f64(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("seaice-out-{}", std::process::id()));
        ensure_dir(&dir).unwrap();
        let p = dir.join("a.csv");
        write_csv(&p, &["x", "y"], vec![vec![1.0, 0.1], vec![2.0, 1e-300]]).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(text, "x,y\n1,0.1\n2,1e-300\n");
        write_csv(
            &p,
            &["x", "y", "z"],
            vec![
                vec![f64::NAN, 1.0, f64::INFINITY],
                vec![f64::NEG_INFINITY, 2.0, 3.0],
            ],
        )
        .unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(text, "x,y,z\n,1,\n,2,3\n");
        assert!(!tmp_name(&p).exists());
        let bad = dir.join("no/such/dir/b.csv");
        let e = write_atomic(&bad, b"x").unwrap_err().to_string();
        assert!(e.contains("b.csv"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
