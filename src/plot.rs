//! Figures as SVG. Text in an SVG is drawn by the viewer, so no font has to be installed on the
//! machine that makes the figure (plotters is built without its `ttf` feature). Every figure is
//! rendered into memory and written atomically ([`crate::output::write_atomic`]).

use crate::output::write_atomic;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Style {
    Line,
    Dashed,
    Points,
    LinePoints,
}

/// One named series of `(x, y)` points.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            style: Style::Line,
        }
    }
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            style: Style::Dashed,
        }
    }
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            style: Style::Points,
        }
    }
    pub fn line_points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            style: Style::LinePoints,
        }
    }
}

/// A 2D line/point chart.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub xlabel: String,
    pub ylabel: String,
    pub series: Vec<Series>,
    /// Fixed axis ranges; `None` fits the data with a 5% margin.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic axes.
    pub log_x: bool,
    pub log_y: bool,
    /// Lines of text printed in the top-left corner of the plot area.
    pub notes: Vec<String>,
    /// Equal scaling of x and y (square data units).
    pub equal_aspect: bool,
    pub size: (u32, u32),
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn err<E: std::fmt::Display>(e: E) -> std::io::Error {
    std::io::Error::other(format!("plotting: {e}"))
}

/// Largest axis bound magnitude (in the plotted unit) and smallest span a figure accepts.
const MAX_AXIS: f64 = 1e100;
const MIN_SPAN: f64 = 1e-100;

/// Checks that an axis range `(a, b)` can be drawn: finite bounds within `MAX_AXIS` in magnitude
/// (positive on a log axis), `a < b`, a span of at least `MIN_SPAN` and 1e-9 of the bounds' magnitude
/// (1e-6 decades on a log axis). Tick placement on ranges outside these (infinite, enormous, or so
/// narrow that a tick step does not move a bound) would not terminate or would draw nothing useful.
fn check_range(axis: &str, (a, b): (f64, f64), log: bool) -> std::io::Result<()> {
    let mag = a.abs().max(b.abs());
    let ok = if log {
        let (la, lb) = (a.log10(), b.log10());
        a > 0.0
            && la.is_finite()
            && lb.is_finite()
            && lb - la >= 1e-6
            && la.abs().max(lb.abs()) <= 100.0
    } else {
        a.is_finite()
            && b.is_finite()
            && mag <= MAX_AXIS
            && b - a >= MIN_SPAN
            && b - a >= 1e-9 * mag
    };
    if ok {
        Ok(())
    } else {
        Err(err(format!(
            "{axis} range {a:e}..{b:e} cannot be drawn: needs finite bounds of magnitude <= \
             {MAX_AXIS:e}{}, lower < upper, a span >= {MIN_SPAN:e} and >= 1e-9 of the bounds",
            if log { ", > 0 (log axis)" } else { "" }
        )))
    }
}

fn data_range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let m = 0.05 * (b - a).max(0.1);
        return (10f64.powf(a - m), 10f64.powf(b + m));
    }
    let span = hi - lo;
    let m = if span > 0.0 {
        0.05 * span
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - m, hi + m)
}

impl Chart {
    pub fn new(
        title: impl Into<String>,
        xlabel: impl Into<String>,
        ylabel: impl Into<String>,
    ) -> Self {
        Chart {
            title: title.into(),
            xlabel: xlabel.into(),
            ylabel: ylabel.into(),
            size: (800, 600),
            ..Default::default()
        }
    }

    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    pub fn note(mut self, text: impl Into<String>) -> Self {
        self.notes.push(text.into());
        self
    }

