//! Figures, each written as SVG and as PNG from one drawing ([`Figure`], [`save`]).
//!
//! The PNG is drawn by plotters' bitmap backend with DejaVu Sans embedded in the binary
//! (`assets/fonts/DejaVuSans.ttf`, Bitstream Vera licence in `assets/fonts/LICENSE-DejaVu.txt`,
//! registered through plotters' `ab_glyph` feature; its glyphs are placed by `bitmap.rs`), so no font
//! has to be installed on the machine that makes it; the same font lays out the SVG, whose text the
//! viewer draws. Every file is
//! rendered into memory and written atomically ([`crate::output::write_atomic`]).
//!
//! - [`Chart`] (`chart.rs`): line and point charts, equal axes for principal-stress plots, the
//!   legend and the notes beside and below the data, never over it; [`Stack`]: charts one above
//!   the other on a shared time axis (a quantity per axis).
//! - [`FieldMap`] (`field.rs`): a filled field over the ice ([`CellField`], cells binned from the
//!   points), cropped to the ice, shores drawn and hatched, a colour bar (linear, symmetric about
//!   0, or logarithmic: [`Scale`]), optional arrows with a reference arrow, and segments (the lead
//!   map). The MPM's snapshot maps use it, and so can any gridded field (shear, thickness,
//!   concentration, velocity).
//!
//! Tick labels ([`tick_label`]) carry no trailing ".0", no "-0" and a true minus sign.

mod bitmap;
mod chart;
mod field;

pub use chart::{Chart, Series, Stack, Style, lines};
pub use field::{CellField, FieldMap, MapFrame, Scale, Segment, Shore, shores_of};

use crate::output::write_atomic;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font as "sans-serif" (once).
fn ensure_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // the font is the one in the repository: it parses (tested)
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A figure that draws itself on any plotters backend.
pub trait Figure {
    /// Size in pixels (the SVG's user units).
    fn size(&self) -> (u32, u32);
    /// Draws on `root` (white already filled).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

pub(crate) fn err<E: std::fmt::Display>(e: E) -> std::io::Error {
    std::io::Error::other(format!("plotting: {e}"))
}

/// Maps a drawing error to a message.
pub(crate) fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The figure as SVG text.
pub fn render_svg<F: Figure>(fig: &F) -> std::io::Result<String> {
    ensure_font();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(buf)
}

/// The figure as a PNG file (RGB, 8 bits), drawn with the embedded font.
pub fn render_png<F: Figure>(fig: &F) -> std::io::Result<Vec<u8>> {
    ensure_font();
    let (w, h) = fig.size();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let font = ab_glyph::FontRef::try_from_slice(FONT).map_err(err)?;
        let backend = bitmap::Png {
            inner: BitMapBackend::with_buffer(&mut rgb, (w, h)),
            font,
        };
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root).map_err(err)?;
        root.present().map_err(err)?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(err)?;
        wr.write_image_data(&rgb).map_err(err)?;
    }
    Ok(out)
}

/// Writes the figure to `path` (SVG) and beside it with the extension `.png`.
pub fn save<F: Figure>(fig: &F, path: &Path) -> std::io::Result<()> {
    let svg = render_svg(fig)?;
    let png = render_png(fig)?;
    write_atomic(path, svg.as_bytes())?;
    write_atomic(&path.with_extension("png"), &png)
}

/// Base font sizes (px): title, axis descriptions, tick labels, legend and notes.
pub(crate) const TITLE_PX: u32 = 22;
pub(crate) const DESC_PX: u32 = 18;
pub(crate) const TICK_PX: u32 = 16;
pub(crate) const TEXT_PX: u32 = 15;

pub(crate) fn font(px: u32) -> TextStyle<'static> {
    ("sans-serif", px as f64).into_font().color(&BLACK)
}

/// Width (px) of `text` in the embedded font at `px` (an estimate from its layout box).
pub(crate) fn text_width(text: &str, px: u32) -> u32 {
    ensure_font();
    match ("sans-serif", px as f64).into_font().box_size(text) {
        Ok((w, _)) => w,
        Err(_) => (text.chars().count() as f64 * px as f64 * 0.6) as u32,
    }
}

