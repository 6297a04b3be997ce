//! Leads in an MPM run: per-step statistics (`leads.csv`), the open-water area, and lead maps.
//!
//! The open-water area of the leads, which the seed says "can be calculated" and does not show, is
//! `A_ow = sum_p sum_cracks <u_n> l_p(theta)` (m2): each crack's normal opening `u_n` (m) times the
//! length of the lead within the point, `l_p = d_p / max(|cos theta|, |sin theta|)` for a lead through
//! the centre of the point's square of side `d_p = sqrt(A_p)` (the tangent `t` at angle `theta + pi/2`
//! crosses the square from side to side). A closed crack (`u_n = 0`) holds no water.

use super::particles::Particles;
use crate::tensor::unit;

/// Statistics of the leads at one time.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct LeadStats {
    /// Time (s).
    pub time: f64,
    /// Points with at least one crack.
    pub failed_points: usize,
    /// Cracks over all points.
    pub cracks: usize,
    /// Largest normal jump u_n (m) and the position of its point (m).
    pub max_un: f64,
    pub max_un_at: (f64, f64),
    /// Largest |u_t| (m) and the position of its point (m).
    pub max_abs_ut: f64,
    pub max_abs_ut_at: (f64, f64),
    /// Open-water area of the leads (m2).
    pub open_water_area: f64,
    /// Area of the ice (m2), for the open-water fraction.
    pub ice_area: f64,
}

impl LeadStats {
    pub const HEADER: [&'static str; 12] = [
        "time",
        "failed_points",
        "cracks",
        "max_un",
        "max_un_x",
        "max_un_y",
        "max_abs_ut",
        "max_abs_ut_x",
        "max_abs_ut_y",
        "open_water_area",
        "ice_area",
        "open_water_fraction",
    ];

    pub fn row(&self) -> Vec<f64> {
        vec![
            self.time,
            self.failed_points as f64,
            self.cracks as f64,
            self.max_un,
            self.max_un_at.0,
            self.max_un_at.1,
            self.max_abs_ut,
            self.max_abs_ut_at.0,
            self.max_abs_ut_at.1,
            self.open_water_area,
            self.ice_area,
            if self.ice_area > 0.0 {
                self.open_water_area / self.ice_area
            } else {
                0.0
            },
        ]
    }
}

/// Length (m) of a lead with normal angle `theta` through the centre of a square of side `d`.
#[inline]
pub fn lead_length_in_square(d: f64, theta: f64) -> f64 {
    let t = unit(theta + std::f64::consts::FRAC_PI_2);
    d / t[0].abs().max(t[1].abs())
}

/// The statistics of the points' cracks at `time`.
pub fn lead_stats(p: &Particles, time: f64) -> LeadStats {
    let mut s = LeadStats {
        time,
        ..Default::default()
    };
    for i in 0..p.len() {
        s.ice_area += p.area[i];
        let n = p.n_cracks[i] as usize;
        if n == 0 {
            continue;
        }
        s.failed_points += 1;
        s.cracks += n;
        let d = p.area[i].max(0.0).sqrt();
        for c in &p.cracks[i][..n] {
            if c.un > s.max_un {
                s.max_un = c.un;
                s.max_un_at = (p.x[i], p.y[i]);
            }
            if c.ut.abs() > s.max_abs_ut {
                s.max_abs_ut = c.ut.abs();
                s.max_abs_ut_at = (p.x[i], p.y[i]);
            }
            s.open_water_area += c.un.max(0.0) * lead_length_in_square(d, c.angle);
        }
    }
    s
}

/// Largest `u_n` and `|u_t|` over a point's cracks (m): what the maps show.
pub fn point_jumps(p: &Particles, i: usize) -> (f64, f64) {
    let n = p.n_cracks[i] as usize;
    let mut un: f64 = 0.0;
    let mut ut: f64 = 0.0;
    for c in &p.cracks[i][..n] {
        un = un.max(c.un);
        if c.ut.abs() > ut.abs() {
            ut = c.ut;
        }
    }
    (un, ut)
}

