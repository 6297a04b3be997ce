//! Maps of the ice ([`FieldMap`]): a filled field of cells ([`CellField`]) coloured through a
//! colour bar ([`Scale`]: linear, symmetric about 0 on a diverging map, or logarithmic), the ice
//! outline as a light mask, coloured segments (leads), arrows with a reference arrow, and the
//! shores, hatched on the land side; the view is cropped to the ice. x and y in km, equal aspect.
//!
//! A field is binned from the material points ([`CellField::from_points`]) on cells of the points'
//! spacing, so a map shows every point's value at full resolution as a filled field, or made
//! directly from gridded values (`CellField::new` and `values`).

use super::{
    DESC_PX, Figure, TEXT_PX, TICK_PX, TITLE_PX, check_range, de, diverging, font, heat,
    tick_label, viridis,
};
use crate::mpm::grid::{Boundary, Grid};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A coloured segment of a [`FieldMap`]: ((x0, y0), (x1, y1), value), m.
pub type Segment = ((f64, f64), (f64, f64), f64);

/// A straight shore `a`-`b` (m) with the unit normal `land` pointing onto the land.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Shore {
    pub a: (f64, f64),
    pub b: (f64, f64),
    pub land: (f64, f64),
}

/// The shores of a grid: its sides that are not open (slip, no-slip, contact).
pub fn shores_of(g: &Grid) -> Vec<Shore> {
    let (x0, x1, y0, y1) = (g.x0, g.x1(), g.y0, g.y1());
    let s = g.sides;
    [
        (s.left, (x0, y0), (x0, y1), (-1.0, 0.0)),
        (s.right, (x1, y0), (x1, y1), (1.0, 0.0)),
        (s.bottom, (x0, y0), (x1, y0), (0.0, -1.0)),
        (s.top, (x0, y1), (x1, y1), (0.0, 1.0)),
    ]
    .into_iter()
    .filter(|e| e.0 != Boundary::Open)
    .map(|(_, a, b, land)| Shore { a, b, land })
    .collect()
}

/// The frame of a scene's maps: the shores and the spacing of the points (the cell of the
/// filled fields, m).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapFrame {
    pub shores: Vec<Shore>,
    pub spacing: f64,
    /// The grid's cell (m): the cells of fields that vary from point to point within a cell
    /// (the stress of the points of one cell alternates, an MPM artefact the cell mean removes).
    pub cell: f64,
    /// Origin the cells are aligned with (m): the grid's.
    pub origin: (f64, f64),
}

impl MapFrame {
    /// The frame of a grid whose points lie `spacing` (m) apart.
    pub fn of(g: &Grid, spacing: f64) -> MapFrame {
        MapFrame {
            shores: shores_of(g),
            spacing,
            cell: g.dx,
            origin: (g.x0, g.y0),
        }
    }
}

/// Values on square cells of side `dx` (m) from `(x0, y0)`, row-major (`nx` per row); NaN where
/// there is no ice.
#[derive(Clone, Debug, PartialEq)]
pub struct CellField {
    pub x0: f64,
    pub y0: f64,
    pub dx: f64,
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
}

impl CellField {
    /// An empty field (every cell NaN).
    pub fn new(x0: f64, y0: f64, dx: f64, nx: usize, ny: usize) -> Self {
        CellField {
            x0,
            y0,
            dx,
            nx,
            ny,
            values: vec![f64::NAN; nx * ny],
        }
    }