    /// Renders the chart to an SVG string.
    pub fn render(&self) -> std::io::Result<String> {
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, self.size).into_drawing_area();
            root.fill(&WHITE).map_err(err)?;
            let xr = self.x_range.unwrap_or_else(|| {
                data_range(
                    self.series
                        .iter()
                        .flat_map(|s| s.points.iter().map(|p| p.0)),
                    self.log_x,
                )
            });
            let mut yr = self.y_range.unwrap_or_else(|| {
                data_range(
                    self.series
                        .iter()
                        .flat_map(|s| s.points.iter().map(|p| p.1)),
                    self.log_y,
                )
            });
            if self.equal_aspect && !self.log_x && !self.log_y {
                // widen y so that one unit is as long on both axes (plot area ~ size minus margins)
                let (w, h) = (self.size.0 as f64 - 110.0, self.size.1 as f64 - 100.0);
                let need = (xr.1 - xr.0) * h / w;
                if need > yr.1 - yr.0 {
                    let c = 0.5 * (yr.0 + yr.1);
                    yr = (c - 0.5 * need, c + 0.5 * need);
                }
            }
            check_range("x", xr, self.log_x)?;
            check_range("y", yr, self.log_y)?;
            match (self.log_x, self.log_y) {
                (false, false) => self.draw(&root, xr.0..xr.1, yr.0..yr.1)?,
                (true, false) => self.draw(&root, (xr.0..xr.1).log_scale(), yr.0..yr.1)?,
                (false, true) => self.draw(&root, xr.0..xr.1, (yr.0..yr.1).log_scale())?,
                (true, true) => {
                    self.draw(&root, (xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())?
                }
            }
            root.present().map_err(err)?;
        }
        Ok(buf)
    }

    fn draw<X, Y>(&self, root: &DrawingArea<SVGBackend, Shift>, xr: X, yr: Y) -> std::io::Result<()>
    where
        X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
        Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    {
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(xr, yr)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.xlabel)
            .y_desc(&self.ylabel)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        let (xr, yr) = (chart.x_range(), chart.y_range());
        let bbox = (
            xr.start.min(xr.end),
            xr.start.max(xr.end),
            yr.start.min(yr.end),
            yr.start.max(yr.end),
        );
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let inside: Vec<(f64, f64)> = pts
                .iter()
                .copied()
                .filter(|p| p.0 >= bbox.0 && p.0 <= bbox.1 && p.1 >= bbox.2 && p.1 <= bbox.3)
                .collect();
            let pieces = clip_polyline(&s.points, bbox);
            let legend_style = color.stroke_width(2);
            match s.style {
                Style::Line | Style::LinePoints | Style::Dashed => {
                    for (i, piece) in pieces.into_iter().enumerate() {
                        let a = if s.style == Style::Dashed {
                            chart
                                .draw_series(DashedLineSeries::new(
                                    piece,
                                    8,
                                    5,
                                    color.stroke_width(2),
                                ))
                                .map_err(err)?
                        } else {
                            chart
                                .draw_series(LineSeries::new(piece, color.stroke_width(2)))
                                .map_err(err)?
                        };
                        if i == 0 && !s.label.is_empty() {
                            a.label(&s.label).legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], legend_style)
                            });
                        }
                    }
                    if s.style == Style::LinePoints {
                        chart
                            .draw_series(inside.iter().map(|&p| Circle::new(p, 3, color.filled())))
                            .map_err(err)?;
                    }
                }
                Style::Points => {
                    let a = chart
                        .draw_series(inside.iter().map(|&p| Circle::new(p, 3, color.filled())))
                        .map_err(err)?;
                    if !s.label.is_empty() {
                        a.label(&s.label)
                            .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
                    }
                }
            }
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerRight)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(err)?;
        }
        for (i, n) in self.notes.iter().enumerate() {
            let base = chart.plotting_area().get_base_pixel();
            root.draw(&Text::new(
                n.clone(),
                (base.0 + 8, base.1 + 8 + 16 * i as i32),
                ("sans-serif", 13).into_font(),
            ))
            .map_err(err)?;
        }
        Ok(())
    }

    /// Renders and writes the chart to `path` (SVG).
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.render()?.as_bytes())
    }
}