/// Writes the lead figures of a snapshot: filled maps of `u_n/u_0` and `u_t/u_0` (the seed's
/// Figure 5; `u_t` signed, on a diverging scale) and a lead map (each crack a segment along the lead
/// through its point, coloured from pale to dark by `u_n/u_0`; below 10 % of the largest opening
/// in light grey, so the leads stand out), over the ice with the shores of `frame`.
pub fn write_lead_figures(
    dir: &std::path::Path,
    tag: &str,
    p: &Particles,
    u0: f64,
    time: f64,
    frame: &crate::plot::MapFrame,
) -> std::io::Result<()> {
    use crate::plot::{CellField, FieldMap, Scale};
    let days = time / 86400.0;
    let mut un = Vec::with_capacity(p.len());
    let mut ut = Vec::with_capacity(p.len());
    let mut ice = Vec::with_capacity(p.len());
    let mut leads = FieldMap::new(format!(
        "Leads at t = {days:.2} d: a segment along each crack, colour u_n/u_0"
    ));
    for i in 0..p.len() {
        let (n, t) = point_jumps(p, i);
        un.push((p.x[i], p.y[i], n / u0, 1.0));
        ut.push((p.x[i], p.y[i], t / u0, 1.0));
        ice.push((p.x[i], p.y[i], 1.0, 1.0));
        let d = p.area[i].max(0.0).sqrt();
        let nc = p.n_cracks[i] as usize;
        for c in &p.cracks[i][..nc] {
            let t = unit(c.angle + std::f64::consts::FRAC_PI_2);
            let h = 0.45 * d;
            leads.segments.push((
                (p.x[i] - h * t[0], p.y[i] - h * t[1]),
                (p.x[i] + h * t[0], p.y[i] + h * t[1]),
                c.un / u0,
            ));
        }
    }
    let (o, dx) = (frame.origin, frame.spacing);
    let mut un_map = FieldMap::new(format!(
        "Normal jump u_n/u_0 at t = {days:.2} d (u_0 = {u0} m)"
    ));
    un_map.field = Some(CellField::from_points(&un, o, dx));
    un_map.value_label = "u_n / u_0".into();
    let mut ut_map = FieldMap::new(format!(
        "Tangential jump u_t/u_0 at t = {days:.2} d (u_0 = {u0} m)"
    ));
    ut_map.field = Some(CellField::from_points(&ut, o, dx));
    ut_map.value_label = "u_t / u_0".into();
    ut_map.scale = Scale::Symmetric;
    let failed = (0..p.len()).filter(|&i| p.n_cracks[i] > 0).count();
    let largest = leads.segments.iter().map(|s| s.2).fold(0.0, f64::max);
    leads.mask = Some(CellField::from_points(&ice, o, dx));
    leads.value_label = "u_n / u_0".into();
    leads.faint_below = Some(0.1 * largest);
    leads.heat = true;
    leads.range = Some((0.0, largest.max(1e-12)));
    leads.plot_height = 1100;
    leads.notes.push(format!(
        "{failed} of {} points cracked; grey: u_n below 10 % of the largest, {:.3} u_0",
        p.len(),
        largest
    ));
    if leads.segments.is_empty() {
        leads.notes.push("no leads".into());
    }
    for m in [&mut un_map, &mut ut_map, &mut leads] {
        m.shores = frame.shores.clone();
    }
    un_map.save(&dir.join(format!("un_{tag}.svg")))?;
    ut_map.save(&dir.join(format!("ut_{tag}.svg")))?;
    leads.save(&dir.join(format!("leads_{tag}.svg")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Crack;
    use crate::mpm::particles::NewPoint;

    #[test]
    fn lead_length_in_a_square() {
        let d = 625.0;
        assert!((lead_length_in_square(d, 0.0) - d).abs() < 1e-9);
        assert!((lead_length_in_square(d, std::f64::consts::FRAC_PI_2) - d).abs() < 1e-9);
        assert!(
            (lead_length_in_square(d, std::f64::consts::FRAC_PI_4) - d * 2f64.sqrt()).abs() < 1e-9
        );
        assert!(
            (lead_length_in_square(d, -std::f64::consts::FRAC_PI_4) - d * 2f64.sqrt()).abs() < 1e-9
        );
    }

    #[test]
    fn open_water_area_is_the_sum_of_openings_times_lengths() {
        // hand-built: three points of 625 m x 625 m; one with a lead across x (normal along x),
        // opening 10 m; one with two cracks, 45 deg (opening 4 m) and a closed one; one intact
        let mut p = Particles::default();
        for k in 0..3 {
            p.push(NewPoint {
                x: 1000.0 * k as f64,
                y: 0.0,
                area: 625.0 * 625.0,
                thick: 2.0,
                compactness: 1.0,
                density: 917.0,
                mat: 0,
            });
        }
        p.n_cracks[0] = 1;
        p.cracks[0][0] = Crack {
            angle: 0.0,
            un: 10.0,
            ut: -3.0,
            ..Default::default()
        };
        p.n_cracks[1] = 2;
        p.cracks[1][0] = Crack {
            angle: std::f64::consts::FRAC_PI_4,
            un: 4.0,
            ut: 7.0,
            ..Default::default()
        };
        p.cracks[1][1] = Crack {
            angle: -0.3,
            un: 0.0,
            ut: 1.0,
            ..Default::default()
        };
        let s = lead_stats(&p, 5.0);
        let exact = 10.0 * 625.0 + 4.0 * 625.0 * 2f64.sqrt();
        assert!(
            (s.open_water_area - exact).abs() < 1e-9,
            "{} vs {exact}",
            s.open_water_area
        );
        assert_eq!(s.failed_points, 2);
        assert_eq!(s.cracks, 3);
        assert_eq!(s.max_un, 10.0);
        assert_eq!(s.max_abs_ut, 7.0);
        assert_eq!(s.max_abs_ut_at, (1000.0, 0.0));
        assert!((s.ice_area - 3.0 * 625.0 * 625.0).abs() < 1e-6);
    }
}
