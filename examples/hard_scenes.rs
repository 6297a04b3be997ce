//! Writes the scene files of the hard cases (full and reduced) into validation/hard-cases/ (the
//! same files `seaice validate --hard [--quick]` writes next to its report).
fn main() -> anyhow::Result<()> {
    for (reduced, dir) in [
        (false, "validation/hard-cases"),
        (true, "validation/hard-cases/quick"),
    ] {
        std::fs::create_dir_all(dir)?;
        for c in seaice::hard_cases::cases(reduced) {
            let p = std::path::Path::new(dir).join(format!("{}.toml", c.name));
            seaice::output::write_atomic(&p, seaice::hard_cases::case_scene(&c)?.as_bytes())?;
        }
    }
    Ok(())
}
