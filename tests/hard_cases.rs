//! The reduced hard-case study (`seaice validate --hard --quick`): every stability case runs to its
//! end with no NaN or step failure, F <= F_TOL at every point, and kinetic + elastic energy below
//! ENERGY_RATIO_MAX times the wind's work so far; the wind reversal closes the leads; and the model
//! finding (the seed's printed flow rule creates energy under strong compression) is reproduced,
//! while the same scene with the dissipative flow rule is stable.
use seaice::hard_cases::{
    CLOSED_FRACTION, ENERGY_RATIO_MAX, Expect, F_TOL, HardOptions, cases, hard_cases, run_case,
};

#[test]
fn reduced_hard_cases() {
    let t0 = std::time::Instant::now();
    let out = std::env::temp_dir().join(format!("seaice-hard-{}", std::process::id()));
    let rs = hard_cases(&HardOptions {
        reduced: true,
        out_dir: Some(out.clone()),
        verbose: false,
    })
    .unwrap();
    assert_eq!(rs.len(), 10);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for r in &rs {
        assert!(r.max_f <= F_TOL, "{}: max F {}", r.name, r.max_f);
        assert!(report.contains(&format!("| {} |", r.name)));
        match r.expect {
            Expect::Stable | Expect::LeadsClose => {
                assert!(r.failure.is_none(), "{}: {:?}", r.name, r.failure);
                assert!(
                    r.max_energy.is_finite() && r.max_energy_ratio <= ENERGY_RATIO_MAX,
                    "{}: energy {} J, {} times the wind's work",
                    r.name,
                    r.max_energy,
                    r.max_energy_ratio
                );
            }
            Expect::EnergyCreated => {
                // the printed flow rule opens cohesive leads against compression: energy grows far
                // beyond the wind's work (a run that ends early must end with a clean step error)
                assert!(
                    r.max_energy_ratio > 10.0,
                    "{}: {}",
                    r.name,
                    r.max_energy_ratio
                );
                if let Some(f) = &r.failure {
                    assert!(f.contains("step"), "{}: {f}", r.name);
                }
            }
        }
        assert!(r.ok(), "{}: {}", r.name, r.verdict());
    }
    // the cases do what they say
    let by = |n: &str| rs.iter().find(|r| r.name == n).unwrap();
    assert!(by("thirty-days").simulated >= 30.0 * 86400.0 - 1e-6);
    let rev = by("wind-reversal");
    let at = rev.open_water_at_reversal.unwrap();
    assert!(
        at > 1e6 && rev.open_water_area <= CLOSED_FRACTION * at,
        "leads opened to {at} m2 and closed only to {} m2",
        rev.open_water_area
    );
    assert!(by("wind-reversal-seed").open_water_at_reversal.is_some());
    // same scene, only the flow rule differs: the dissipative one keeps E below the wind's work
    assert!(by("wind-20").max_energy_ratio <= ENERGY_RATIO_MAX);
    assert!(by("wind-20-printed").max_energy_ratio > 10.0);
    assert!(by("leads-45deg").failed_points > 0);
    assert_eq!(by("cells-0.3125km").cell, 312.5);
    let lone = by("lone-point-tiny-mass");
    assert!(lone.particles > by("cfl-0.9").particles);
    let _ = std::fs::remove_dir_all(&out);
    eprintln!("reduced hard cases: {:.1} s", t0.elapsed().as_secs_f64());
}

/// A bad case is an error, not a panic.
#[test]
fn a_bad_override_is_an_error() {
    let mut c = cases(true).remove(0);
    c.sets.push("time.cfl=2".into());
    let e = run_case(&c).unwrap_err().to_string();
    assert!(e.contains("time.cfl"), "{e}");
}