/// Clips a polyline to the box `(x0, x1, y0, y1)` (Liang-Barsky per segment), returning the
/// visible pieces; non-finite points break the line.
pub fn clip_polyline(points: &[(f64, f64)], b: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let clip = |p: (f64, f64), q: (f64, f64)| -> Option<((f64, f64), (f64, f64))> {
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (pp, qq) in [
            (-dx, p.0 - b.0),
            (dx, b.1 - p.0),
            (-dy, p.1 - b.2),
            (dy, b.3 - p.1),
        ] {
            if pp == 0.0 {
                if qq < 0.0 {
                    return None;
                }
            } else {
                let r = qq / pp;
                if pp < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        (t0 <= t1).then_some({
            (
                (p.0 + t0 * dx, p.1 + t0 * dy),
                (p.0 + t1 * dx, p.1 + t1 * dy),
            )
        })
    };
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        if !(finite(&p) && finite(&q)) {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            continue;
        }
        match clip(p, q) {
            Some((a, c)) => {
                if cur.last() != Some(&a) {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.push(a);
                }
                cur.push(c);
                if c != q {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    if points.len() == 1 && finite(&points[0]) {
        let p = points[0];
        if p.0 >= b.0 && p.0 <= b.1 && p.1 >= b.2 && p.1 <= b.3 {
            out.push(vec![p]);
        }
    }
    out
}

/// A quick line chart of several series.
pub fn lines(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
) -> std::io::Result<()> {
    let mut c = Chart::new(title, xlabel, ylabel);
    c.series = series.to_vec();
    c.save(path)
}

/// Perceptually ordered colour map (viridis, 9 anchors, linear between them) for `t` in [0, 1].
pub fn viridis(t: f64) -> RGBColor {
    const V: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (V.len() - 1) as f64;
    let i = (x.floor() as usize).min(V.len() - 2);
    let f = x - i as f64;
    let l = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    RGBColor(
        l(V[i].0, V[i + 1].0),
        l(V[i].1, V[i + 1].1),
        l(V[i].2, V[i + 1].2),
    )
}

/// A coloured segment of a [`MapPlot`]: ((x0, y0), (x1, y1), value).
pub type Segment = ((f64, f64), (f64, f64), f64);

/// A map of the ice: markers, segments or arrows over the (x, y) plane, in km, equal aspect.
#[derive(Clone, Debug, Default)]
pub struct MapPlot {
    pub title: String,
    /// (x, y, value) markers coloured by value (m, m, value units).
    pub markers: Vec<(f64, f64, f64)>,
    /// Segments ((x0, y0), (x1, y1), value) coloured by value.
    pub segments: Vec<Segment>,
    /// Arrows (x, y, vx, vy); drawn with a common scale so the largest is `arrow_len` of the view.
    pub arrows: Vec<(f64, f64, f64, f64)>,
    /// Label of the colour bar (with units).
    pub value_label: String,
    /// Colour range; `None` fits the values.
    pub value_range: Option<(f64, f64)>,
    /// Label of the arrow scale, e.g. "m/s".
    pub arrow_unit: String,
    /// View in metres `(x0, x1, y0, y1)`; `None` fits the data.
    pub view: Option<(f64, f64, f64, f64)>,
    pub notes: Vec<String>,
    /// Marker radius in pixels.
    pub marker_px: i32,
}

impl MapPlot {
    pub fn new(title: impl Into<String>) -> Self {
        MapPlot {
            title: title.into(),
            marker_px: 3,
            ..Default::default()
        }
    }

    pub fn render(&self) -> std::io::Result<String> {
        let km = 1e-3;
        let (x0, x1, y0, y1) = self.view.unwrap_or_else(|| {
            let xs = self
                .markers
                .iter()
                .map(|m| m.0)
                .chain(self.arrows.iter().map(|a| a.0))
                .chain(self.segments.iter().flat_map(|s| [s.0.0, s.1.0]));
            let ys = self
                .markers
                .iter()
                .map(|m| m.1)
                .chain(self.arrows.iter().map(|a| a.1))
                .chain(self.segments.iter().flat_map(|s| [s.0.1, s.1.1]));
            let (a, b) = data_range(xs, false);
            let (c, d) = data_range(ys, false);
            (a, b, c, d)
        });
        let (x0, x1, y0, y1) = (x0 * km, x1 * km, y0 * km, y1 * km);
        check_range("x", (x0, x1), false)?;
        check_range("y", (y0, y1), false)?;
        let plot_h = 640.0;
        let plot_w = (plot_h * (x1 - x0) / (y1 - y0)).clamp(200.0, 1400.0);
        let bar = if self.markers.is_empty() && self.segments.is_empty() {
            0
        } else {
            110
        };
        let size = ((plot_w + 90.0) as u32 + bar, (plot_h + 90.0) as u32);
        let vals: Vec<f64> = self
            .markers
            .iter()
            .map(|m| m.2)
            .chain(self.segments.iter().map(|s| s.2))
            .collect();
        let (vlo, vhi) = self.value_range.unwrap_or_else(|| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in vals.iter().filter(|v| v.is_finite()) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if !lo.is_finite() {
                (0.0, 1.0)
            } else if hi > lo {
                (lo, hi)
            } else {
                (lo - 0.5, hi + 0.5)
            }
        });
        let norm = |v: f64| (v - vlo) / (vhi - vlo);
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
            root.fill(&WHITE).map_err(err)?;
            let (main, side) = root.split_horizontally(size.0 - bar);
            let mut chart = ChartBuilder::on(&main)
                .caption(&self.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE.mix(0.0))
                .x_desc("x (km)")
                .y_desc("y (km)")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            let r = self.marker_px;
            chart
                .draw_series(
                    self.markers
                        .iter()
                        .filter(|m| m.2.is_finite())
                        .map(|m| Circle::new((m.0 * km, m.1 * km), r, viridis(norm(m.2)).filled())),
                )
                .map_err(err)?;
            chart
                .draw_series(self.segments.iter().map(|s| {
                    PathElement::new(
                        vec![(s.0.0 * km, s.0.1 * km), (s.1.0 * km, s.1.1 * km)],
                        viridis(norm(s.2)).stroke_width(2),
                    )
                }))
                .map_err(err)?;
            if !self.arrows.is_empty() {
                let vmax = self
                    .arrows
                    .iter()
                    .map(|a| a.2.hypot(a.3))
                    .filter(|v| v.is_finite())
                    .fold(0.0, f64::max);
                // the longest arrow spans 1/25 of the view's larger side
                let len = (x1 - x0).max(y1 - y0) / 25.0;
                let s = if vmax > 0.0 { len / vmax } else { 0.0 };
                for a in &self.arrows {
                    if !(a.2.is_finite() && a.3.is_finite()) {
                        continue;
                    }
                    let (bx, by) = (a.0 * km, a.1 * km);
                    let (ex, ey) = (bx + s * a.2, by + s * a.3);
                    let (dx, dy) = (ex - bx, ey - by);
                    let l = dx.hypot(dy);
                    let mut pts = vec![(bx, by), (ex, ey)];
                    if l > 0.0 {
                        let (ux, uy) = (dx / l, dy / l);
                        let h = 0.3 * l;
                        pts.push((
                            ex - h * (ux * 0.94 - uy * 0.34),
                            ey - h * (uy * 0.94 + ux * 0.34),
                        ));
                        pts.push((ex, ey));
                        pts.push((
                            ex - h * (ux * 0.94 + uy * 0.34),
                            ey - h * (uy * 0.94 - ux * 0.34),
                        ));
                    }
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            pts,
                            BLACK.stroke_width(1),
                        )))
                        .map_err(err)?;
                }
                let mut notes = vec![format!("longest arrow: {:.3e} {}", vmax, self.arrow_unit)];
                notes.extend(self.notes.iter().cloned());
                let base = chart.plotting_area().get_base_pixel();
                for (i, n) in notes.iter().enumerate() {
                    main.draw(&Text::new(
                        n.clone(),
                        (base.0 + 6, base.1 + 6 + 15 * i as i32),
                        ("sans-serif", 12).into_font(),
                    ))
                    .map_err(err)?;
                }
            } else {
                let base = chart.plotting_area().get_base_pixel();
                for (i, n) in self.notes.iter().enumerate() {
                    main.draw(&Text::new(
                        n.clone(),
                        (base.0 + 6, base.1 + 6 + 15 * i as i32),
                        ("sans-serif", 12).into_font(),
                    ))
                    .map_err(err)?;
                }
            }
            if bar > 0 {
                let mut cb = ChartBuilder::on(&side)
                    .margin_top(40)
                    .margin_bottom(52)
                    .margin_right(10)
                    .y_label_area_size(60)
                    .build_cartesian_2d(0.0..1.0, vlo..vhi)
                    .map_err(err)?;
                cb.configure_mesh()
                    .disable_x_mesh()
                    .disable_x_axis()
                    .y_desc(&self.value_label)
                    .label_style(("sans-serif", 12))
                    .draw()
                    .map_err(err)?;
                let n = 100;
                cb.draw_series((0..n).map(|k| {
                    let a = vlo + (vhi - vlo) * k as f64 / n as f64;
                    let b = vlo + (vhi - vlo) * (k + 1) as f64 / n as f64;
                    Rectangle::new(
                        [(0.0, a), (1.0, b)],
                        viridis((k as f64 + 0.5) / n as f64).filled(),
                    )
                }))
                .map_err(err)?;
            }
            root.present().map_err(err)?;
        }
        Ok(buf)
    }

    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.render()?.as_bytes())
    }
}