    /// The weighted mean of the values at points `(x, y, value, weight)` (m, m, -, -) per cell of
    /// side `dx` (m), cells aligned with `origin`; a cell without a point but with at least 3 of
    /// its 4 edge neighbours filled (a point that drifted into the next cell) takes their mean.
    /// Points with a non-finite value or position are left out.
    pub fn from_points(pts: &[(f64, f64, f64, f64)], origin: (f64, f64), dx: f64) -> Self {
        let ok = |p: &&(f64, f64, f64, f64)| p.0.is_finite() && p.1.is_finite() && p.2.is_finite();
        let (mut i0, mut i1, mut j0, mut j1) = (i64::MAX, i64::MIN, i64::MAX, i64::MIN);
        let dx = if dx.is_finite() && dx > 0.0 { dx } else { 1.0 };
        let cell = |p: &(f64, f64, f64, f64)| {
            (
                ((p.0 - origin.0) / dx).floor() as i64,
                ((p.1 - origin.1) / dx).floor() as i64,
            )
        };
        for p in pts.iter().filter(ok) {
            let (i, j) = cell(p);
            (i0, i1, j0, j1) = (i0.min(i), i1.max(i), j0.min(j), j1.max(j));
        }
        if i0 > i1 {
            return CellField::new(origin.0, origin.1, dx, 0, 0);
        }
        let (nx, ny) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
        let mut f = CellField::new(
            origin.0 + i0 as f64 * dx,
            origin.1 + j0 as f64 * dx,
            dx,
            nx,
            ny,
        );
        let mut sum = vec![0.0; nx * ny];
        let mut wsum = vec![0.0; nx * ny];
        for p in pts.iter().filter(ok) {
            let (i, j) = cell(p);
            let k = (j - j0) as usize * nx + (i - i0) as usize;
            let w = if p.3.is_finite() && p.3 > 0.0 {
                p.3
            } else {
                1.0
            };
            sum[k] += w * p.2;
            wsum[k] += w;
        }
        for k in 0..nx * ny {
            if wsum[k] > 0.0 {
                f.values[k] = sum[k] / wsum[k];
            }
        }
        let filled = f.values.clone();
        for j in 0..ny {
            for i in 0..nx {
                if filled[j * nx + i].is_finite() {
                    continue;
                }
                let mut n = Vec::with_capacity(4);
                if i > 0 {
                    n.push(filled[j * nx + i - 1]);
                }
                if i + 1 < nx {
                    n.push(filled[j * nx + i + 1]);
                }
                if j > 0 {
                    n.push(filled[(j - 1) * nx + i]);
                }
                if j + 1 < ny {
                    n.push(filled[(j + 1) * nx + i]);
                }
                let v: Vec<f64> = n.into_iter().filter(|v| v.is_finite()).collect();
                if v.len() >= 3 {
                    f.values[j * nx + i] = v.iter().sum::<f64>() / v.len() as f64;
                }
            }
        }
        f
    }

    /// Extent `(x0, x1, y0, y1)` (m) of the filled cells.
    pub fn extent(&self) -> Option<(f64, f64, f64, f64)> {
        let mut e: Option<(f64, f64, f64, f64)> = None;
        for j in 0..self.ny {
            for i in 0..self.nx {
                if self.values[j * self.nx + i].is_finite() {
                    let (a, b) = (self.x0 + i as f64 * self.dx, self.y0 + j as f64 * self.dx);
                    let (c, d) = (a + self.dx, b + self.dx);
                    e = Some(match e {
                        None => (a, c, b, d),
                        Some(e) => (e.0.min(a), e.1.max(c), e.2.min(b), e.3.max(d)),
                    });
                }
            }
        }
        e
    }

    fn finite_values(&self) -> impl Iterator<Item = f64> + '_ {
        self.values.iter().copied().filter(|v| v.is_finite())
    }
}

/// How values map to colours.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum Scale {
    /// Linear from the smallest to the largest value (viridis).
    #[default]
    Linear,
    /// Linear and symmetric about 0 on a diverging map (blue, white at 0, red): signed fields.
    Symmetric,
    /// Logarithmic (viridis; values <= 0 take the lowest colour): fields over decades, e.g. shear.
    Log,
}

