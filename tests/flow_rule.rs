//! The two flow rules of the decohesive model on a path far beyond the compressive cap
//! (`material-tests/biaxial-compression-beyond-fc.toml`): the seed's printed flow rule opens cohesive
//! leads against compression there and its accumulated dissipation decreases, below zero; the
//! dissipative flow rule (`flow = "dissipative"`) never decreases it. Both keep F <= 1e-9.
use seaice::driver::{self, PointPath};
use seaice::material::Material;
use seaice::material::decohesive::Flow;
use std::path::Path;

fn run(flow: Flow) -> Vec<driver::Record> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("material-tests/biaxial-compression-beyond-fc.toml");
    let mut p = PointPath::load(&file).unwrap();
    if let Material::Decohesive { params, .. } = &mut p.material {
        assert_eq!(params.flow, Flow::Printed, "the file uses the default flow");
        params.flow = flow;
    } else {
        panic!("table3 is decohesive");
    }
    driver::run(&p).unwrap()
}

#[test]
fn printed_flow_loses_dissipation_beyond_fc_and_dissipative_does_not() {
    for flow in [Flow::Printed, Flow::Dissipative] {
        let h = run(flow);
        let d: Vec<f64> = h.iter().map(|r| r.state.dissipation()).collect();
        let drops = d.windows(2).filter(|w| w[1] < w[0] - 1e-9).count();
        let min = d.iter().cloned().fold(f64::INFINITY, f64::min);
        for (k, r) in h.iter().enumerate() {
            assert!(r.f <= 1e-9, "{flow:?} increment {k}: F = {}", r.f);
            for c in r.state.live_cracks() {
                assert!(c.un >= 0.0 && c.uc >= 0.0, "{flow:?} increment {k}: {c:?}");
            }
        }
        // the path goes far beyond the compressive cap in both: -25 kPa biaxial at the end
        let s = h.last().unwrap().state.stress;
        assert!(s.xx < -2.0e4 && s.yy < -2.0e4, "{flow:?}: {s:?}");
        match flow {
            Flow::Printed => assert!(
                drops > 10 && min < -10.0,
                "printed: {drops} decreases, smallest dissipation {min} J/m3"
            ),
            Flow::Dissipative => assert!(
                drops == 0 && min >= 0.0 && *d.last().unwrap() > 0.0,
                "dissipative: {drops} decreases, smallest dissipation {min} J/m3"
            ),
        }
    }
}