/// A tick label for `v` on an axis spanning `span`: as many decimals as the span needs (at most
/// 12), trailing zeros and a trailing point removed, `-0` written as `0`, a true minus sign
/// (U+2212); exponent form (`2.5e6`) beyond 1e6 and below 1e-3 in magnitude.
pub fn tick_label(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let span = if span.is_finite() && span > 0.0 {
        span
    } else {
        v.abs().max(1.0)
    };
    // zero within the span's resolution
    if v.abs() < 1e-9 * span {
        return "0".into();
    }
    let a = v.abs();
    let s = if !(1e-3..1e6).contains(&a) {
        let s = format!("{:.3e}", a);
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    } else {
        let d = ((-span.log10()).ceil() as i64 + 3).clamp(0, 12) as usize;
        let s = format!("{a:.d$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if s == "0" || v > 0.0 {
        s
    } else {
        format!("\u{2212}{s}")
    }
}

/// Largest axis bound magnitude (in the plotted unit) and smallest span a figure accepts.
const MAX_AXIS: f64 = 1e100;
const MIN_SPAN: f64 = 1e-100;

/// Checks that an axis range `(a, b)` can be drawn: finite bounds within `MAX_AXIS` in magnitude
/// (positive on a log axis), `a < b`, a span of at least `MIN_SPAN` and 1e-9 of the bounds' magnitude
/// (1e-6 decades on a log axis). Tick placement on ranges outside these (infinite, enormous, or so
/// narrow that a tick step does not move a bound) would not terminate or would draw nothing useful.
pub(crate) fn check_range(axis: &str, (a, b): (f64, f64), log: bool) -> std::io::Result<()> {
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

/// The range of `vals` with a 5 % margin (a decade's 5 % on a log axis).
pub(crate) fn data_range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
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
    ramp(&V, t)
}

/// Diverging colour map (blue, white, red; ColorBrewer RdBu) for `t` in [0, 1], white at 0.5.
pub fn diverging(t: f64) -> RGBColor {
    const V: [(u8, u8, u8); 9] = [
        (33, 102, 172),
        (67, 147, 195),
        (146, 197, 222),
        (209, 229, 240),
        (247, 247, 247),
        (253, 219, 199),
        (244, 165, 130),
        (214, 96, 77),
        (178, 24, 43),
    ];
    ramp(&V, t)
}

/// Sequential colour map from pale yellow to dark red (ColorBrewer YlOrRd) for `t` in [0, 1]:
/// small values light, for marks on a light background (the lead map).
pub fn heat(t: f64) -> RGBColor {
    const V: [(u8, u8, u8); 8] = [
        (254, 227, 145),
        (254, 196, 79),
        (254, 153, 41),
        (236, 112, 20),
        (204, 76, 2),
        (178, 24, 43),
        (140, 10, 40),
        (90, 0, 30),
    ];
    ramp(&V, t)
}

fn ramp(v: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (v.len() - 1) as f64;
    let i = (x.floor() as usize).min(v.len() - 2);
    let f = x - i as f64;
    let l = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    RGBColor(
        l(v[i].0, v[i + 1].0),
        l(v[i].1, v[i + 1].1),
        l(v[i].2, v[i + 1].2),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_parses() {
        assert!(plotters::style::register_font("test-font", FontStyle::Normal, FONT).is_ok());
        assert!(text_width("sigma", 16) > 20);
    }

    #[test]
    fn tick_labels_have_no_trailing_zero_no_negative_zero() {
        assert_eq!(tick_label(0.0, 1500.0), "0");
        assert_eq!(tick_label(-0.0, 1.0), "0");
        assert_eq!(tick_label(-1e-17, 0.2), "0");
        assert_eq!(tick_label(-500.0, 1500.0), "\u{2212}500");
        assert_eq!(tick_label(0.15000000000000002, 0.2), "0.15");
        assert_eq!(tick_label(0.1, 0.2), "0.1");
        assert_eq!(tick_label(250.0, 300.0), "250");
        assert_eq!(tick_label(5e-4, 2e-3), "5e-4");
        assert_eq!(tick_label(2.5e6, 1e7), "2.5e6");
        assert_eq!(tick_label(1.25, 10.0), "1.25");
    }

    #[test]
    fn colour_maps_end_where_they_should() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(diverging(0.5), RGBColor(247, 247, 247));
        let pieces = clip_polyline(&[(-1.0, 0.5), (2.0, 0.5), (2.0, 3.0)], (0.0, 1.0, 0.0, 1.0));
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
    }
}