/// A map of the ice (module documentation).
#[derive(Clone, Debug, Default)]
pub struct FieldMap {
    pub title: String,
    /// The filled field.
    pub field: Option<CellField>,
    /// Label of the colour bar (with units).
    pub value_label: String,
    pub scale: Scale,
    /// Colour range; `None` fits the values (symmetric about 0 with [`Scale::Symmetric`]).
    pub range: Option<(f64, f64)>,
    /// The ice as a light grey mask under the rest (cells with a finite value).
    pub mask: Option<CellField>,
    /// Segments coloured by value, drawn in increasing order of value.
    pub segments: Vec<Segment>,
    /// Segments whose value lies below this are drawn light grey (the points that failed a little).
    pub faint_below: Option<f64>,
    /// Arrows `(x, y, vx, vy)` (m, m/s) with a common scale: the longest spans 1/25 of the view.
    pub arrows: Vec<(f64, f64, f64, f64)>,
    /// Unit of the arrows (for the reference arrow), e.g. "m/s".
    pub arrow_unit: String,
    pub shores: Vec<Shore>,
    /// View in metres `(x0, x1, y0, y1)`; `None`: the ice with a margin.
    pub view: Option<(f64, f64, f64, f64)>,
    pub notes: Vec<String>,
    /// Height of the plotting area (px).
    pub plot_height: u32,
    /// Colour the linear and logarithmic scales with [`heat`] (light to dark) instead of viridis.
    pub heat: bool,
}

const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 52;
const Y_LABEL_AREA: u32 = 66;
const BAR_W: u32 = 150;
const LINE_PX: u32 = 21;

/// The largest of 1, 2, 5 x 10^k not above `v` (> 0).
fn round_down(v: f64) -> f64 {
    let e = 10f64.powf(v.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * e)
        .find(|r| *r <= v * (1.0 + 1e-12))
        .unwrap_or(e)
}

impl FieldMap {
    pub fn new(title: impl Into<String>) -> Self {
        FieldMap {
            title: title.into(),
            plot_height: 720,
            ..Default::default()
        }
    }

    fn has_bar(&self) -> bool {
        self.field.is_some() || !self.segments.is_empty()
    }

    /// The view (m): as given, or the ice (field, mask, segments, arrows) with a margin of 4 %
    /// of its larger side.
    pub fn view_box(&self) -> (f64, f64, f64, f64) {
        if let Some(v) = self.view {
            return v;
        }
        let mut e: Option<(f64, f64, f64, f64)> = None;
        let mut add = |a: f64, b: f64, c: f64, d: f64| {
            if a.is_finite() && b.is_finite() && c.is_finite() && d.is_finite() {
                e = Some(match e {
                    None => (a, b, c, d),
                    Some(e) => (e.0.min(a), e.1.max(b), e.2.min(c), e.3.max(d)),
                });
            }
        };
        for f in [&self.field, &self.mask].into_iter().flatten() {
            if let Some(x) = f.extent() {
                add(x.0, x.1, x.2, x.3);
            }
        }
        for s in &self.segments {
            add(
                s.0.0.min(s.1.0),
                s.0.0.max(s.1.0),
                s.0.1.min(s.1.1),
                s.0.1.max(s.1.1),
            );
        }
        for a in &self.arrows {
            add(a.0, a.0, a.1, a.1);
        }
        let (a, b, c, d) = e.unwrap_or((0.0, 1.0, 0.0, 1.0));
        let m = 0.04 * (b - a).max(d - c).max(1e-9);
        (a - m, b + m, c - m, d + m)
    }

    fn value_range(&self) -> (f64, f64) {
        if let Some(r) = self.range {
            return r;
        }
        let vals: Vec<f64> = self
            .field
            .iter()
            .flat_map(|f| f.finite_values())
            .chain(self.segments.iter().map(|s| s.2).filter(|v| v.is_finite()))
            .filter(|v| self.scale != Scale::Log || *v > 0.0)
            .collect();
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            return if self.scale == Scale::Log {
                (1.0, 10.0)
            } else {
                (0.0, 1.0)
            };
        }
        match self.scale {
            Scale::Symmetric => {
                let m = lo.abs().max(hi.abs());
                if m > 0.0 { (-m, m) } else { (-1.0, 1.0) }
            }
            Scale::Log => {
                if hi > lo {
                    (lo, hi)
                } else {
                    (lo / 10.0, hi * 10.0)
                }
            }
            Scale::Linear => {
                if hi > lo {
                    (lo, hi)
                } else {
                    (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
                }
            }
        }
    }

