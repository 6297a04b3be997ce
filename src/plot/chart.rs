//! Line and point charts ([`Chart`]) and charts stacked on a shared x axis ([`Stack`]).
//!
//! Layout: the title on top, the plotting area with its axes, the legend in a column to the right
//! of the plotting area and the notes in lines below it, so neither ever covers the data. With
//! [`Chart::equal_aspect`] one unit is as long on both axes (principal-stress plots), exactly: the
//! plotting area's size in pixels is known before the ranges are set.

use super::{
    DESC_PX, Figure, TEXT_PX, TICK_PX, TITLE_PX, check_range, data_range, de, font, text_width,
    tick_label,
};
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
    /// Lines of text printed below the plotting area.
    pub notes: Vec<String>,
    /// Equal scaling of x and y (square data units): the ranges are widened to fill the area.
    pub equal_aspect: bool,
    /// Size of the whole figure in pixels (plotting area, legend and notes).
    pub size: (u32, u32),
    /// Colour of series `k` is `PALETTE[(k + colour_offset) % 8]` (panels of a [`Stack`]).
    pub colour_offset: usize,
    /// Width of the legend column (px); `None` fits the labels (a [`Stack`] gives its panels one
    /// width, so that their plotting areas line up).
    pub legend_width: Option<u32>,
    /// The legend in lines below the plotting area (above the notes) instead of in a column to its
    /// right: for square plots, whose width the column would take.
    pub legend_below: bool,
}

pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 58;
const Y_LABEL_AREA: u32 = 86;
const LINE_PX: u32 = 21;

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
            size: (900, 620),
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

    /// Width (px) of the legend column: 0 without labelled series.
    fn legend_width(&self) -> u32 {
        if let Some(w) = self.legend_width {
            return w;
        }
        if self.legend_below {
            return 0;
        }
        let w = self
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| text_width(&s.label, TEXT_PX))
            .max();
        match w {
            Some(w) => (w + 64).min(self.size.0 / 2),
            None => 0,
        }
    }

    /// Labelled series in the legend below the plot.
    fn legend_rows_below(&self) -> u32 {
        if self.legend_below {
            self.series.iter().filter(|s| !s.label.is_empty()).count() as u32
        } else {
            0
        }
    }

    /// Height (px) of the notes (and a legend below) under the plot.
    fn notes_height(&self) -> u32 {
        let n = self.notes.len() as u32 + self.legend_rows_below();
        if n == 0 { 0 } else { n * LINE_PX + 8 }
    }

    /// The axis ranges for a plotting area of `pw` x `ph` pixels.
    fn ranges(&self, pw: f64, ph: f64) -> ((f64, f64), (f64, f64)) {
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
        let mut xr = xr;
        if self.equal_aspect && !self.log_x && !self.log_y && pw > 0.0 && ph > 0.0 {
            // one unit as long on both axes: widen the range that is short for its side
            let (sx, sy) = ((xr.1 - xr.0) / pw, (yr.1 - yr.0) / ph);
            if sx > sy {
                let c = 0.5 * (yr.0 + yr.1);
                let half = 0.5 * sx * ph;
                yr = (c - half, c + half);
            } else {
                let c = 0.5 * (xr.0 + xr.1);
                let half = 0.5 * sy * pw;
                xr = (c - half, c + half);
            }
        }
        (xr, yr)
    }

    /// Draws the chart into `area` (title included).
    pub(crate) fn draw_in<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), String> {
        let area = if self.title.is_empty() {
            area.clone()
        } else {
            area.margin(8, 0, 0, 0)
                .titled(&self.title, font(TITLE_PX))
                .map_err(de)?
        };
        let (w, h) = area.dim_in_pixel();
        let lw = self.legend_width();
        let nh = self.notes_height();
        let (upper, notes_area) = area.split_vertically(h.saturating_sub(nh));
        let (plot_area, legend_area) = upper.split_horizontally(w.saturating_sub(lw));
        let (pw, ph) = plot_area.dim_in_pixel();
        let pw = pw as f64 - 2.0 * MARGIN as f64 - Y_LABEL_AREA as f64;
        let ph = ph as f64 - 2.0 * MARGIN as f64 - X_LABEL_AREA as f64;
        let (xr, yr) = self.ranges(pw, ph);
        check_range("x", xr, self.log_x).map_err(de)?;
        check_range("y", yr, self.log_y).map_err(de)?;
        match (self.log_x, self.log_y) {
            (false, false) => self.draw_axes(&plot_area, xr.0..xr.1, yr.0..yr.1, xr, yr)?,
            (true, false) => {
                self.draw_axes(&plot_area, (xr.0..xr.1).log_scale(), yr.0..yr.1, xr, yr)?
            }
            (false, true) => {
                self.draw_axes(&plot_area, xr.0..xr.1, (yr.0..yr.1).log_scale(), xr, yr)?
            }
            (true, true) => self.draw_axes(
                &plot_area,
                (xr.0..xr.1).log_scale(),
                (yr.0..yr.1).log_scale(),
                xr,
                yr,
            )?,
        }
        let below = self.legend_rows_below();
        if self.legend_below {
            let x = (MARGIN + Y_LABEL_AREA / 2) as i32;
            self.draw_legend(&notes_area.margin(0, 0, x.max(0) as u32, 0))?;
        } else {
            self.draw_legend(&legend_area)?;
        }
        for (i, n) in self.notes.iter().enumerate() {
            notes_area
                .draw(&Text::new(
                    n.clone(),
                    (
                        (MARGIN + Y_LABEL_AREA / 2) as i32,
                        4 + ((i as u32 + below) * LINE_PX) as i32,
                    ),
                    font(TEXT_PX),
                ))
                .map_err(de)?;
        }
        Ok(())
    }

    fn colour(&self, k: usize) -> RGBColor {
        PALETTE[(k + self.colour_offset) % PALETTE.len()]
    }

    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let y0 = if self.legend_below {
            4 + (TEXT_PX / 2) as i32 + 2
        } else {
            (MARGIN + 8) as i32
        };
        let mut row = 0;
        for (k, s) in self.series.iter().enumerate() {
            if s.label.is_empty() {
                continue;
            }
            let c = self.colour(k);
            let y = y0 + (row * LINE_PX) as i32;
            let (x0, x1) = (8, 36);
            match s.style {
                Style::Line => area
                    .draw(&PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(2)))
                    .map_err(de)?,
                Style::Dashed => {
                    for (a, b) in [(x0, x0 + 8), (x0 + 12, x0 + 20), (x0 + 24, x1)] {
                        area.draw(&PathElement::new(vec![(a, y), (b, y)], c.stroke_width(2)))
                            .map_err(de)?;
                    }
                }
                Style::Points => area
                    .draw(&Circle::new(((x0 + x1) / 2, y), 4, c.filled()))
                    .map_err(de)?,
                Style::LinePoints => {
                    area.draw(&PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(2)))
                        .map_err(de)?;
                    area.draw(&Circle::new(((x0 + x1) / 2, y), 4, c.filled()))
                        .map_err(de)?;
                }
            }
            area.draw(&Text::new(
                s.label.clone(),
                (x1 + 8, y - (TEXT_PX as i32) / 2 - 1),
                font(TEXT_PX),
            ))
            .map_err(de)?;
            row += 1;
        }
        Ok(())
    }

    fn draw_axes<DB: DrawingBackend, X, Y>(
        &self,
        area: &DrawingArea<DB, Shift>,
        xc: X,
        yc: Y,
        xr: (f64, f64),
        yr: (f64, f64),
    ) -> Result<(), String>
    where
        X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
        Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    {
        let mut chart = ChartBuilder::on(area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(xc, yc)
            .map_err(de)?;
        let (sx, sy) = (xr.1 - xr.0, yr.1 - yr.0);
        let fx = |v: &f64| tick_label(*v, sx);
        let fy = |v: &f64| tick_label(*v, sy);
        chart
            .configure_mesh()
            .x_desc(&self.xlabel)
            .y_desc(&self.ylabel)
            .axis_desc_style(font(DESC_PX))
            .label_style(font(TICK_PX))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(BLACK.mix(0.04))
            .draw()
            .map_err(de)?;
        let bbox = (
            xr.0.min(xr.1),
            xr.0.max(xr.1),
            yr.0.min(yr.1),
            yr.0.max(yr.1),
        );
        for (k, s) in self.series.iter().enumerate() {
            let color = self.colour(k);
            let inside: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .filter(|p| p.0 >= bbox.0 && p.0 <= bbox.1 && p.1 >= bbox.2 && p.1 <= bbox.3)
                .collect();
            match s.style {
                Style::Line | Style::LinePoints | Style::Dashed => {
                    for piece in super::clip_polyline(&s.points, bbox) {
                        if s.style == Style::Dashed {
                            chart
                                .draw_series(DashedLineSeries::new(
                                    piece,
                                    8,
                                    5,
                                    color.stroke_width(2),
                                ))
                                .map_err(de)?;
                        } else {
                            chart
                                .draw_series(LineSeries::new(piece, color.stroke_width(2)))
                                .map_err(de)?;
                        }
                    }
                    if s.style == Style::LinePoints {
                        chart
                            .draw_series(inside.iter().map(|&p| Circle::new(p, 3, color.filled())))
                            .map_err(de)?;
                    }
                }
                Style::Points => {
                    chart
                        .draw_series(inside.iter().map(|&p| Circle::new(p, 4, color.filled())))
                        .map_err(de)?;
                }
            }
        }
        Ok(())
    }

    /// Renders the chart to an SVG string.
    pub fn render(&self) -> std::io::Result<String> {
        super::render_svg(self)
    }

    /// Renders and writes the chart to `path` (SVG) and beside it as PNG.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        super::save(self, path)
    }
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        self.draw_in(root)
    }
}