/// Markers at `(x, y)` (m) coloured by `value`, with a colour bar labelled `value_label`.
pub fn scatter_field(
    path: &Path,
    title: &str,
    pts: &[(f64, f64, f64)],
    value_label: &str,
) -> std::io::Result<()> {
    let mut m = MapPlot::new(title);
    m.markers = pts.to_vec();
    m.value_label = value_label.to_string();
    m.save(path)
}

/// Velocity arrows at `(x, y)` (m) with components `(vx, vy)` in `unit`.
pub fn quiver(
    path: &Path,
    title: &str,
    arrows: &[(f64, f64, f64, f64)],
    unit: &str,
) -> std::io::Result<()> {
    let mut m = MapPlot::new(title);
    m.arrows = arrows.to_vec();
    m.arrow_unit = unit.to_string();
    m.save(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_render_text_and_data() {
        let c = Chart::new("t", "x (m)", "y (Pa)")
            .with(Series::line("a", vec![(0.0, 0.0), (1.0, 2.0)]))
            .with(Series::dashed("b", vec![(0.0, 1.0), (1.0, f64::NAN)]))
            .note("hello");
        let svg = c.render().unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("x (m)") && svg.contains("hello"));
        let mut m = MapPlot::new("map");
        m.markers = vec![(0.0, 0.0, 1.0), (1000.0, 2000.0, 2.0)];
        m.arrows = vec![(0.0, 0.0, 1.0, 0.0)];
        m.value_label = "v (Pa)".into();
        let svg = m.render().unwrap();
        assert!(svg.contains("v (Pa)") && svg.contains("y (km)"));
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        // clipping: a segment crossing the box is cut at its edges
        let pieces = clip_polyline(&[(-1.0, 0.5), (2.0, 0.5), (2.0, 3.0)], (0.0, 1.0, 0.0, 1.0));
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }

    /// Renders `c` on another thread: Err (a message) if it has not finished within 20 s.
    fn render_within(c: Chart) -> Result<std::io::Result<String>, String> {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(c.render());
        });
        rx.recv_timeout(std::time::Duration::from_secs(20))
            .map_err(|_| "rendering did not finish within 20 s".to_string())
    }

    #[test]
    fn enormous_tiny_or_infinite_ranges_are_errors_not_hangs() {
        let pts = |v: Vec<(f64, f64)>| Chart::new("t", "x", "y").with(Series::points("p", v));
        // the calibrate targets of 1e308 Pa that hung the figure
        let huge = pts(vec![(1e308, 1e308), (-1e308, 0.0), (1e308, -1e308)]);
        let tiny = pts(vec![(1e-300, 0.0), (0.0, -1e-300), (-1e-300, -1e-300)]);
        let mut inf = pts(vec![(0.0, 0.0), (1.0, 1.0)]);
        inf.x_range = Some((0.0, f64::INFINITY));
        let mut flat = pts(vec![(0.0, 0.0), (1.0, 1.0)]);
        flat.y_range = Some((1e6, 1e6 + 1e-6));
        let mut badlog = pts(vec![(1.0, 1.0), (10.0, 10.0)]);
        badlog.log_x = true;
        badlog.x_range = Some((-1.0, 10.0));
        for (name, mut c) in [
            ("huge", huge),
            ("tiny", tiny),
            ("inf", inf),
            ("flat", flat),
            ("badlog", badlog),
        ] {
            if name == "huge" {
                c.equal_aspect = true;
            }
            let e = render_within(c)
                .unwrap_or_else(|m| panic!("{name}: {m}"))
                .expect_err(name)
                .to_string();
            assert!(e.contains("cannot be drawn"), "{name}: {e}");
        }
        // ordinary ranges still draw, including large but finite ones and log axes
        let mut ok = pts(vec![(1e9, -1e9), (-1e9, 1e9)]);
        ok.equal_aspect = true;
        assert!(render_within(ok).unwrap().is_ok());
        let mut lg = pts(vec![(1e-3, 1e-12), (1e3, 1.0)]);
        lg.log_x = true;
        lg.log_y = true;
        assert!(render_within(lg).unwrap().is_ok());
        let mut m = MapPlot::new("map");
        m.markers = vec![(0.0, 0.0, 1.0), (f64::MAX, 0.0, 2.0)];
        assert!(
            m.render()
                .unwrap_err()
                .to_string()
                .contains("cannot be drawn")
        );
    }
}