    fn colour(&self, v: f64, (lo, hi): (f64, f64)) -> RGBColor {
        let map = if self.heat { heat } else { viridis };
        match self.scale {
            Scale::Linear => map((v - lo) / (hi - lo)),
            Scale::Symmetric => diverging((v - lo) / (hi - lo)),
            Scale::Log => {
                if v > 0.0 {
                    map((v.log10() - lo.log10()) / (hi.log10() - lo.log10()))
                } else {
                    map(0.0)
                }
            }
        }
    }

    /// Plotting area (px) for the view.
    fn plot_px(&self) -> (u32, u32) {
        let (x0, x1, y0, y1) = self.view_box();
        let h = self.plot_height.max(100) as f64;
        let w = (h * (x1 - x0) / (y1 - y0)).clamp(260.0, 1800.0);
        // a view wider than the clamp gets a smaller height so that km stay square
        let h = if (w - h * (x1 - x0) / (y1 - y0)).abs() > 1.0 {
            w * (y1 - y0) / (x1 - x0)
        } else {
            h
        };
        (w.round() as u32, h.round().max(60.0) as u32)
    }

    fn notes_lines(&self) -> usize {
        self.notes.len() + usize::from(!self.arrows.is_empty())
    }

    /// Renders and writes the map to `path` (SVG) and beside it as PNG.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        super::save(self, path)
    }

    /// Renders the map to an SVG string.
    pub fn render(&self) -> std::io::Result<String> {
        super::render_svg(self)
    }
}