/// Charts one above the other (each its own y axis), under one title; the panels share the
/// figure's width and split its height evenly. Colours run on from panel to panel.
#[derive(Clone, Debug, Default)]
pub struct Stack {
    pub title: String,
    pub panels: Vec<Chart>,
    pub size: (u32, u32),
}

impl Stack {
    /// Renders and writes the stack to `path` (SVG) and beside it as PNG.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        super::save(self, path)
    }
}

impl Figure for Stack {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = root
            .margin(8, 0, 0, 0)
            .titled(&self.title, font(TITLE_PX))
            .map_err(de)?;
        let n = self.panels.len().max(1);
        let parts = area.split_evenly((n, 1));
        let lw = self.panels.iter().map(|c| c.legend_width()).max();
        let mut offset = 0;
        for (c, a) in self.panels.iter().zip(&parts) {
            let mut c = c.clone();
            c.legend_width = lw;
            c.colour_offset = offset;
            offset += c.series.len();
            c.draw_in(a)?;
        }
        Ok(())
    }
}

/// A line chart of several series, written to `path` (SVG and PNG).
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_render_text_and_data_in_both_formats() {
        let c = Chart::new("t", "x (m)", "y (Pa)")
            .with(Series::line("a", vec![(0.0, 0.0), (1.0, 2.0)]))
            .with(Series::dashed("b", vec![(0.0, 1.0), (1.0, f64::NAN)]))
            .note("hello");
        let svg = c.render().unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("x (m)") && svg.contains("hello"));
        assert!(
            !svg.contains(">0.0<") && !svg.contains(">-0<"),
            "tick labels"
        );
        let png = super::super::render_png(&c).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }

    /// Equal axes: one unit spans the same number of pixels in x and y.
    #[test]
    fn equal_aspect_is_exact() {
        let mut c = Chart::new("t", "x", "y").with(Series::line("a", vec![(0.0, 0.0), (2.0, 1.0)]));
        c.equal_aspect = true;
        let (pw, ph) = (700.0, 400.0);
        let (xr, yr) = c.ranges(pw, ph);
        assert!((((xr.1 - xr.0) / pw) - ((yr.1 - yr.0) / ph)).abs() < 1e-12);
        assert!(xr.0 <= 0.0 && xr.1 >= 2.0 && yr.0 <= 0.0 && yr.1 >= 1.0);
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
    }
}
