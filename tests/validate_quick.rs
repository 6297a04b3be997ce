//! `seaice validate --quick` as the test suite runs it: the reduced studies and their checks
//! (observed order of calc-1 convergence positive, finest error below its bound, CFL 0.5 stable,
//! the single-point closing path converging with increments).

#[test]
fn quick_validation_passes_its_checks() {
    let dir = std::env::temp_dir().join(format!("seaice-validate-{}", std::process::id()));
    let rep = seaice::validate::validate(&seaice::validate::ValidateOptions {
        quick: true,
        out_dir: dir.clone(),
        verbose: false,
    })
    .unwrap();
    for (what, ok) in &rep.checks {
        assert!(ok, "validation check failed: {what}");
    }
    assert!(rep.checks.len() >= 4);
    // the observed order of the linear shape functions is about one (cell-wise constant strain)
    let o = rep
        .orders
        .iter()
        .find(|o| o.0 == "linear" && o.1 == 4)
        .unwrap();
    assert!(o.2[0] > 0.5, "order {o:?}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("Calc 1 convergence")
            && md.contains("Time step")
            && md.contains("closing path")
    );
    for f in [
        "calc1_pareto.svg",
        "calc1_convergence.svg",
        "cfl.svg",
        "point_increments.svg",
        "calc1_convergence.csv",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