impl Figure for FieldMap {
    fn size(&self) -> (u32, u32) {
        let (pw, ph) = self.plot_px();
        let bar = if self.has_bar() { BAR_W } else { 0 };
        let w = pw + Y_LABEL_AREA + 2 * MARGIN + bar;
        let w = w.max(super::text_width(&self.title, TITLE_PX) + 48);
        let h = ph + X_LABEL_AREA + 2 * MARGIN + 52 + self.notes_lines() as u32 * LINE_PX + 8;
        (w, h)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (x0, x1, y0, y1) = self.view_box();
        let km = 1e-3;
        let (vx0, vx1, vy0, vy1) = (x0 * km, x1 * km, y0 * km, y1 * km);
        check_range("x", (vx0, vx1), false).map_err(de)?;
        check_range("y", (vy0, vy1), false).map_err(de)?;
        let (pw, ph) = self.plot_px();
        let area = root
            .margin(8, 0, 0, 0)
            .titled(&self.title, font(TITLE_PX))
            .map_err(de)?;
        let (_, h) = area.dim_in_pixel();
        let notes_h = self.notes_lines() as u32 * LINE_PX + 8;
        let (upper, notes_area) = area.split_vertically(h.saturating_sub(notes_h));
        let main_w = pw + Y_LABEL_AREA + 2 * MARGIN;
        let (main, side) = upper.split_horizontally(main_w);
        let mut chart = ChartBuilder::on(&main)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(vx0..vx1, vy0..vy1)
            .map_err(de)?;
        let (sx, sy) = (vx1 - vx0, vy1 - vy0);
        let fx = |v: &f64| tick_label(*v, sx);
        let fy = |v: &f64| tick_label(*v, sy);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (km)")
            .y_desc("y (km)")
            .axis_desc_style(font(DESC_PX))
            .label_style(font(TICK_PX))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .draw()
            .map_err(de)?;
        let inside = |a: f64, b: f64, c: f64, d: f64| a < x1 && b > x0 && c < y1 && d > y0;
        let cells = |f: &CellField| {
            let mut v = Vec::new();
            for j in 0..f.ny {
                for i in 0..f.nx {
                    let val = f.values[j * f.nx + i];
                    let (a, c) = (f.x0 + i as f64 * f.dx, f.y0 + j as f64 * f.dx);
                    let (b, d) = (a + f.dx, c + f.dx);
                    if val.is_finite() && inside(a, b, c, d) {
                        v.push(((a.max(x0), c.max(y0)), (b.min(x1), d.min(y1)), val));
                    }
                }
            }
            v
        };
        if let Some(m) = &self.mask {
            chart
                .draw_series(cells(m).into_iter().map(|(p, q, _)| {
                    Rectangle::new(
                        [(p.0 * km, p.1 * km), (q.0 * km, q.1 * km)],
                        RGBColor(226, 226, 226).filled(),
                    )
                }))
                .map_err(de)?;
        }
        let range = self.value_range();
        if let Some(f) = &self.field {
            chart
                .draw_series(cells(f).into_iter().map(|(p, q, v)| {
                    Rectangle::new(
                        [(p.0 * km, p.1 * km), (q.0 * km, q.1 * km)],
                        self.colour(v, range).filled(),
                    )
                }))
                .map_err(de)?;
        }
        // segments: the faint ones first, then by increasing value (the largest on top)
        let mut segs: Vec<&Segment> = self.segments.iter().filter(|s| s.2.is_finite()).collect();
        segs.sort_by(|a, b| a.2.total_cmp(&b.2));
        chart
            .draw_series(segs.iter().map(|s| {
                let faint = self.faint_below.is_some_and(|f| s.2 < f);
                let c = if faint {
                    RGBColor(200, 200, 200)
                } else {
                    self.colour(s.2, range)
                };
                PathElement::new(
                    vec![(s.0.0 * km, s.0.1 * km), (s.1.0 * km, s.1.1 * km)],
                    c.stroke_width(if faint { 1 } else { 2 }),
                )
            }))
            .map_err(de)?;
        // shores: a thick line hatched on the land side
        let hatch = 0.02 * sx.max(sy);
        for s in &self.shores {
            let piece = super::clip_polyline(&[s.a, s.b], (x0, x1, y0, y1));
            for p in piece.iter().filter(|p| p.len() == 2) {
                let (a, b) = ((p[0].0 * km, p[0].1 * km), (p[1].0 * km, p[1].1 * km));
                let len = (b.0 - a.0).hypot(b.1 - a.1);
                let (tx, ty) = ((b.0 - a.0) / len.max(1e-300), (b.1 - a.1) / len.max(1e-300));
                let n = (len / hatch).floor() as usize;
                for k in 0..=n {
                    let t = k as f64 * hatch;
                    let o = (a.0 + t * tx, a.1 + t * ty);
                    let e = (
                        o.0 + 0.7 * hatch * (s.land.0 - tx),
                        o.1 + 0.7 * hatch * (s.land.1 - ty),
                    );
                    let piece = super::clip_polyline(&[o, e], (vx0, vx1, vy0, vy1));
                    for q in piece.into_iter().filter(|q| q.len() == 2) {
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                q,
                                RGBColor(90, 90, 90).stroke_width(1),
                            )))
                            .map_err(de)?;
                    }
                }
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![a, b],
                        RGBColor(40, 40, 40).stroke_width(3),
                    )))
                    .map_err(de)?;
            }
        }
        // arrows, and the reference arrow below the map
        let vmax = self
            .arrows
            .iter()
            .map(|a| a.2.hypot(a.3))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let len = sx.max(sy) / 25.0;
        let scale = if vmax > 0.0 { len / vmax } else { 0.0 };
        let arrow = |bx: f64, by: f64, dx: f64, dy: f64| -> Vec<(f64, f64)> {
            let (ex, ey) = (bx + dx, by + dy);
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
            pts
        };
        for a in &self.arrows {
            if !(a.2.is_finite() && a.3.is_finite()) || scale == 0.0 {
                continue;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    arrow(a.0 * km, a.1 * km, scale * a.2, scale * a.3),
                    BLACK.stroke_width(1),
                )))
                .map_err(de)?;
        }
        let mut line = 0;
        let text_x = (MARGIN + Y_LABEL_AREA) as i32;
        if !self.arrows.is_empty() {
            let y = 4 + (TEXT_PX / 2) as i32 + 2;
            if vmax > 0.0 {
                let r = round_down(vmax);
                let px = (scale * r * pw as f64 / sx).round() as i32;
                let pts = arrow(text_x as f64, y as f64, px as f64, 0.0);
                // pixel coordinates: the arrow's head drawn with y down, symmetric anyway
                notes_area
                    .draw(&PathElement::new(
                        pts.iter()
                            .map(|p| (p.0.round() as i32, p.1.round() as i32))
                            .collect::<Vec<_>>(),
                        BLACK.stroke_width(2),
                    ))
                    .map_err(de)?;
                notes_area
                    .draw(&Text::new(
                        format!(
                            "{} {} (largest {} {})",
                            tick_label(r, r),
                            self.arrow_unit,
                            tick_label(vmax, r),
                            self.arrow_unit
                        ),
                        (text_x + px + 10, y - (TEXT_PX as i32) / 2 - 1),
                        font(TEXT_PX),
                    ))
                    .map_err(de)?;
            } else {
                notes_area
                    .draw(&Text::new(
                        "ice at rest: every velocity is 0",
                        (text_x, 4),
                        font(TEXT_PX),
                    ))
                    .map_err(de)?;
            }
            line += 1;
        }
        for n in &self.notes {
            notes_area
                .draw(&Text::new(
                    n.clone(),
                    (text_x, 4 + (line * LINE_PX) as i32),
                    font(TEXT_PX),
                ))
                .map_err(de)?;
            line += 1;
        }
        if self.has_bar() {
            self.draw_bar(&side, range, ph)?;
        }
        Ok(())
    }
}

impl FieldMap {
    fn draw_bar<DB: DrawingBackend>(
        &self,
        side: &DrawingArea<DB, Shift>,
        (lo, hi): (f64, f64),
        ph: u32,
    ) -> Result<(), String> {
        let (_, sh) = side.dim_in_pixel();
        // the bar spans the plotting area's height
        let bottom = sh.saturating_sub(ph + MARGIN) as i32;
        let area = side.margin(MARGIN as i32, bottom.max(0), 10, 10);
        let (_, ah) = area.dim_in_pixel();
        let (bar_area, _) = area.split_horizontally(22);
        let label_area = area.clone();
        let n = 128;
        for k in 0..n {
            let t0 = k as f64 / n as f64;
            let t1 = (k + 1) as f64 / n as f64;
            let v = match self.scale {
                Scale::Log => {
                    10f64.powf(lo.log10() + (hi.log10() - lo.log10()) * (k as f64 + 0.5) / n as f64)
                }
                _ => lo + (hi - lo) * (k as f64 + 0.5) / n as f64,
            };
            let (ya, yb) = (
                (ah as f64 * (1.0 - t1)).floor() as i32,
                (ah as f64 * (1.0 - t0)).ceil() as i32,
            );
            bar_area
                .draw(&Rectangle::new(
                    [(0, ya), (22, yb)],
                    self.colour(v, (lo, hi)).filled(),
                ))
                .map_err(de)?;
        }
        bar_area
            .draw(&Rectangle::new([(0, 0), (21, ah as i32 - 1)], BLACK))
            .map_err(de)?;
        // ticks: decades on a log bar, else about 6 round values
        let ticks: Vec<f64> = match self.scale {
            Scale::Log => {
                let (a, b) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
                (a..=b).map(|e| 10f64.powi(e)).collect()
            }
            _ => {
                let step = round_down((hi - lo) / 5.0);
                let first = (lo / step).ceil() as i64;
                let last = (hi / step).floor() as i64;
                (first..=last).map(|k| k as f64 * step).collect()
            }
        };
        let mut label_w = 0;
        for t in ticks {
            let f = match self.scale {
                Scale::Log => (t.log10() - lo.log10()) / (hi.log10() - lo.log10()),
                _ => (t - lo) / (hi - lo),
            };
            if !(-1e-9..=1.0 + 1e-9).contains(&f) {
                continue;
            }
            let y = ((1.0 - f) * ah as f64).round() as i32;
            label_area
                .draw(&PathElement::new(vec![(22, y), (28, y)], BLACK))
                .map_err(de)?;
            let l = tick_label(t, hi - lo);
            label_w = label_w.max(super::text_width(&l, TICK_PX) as i32);
            label_area
                .draw(&Text::new(l, (32, y - (TICK_PX as i32) / 2), font(TICK_PX)))
                .map_err(de)?;
        }
        // the label, rotated, beside the ticks
        let (aw, _) = label_area.dim_in_pixel();
        let x = (32 + label_w + 8 + DESC_PX as i32).min(aw as i32 - 4);
        label_area
            .draw(&Text::new(
                self.value_label.clone(),
                (x, (ah / 2) as i32),
                font(DESC_PX).transform(FontTransform::Rotate270).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Bottom,
                    ),
                ),
            ))
            .map_err(de)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binning_averages_and_fills_single_holes() {
        // a 3 x 3 block of unit cells, the centre one empty: filled with its neighbours' mean
        let mut pts = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                if (i, j) != (1, 1) {
                    pts.push((i as f64 + 0.5, j as f64 + 0.5, (i + j) as f64, 1.0));
                }
            }
        }
        pts.push((0.6, 0.6, 2.0, 1.0)); // a second point in cell (0, 0): mean 1
        let f = CellField::from_points(&pts, (0.0, 0.0), 1.0);
        assert_eq!((f.nx, f.ny), (3, 3));
        assert_eq!(f.values[0], 1.0);
        assert_eq!(f.values[4], 2.0); // mean of 1, 3, 1, 3
        assert_eq!(f.extent(), Some((0.0, 3.0, 0.0, 3.0)));
    }

    #[test]
    fn maps_render_with_bar_shores_and_reference_arrow() {
        let g = Grid {
            x0: 0.0,
            y0: 0.0,
            dx: 1000.0,
            nx: 10,
            ny: 20,
            sides: crate::mpm::grid::Sides {
                left: Boundary::Slip,
                right: Boundary::Open,
                bottom: Boundary::Slip,
                top: Boundary::Open,
            },
        };
        assert_eq!(shores_of(&g).len(), 2);
        let pts: Vec<_> = (0..50)
            .map(|k| {
                (
                    (k % 5) as f64 * 1000.0 + 500.0,
                    (k / 5) as f64 * 1000.0 + 500.0,
                    -(k as f64),
                    1.0,
                )
            })
            .collect();
        let mut m = FieldMap::new("map");
        m.field = Some(CellField::from_points(&pts, (0.0, 0.0), 1000.0));
        m.value_label = "sigma (Pa)".into();
        m.shores = shores_of(&g);
        m.arrows = vec![(500.0, 500.0, 0.004, -0.003)];
        m.arrow_unit = "m/s".into();
        let svg = m.render().unwrap();
        assert!(svg.contains("sigma (Pa)") && svg.contains("y (km)"));
        assert!(
            svg.contains("0.005 m/s") || svg.contains("0.002 m/s"),
            "reference arrow"
        );
        assert!(!svg.contains("-0<") && !svg.contains(".0<"));
        let png = super::super::render_png(&m).unwrap();
        assert_eq!(&png[..4], b"\x89PNG");
        // the view is the ice (5 x 10 km) with a margin, not the grid (10 x 20 km)
        let v = m.view_box();
        assert!(v.1 < 6000.0 && v.3 < 11000.0, "{v:?}");
    }

    #[test]
    fn round_values_for_reference_arrows() {
        assert_eq!(round_down(0.0111), 0.01);
        assert_eq!(round_down(0.034), 0.02);
        assert_eq!(round_down(7.0), 5.0);
    }
}
