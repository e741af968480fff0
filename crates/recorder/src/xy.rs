//! The X-Y plotter: one variable against another (e.g. drift against
//! bending moment), as the study's flat-bed plotter drew cross-plots from
//! several runs on one sheet.
//!
//! It sits after the simulation run and before the CLI, and takes plain
//! point lists; which run produced which curve is the caller's business.

use std::path::Path;

use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;
use plotters_backend::BackendCoord;
use plotters_backend::DrawingErrorKind;

use crate::draw::{
    encode_png_in_place, fill_rect, fit_label, line, pen, plot_err, put_text, put_text_mid,
    render_rgb, text_width, Canvas, INK,
};
use crate::font::FAMILY;
use crate::scale::fmt_num;
use crate::{write_atomic, RecorderError};

/// One curve on the plot; NaN coordinates lift the pen.
#[derive(Debug, Clone, Copy)]
pub struct Curve<'a> {
    pub label: &'a str,
    pub points: &'a [(f64, f64)],
}

#[derive(Debug, Clone)]
pub struct XyPlot<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub curves: Vec<Curve<'a>>,
}

/// One panel of a stacked sheet: its own y axis (label, units, range) over
/// the sheet's common x axis.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    pub y_label: &'a str,
    pub curves: Vec<Curve<'a>>,
}

/// Panels stacked over one x axis, top to bottom: several outputs of one
/// trade study, each in its own physical units, read against the same
/// parameter as the lanes of a strip chart are read against time.
#[derive(Debug, Clone)]
pub struct XyPanels<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub panels: Vec<Panel<'a>>,
}

/// A pixel rectangle on the canvas, `x0..x1` by `y0..y1` (ends exclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Rect {
    /// True when the two share a pixel.
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// True when every pixel of `self` is in `o`.
    pub fn inside(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }
}

/// Where a sheet's parts were drawn, so tests (and callers) can check the
/// geometry: nothing of the legend or title on the data.
#[derive(Debug, Clone, PartialEq)]
pub struct XyLayout {
    pub canvas: Rect,
    /// The title's lines, as laid out (their measured widths, one line
    /// height each).
    pub title: Rect,
    /// Each panel's data box (the plotting area inside its axes), top first.
    pub data: Vec<Rect>,
    /// Each panel with its axes: the data box, tick labels and captions.
    pub panels: Vec<Rect>,
    /// Each panel's axis ranges `((x0, x1), (y0, y1))`, in data units.
    pub ranges: Vec<((f64, f64), (f64, f64))>,
    /// The legend box, below the data.
    pub legend: Rect,
}

impl XyLayout {
    /// The pixel where `(x, y)` of panel `panel` is drawn.
    pub fn pixel(&self, panel: usize, (x, y): (f64, f64)) -> (i32, i32) {
        let d = self.data[panel];
        let ((x0, x1), (y0, y1)) = self.ranges[panel];
        let px = d.x0 as f64 + (x - x0) / (x1 - x0) * (d.x1 - d.x0 - 1) as f64;
        let py = d.y0 as f64 + (y1 - y) / (y1 - y0) * (d.y1 - d.y0 - 1) as f64;
        (px.round() as i32, py.round() as i32)
    }
}

/// Default X-Y plot size in pixels.
pub const XY_SIZE: (u32, u32) = (1100, 800);

const PAGE: RGBColor = RGBColor(253, 252, 248);
/// Blank pixels left and right of the title.
const TITLE_MARGIN: i32 = 16;
const GRID_MINOR: RGBColor = RGBColor(232, 230, 222);
const GRID_MAJOR: RGBColor = RGBColor(196, 192, 180);

/// Markers are spaced to about this many per curve: enough to tell curves
/// apart where they cross, few enough not to hide the line.
const MARKERS_PER_CURVE: usize = 24;

/// Legend text size and the height of one legend row.
const LEGEND_FONT: f64 = 15.0;
const LEGEND_ROW: i32 = 24;
/// The pen sample (line and marker) before each legend label.
const LEGEND_SAMPLE: i32 = 28;

/// Writes the plot as a PNG at [`XY_SIZE`].
pub fn write_xy_plot(path: &Path, plot: &XyPlot) -> Result<(), RecorderError> {
    write_xy_panels(path, &one_panel(plot))
}

/// Writes stacked panels as a PNG: [`XY_SIZE`] wide, 800 px high for one
/// panel and 300 px more for each further one.
pub fn write_xy_panels(path: &Path, plot: &XyPanels) -> Result<(), RecorderError> {
    let (w, h) = panels_size(plot);
    let (mut rgb, _) = render_xy_panels(plot, w, h).map_err(|e| e.at_path(path))?;
    let png = encode_png_in_place(&mut rgb, w, h).map_err(|e| e.at_path(path))?;
    write_atomic(path, &png)
}

/// The size [`write_xy_panels`] draws `plot` at.
pub fn panels_size(plot: &XyPanels) -> (u32, u32) {
    let extra = plot.panels.len().saturating_sub(1) as u32 * 300;
    (XY_SIZE.0, XY_SIZE.1 + extra)
}

/// Renders the plot into a packed RGB8 buffer of `width * height * 3` bytes.
pub fn render_xy_plot_rgb(
    plot: &XyPlot,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, RecorderError> {
    Ok(render_xy_panels(&one_panel(plot), width, height)?.0)
}

/// Renders the plot and says where its parts went.
pub fn render_xy_plot_layout(
    plot: &XyPlot,
    width: u32,
    height: u32,
) -> Result<(Vec<u8>, XyLayout), RecorderError> {
    render_xy_panels(&one_panel(plot), width, height)
}

fn one_panel<'a>(plot: &XyPlot<'a>) -> XyPanels<'a> {
    XyPanels {
        title: plot.title,
        x_label: plot.x_label,
        panels: vec![Panel {
            y_label: plot.y_label,
            curves: plot.curves.clone(),
        }],
    }
}

fn finite<'a>(curves: &'a [Curve<'a>]) -> impl Iterator<Item = &'a (f64, f64)> + 'a {
    curves
        .iter()
        .flat_map(|c| c.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// Renders stacked panels into an RGB8 buffer and says where their parts
/// went.
pub fn render_xy_panels(
    plot: &XyPanels,
    width: u32,
    height: u32,
) -> Result<(Vec<u8>, XyLayout), RecorderError> {
    if plot.panels.is_empty() || plot.panels.iter().all(|p| p.curves.is_empty()) {
        return Err(RecorderError::Empty {
            what: "curves".into(),
        });
    }
    if plot
        .panels
        .iter()
        .any(|p| finite(&p.curves).next().is_none())
    {
        return Err(RecorderError::Empty {
            what: "points (no finite x-y pair in any curve)".into(),
        });
    }
    let xs: Vec<f64> = plot
        .panels
        .iter()
        .flat_map(|p| finite(&p.curves).map(|q| q.0))
        .collect();
    let xr = padded_range(&xs);
    let yrs: Vec<(f64, f64)> = plot
        .panels
        .iter()
        .map(|p| padded_range(&finite(&p.curves).map(|q| q.1).collect::<Vec<_>>()))
        .collect();
    let mut layout = None;
    let rgb = render_rgb(width, height, |area| {
        layout = Some(draw_panels(area, plot, xr, &yrs)?);
        Ok(())
    })?;
    Ok((rgb, layout.expect("drawn")))
}

/// Data extent plus 5 % so no point sits on the frame.
fn padded_range(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = hi - lo;
    if span > 0.0 {
        (lo - span * 0.05, hi + span * 0.05)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - pad, hi + pad)
    }
}

/// `v` as a tick label sees it: zero when it is rounding noise on an axis
/// spanning `span`.
fn snap(v: f64, span: f64) -> f64 {
    if v.abs() <= 1e-9 * span.abs() {
        0.0
    } else {
        v
    }
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&INK)
}

/// The legend's entries laid out in columns of equal width across the
/// sheet: how many columns, and the box's height.
fn legend_grid(area: &Canvas, labels: &[String], room: i32) -> Result<(usize, i32), RecorderError> {
    let mut widest = 0;
    for l in labels {
        widest = widest.max(text_width(area, l, LEGEND_FONT)?);
    }
    let cell = LEGEND_SAMPLE + 10 + widest + 24;
    let cols = ((room - 16) / cell.max(1)).clamp(1, labels.len().max(1) as i32) as usize;
    let rows = labels.len().div_ceil(cols) as i32;
    Ok((cols, rows * LEGEND_ROW + 12))
}

fn draw_panels(
    area: &Canvas,
    plot: &XyPanels,
    (x0, x1): (f64, f64),
    yrs: &[(f64, f64)],
) -> Result<XyLayout, RecorderError> {
    area.fill(&PAGE).map_err(plot_err)?;
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    // The title fits the sheet: one line, smaller if need be, else two
    // smaller lines in the same band, and only then cut with an ellipsis.
    let room = w - 2 * TITLE_MARGIN;
    let (mut lines, mut size) = fit_label(area, plot.title, room, 26.0, 18.0, false)?;
    if lines[0].ends_with('…') && !plot.title.ends_with('…') {
        (lines, size) = fit_label(area, plot.title, room, 20.0, 12.0, true)?;
    }
    let step = size * 1.2;
    let top = if lines.len() == 1 { 16.0 } else { 6.0 };
    let mut title = Rect {
        x0: w / 2,
        y0: top as i32,
        x1: w / 2,
        y1: (top + step * lines.len() as f64).ceil() as i32,
    };
    for (i, l) in lines.iter().enumerate() {
        let tw = text_width(area, l, size)?;
        title.x0 = title.x0.min(w / 2 - tw / 2);
        title.x1 = title.x1.max(w / 2 - tw / 2 + tw);
        put_text(
            area,
            l,
            w / 2,
            top + i as f64 * step,
            size,
            &INK,
            HPos::Center,
        )?;
    }

    // The legend goes in a band of its own under the axes, so it can never
    // hide a point (inside the data box it covered a sweep's last points).
    let mut labels: Vec<String> = Vec::new();
    for p in &plot.panels {
        labels.extend(p.curves.iter().map(|c| c.label.to_string()));
    }
    let (cols, legend_h) = legend_grid(area, &labels, w - 2 * TITLE_MARGIN)?;
    let legend_top = h - 12 - legend_h;
    // plotters' margin order: top, bottom, left, right.
    let body = area.margin(56, 12 + legend_h + 8, 16, 28);

    let n = plot.panels.len();
    let parts = body.split_evenly((n, 1));
    let mut data = Vec::with_capacity(n);
    let mut boxes = Vec::with_capacity(n);
    let mut ranges = Vec::with_capacity(n);
    let mut pen_no = 0;
    for (k, (panel, part)) in plot.panels.iter().zip(&parts).enumerate() {
        let (y0, y1) = yrs[k];
        let bottom = k + 1 == n;
        let mut chart = ChartBuilder::on(part)
            .x_label_area_size(if bottom { 62 } else { 34 })
            .y_label_area_size(96)
            .margin_bottom(if bottom { 0 } else { 8 })
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_labels(12)
            .y_labels(if n > 1 { 8 } else { 10 })
            .x_desc(if bottom { plot.x_label } else { "" })
            .y_desc(panel.y_label)
            .axis_desc_style(font(18.0))
            .label_style(font(14.0))
            // A tick at zero computed as 1e-17 is zero on the paper.
            .x_label_formatter(&|v| fmt_num(snap(*v, x1 - x0)))
            .y_label_formatter(&|v| fmt_num(snap(*v, y1 - y0)))
            .bold_line_style(GRID_MAJOR)
            .light_line_style(GRID_MINOR)
            .axis_style(ShapeStyle::from(&INK).stroke_width(1))
            .draw()
            .map_err(plot_err)?;
        let (xp, yp) = chart.plotting_area().get_pixel_range();
        data.push(Rect {
            x0: xp.start,
            y0: yp.start,
            x1: xp.end,
            y1: yp.end,
        });
        ranges.push(((x0, x1), (y0, y1)));
        let (xa, ya) = part.get_pixel_range();
        boxes.push(Rect {
            x0: xa.start,
            y0: ya.start,
            x1: xa.end,
            y1: ya.end,
        });

        // A zero axis when the data straddles it: drift and moment change sign
        // and the crossing is what the eye looks for.
        let zero = ShapeStyle::from(&RGBColor(120, 120, 110)).stroke_width(1);
        if x0 < 0.0 && x1 > 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, y0), (0.0, y1)],
                    zero,
                )))
                .map_err(plot_err)?;
        }
        if y0 < 0.0 && y1 > 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x0, 0.0), (x1, 0.0)],
                    zero,
                )))
                .map_err(plot_err)?;
        }

        for curve in &panel.curves {
            let i = pen_no;
            pen_no += 1;
            let ink = pen(i);
            let line_style = ShapeStyle::from(&ink).stroke_width(2);
            let segs = segments(curve.points);
            chart
                .draw_series(segs.into_iter().map(|s| PathElement::new(s, line_style)))
                .map_err(plot_err)?;
            let pts: Vec<(f64, f64)> = curve
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let stride = pts.len().div_ceil(MARKERS_PER_CURVE).max(1);
            chart
                .draw_series(pts.iter().step_by(stride).map(|&p| marker(p, i, ink)))
                .map_err(plot_err)?;
        }
    }

    let legend = Rect {
        x0: TITLE_MARGIN,
        y0: legend_top,
        x1: w - TITLE_MARGIN,
        y1: legend_top + legend_h,
    };
    draw_legend(area, &labels, cols, legend)?;
    Ok(XyLayout {
        canvas: Rect {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        },
        title,
        data,
        panels: boxes,
        ranges,
        legend,
    })
}

/// The legend box: a pen sample (line and marker) and the label of each
/// curve, in rows of `cols` entries, in pen order.
fn draw_legend(
    area: &Canvas,
    labels: &[String],
    cols: usize,
    b: Rect,
) -> Result<(), RecorderError> {
    fill_rect(area, (b.x0, b.y0), (b.x1 - 1, b.y1 - 1), &WHITE)?;
    let edge = ShapeStyle::from(&INK).stroke_width(1);
    area.draw(&Rectangle::new([(b.x0, b.y0), (b.x1 - 1, b.y1 - 1)], edge))
        .map_err(plot_err)?;
    let cell = (b.x1 - b.x0 - 16) / cols as i32;
    for (i, l) in labels.iter().enumerate() {
        let (r, c) = ((i / cols) as i32, (i % cols) as i32);
        let x = b.x0 + 12 + c * cell;
        let y = b.y0 + 6 + r * LEGEND_ROW + LEGEND_ROW / 2;
        let ink = pen(i);
        line(area, (x, y), (x + LEGEND_SAMPLE, y), &ink, 2)?;
        area.draw(&marker((x + LEGEND_SAMPLE / 2, y), i, ink))
            .map_err(plot_err)?;
        put_text_mid(
            area,
            l,
            x + LEGEND_SAMPLE + 10,
            y as f64,
            LEGEND_FONT,
            &INK,
            HPos::Left,
        )?;
    }
    Ok(())
}

/// Marker shapes alternate between curves as well as colours, so curves stay
/// distinguishable on a monochrome printout. A custom element because the
/// shape differs per curve and plotters' shape types are all distinct.
struct Marker<C> {
    at: C,
    shape: usize,
    ink: RGBColor,
}

fn marker<C>(at: C, curve: usize, ink: RGBColor) -> Marker<C> {
    Marker {
        at,
        shape: curve % 3,
        ink,
    }
}

impl<'a, C: 'a> PointCollection<'a, C> for &'a Marker<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for Marker<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        match self.shape {
            0 => backend.draw_circle((x, y), 4, &self.ink, true),
            1 => backend.draw_rect((x - 4, y - 4), (x + 4, y + 4), &self.ink, true),
            _ => backend.fill_polygon(vec![(x, y - 5), (x + 5, y + 4), (x - 5, y + 4)], &self.ink),
        }
    }
}

/// Splits a curve at non-finite points so gaps stay gaps.
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|s| !s.is_empty())
        .map(<[(f64, f64)]>::to_vec)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_with_legend_and_gaps() {
        let a: Vec<(f64, f64)> = (0..100)
            .map(|i| {
                let t = i as f64 * 0.1;
                if i == 50 {
                    (f64::NAN, 0.0)
                } else {
                    (t, t.sin())
                }
            })
            .collect();
        let b = [(0.0, -1.0), (10.0, 1.0)];
        let plot = XyPlot {
            title: "x-y",
            x_label: "x",
            y_label: "y",
            curves: vec![
                Curve {
                    label: "sine",
                    points: &a,
                },
                Curve {
                    label: "line",
                    points: &b,
                },
            ],
        };
        let buf = render_xy_plot_rgb(&plot, 800, 600).unwrap();
        assert_eq!(buf.len(), 800 * 600 * 3);
        let p = pen(0);
        let inked = buf
            .chunks(3)
            .filter(|c| c[0] == p.0 && c[1] == p.1 && c[2] == p.2)
            .count();
        assert!(inked > 300);
    }

    #[test]
    fn a_long_title_stays_inside_the_sheet() {
        let a: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64, (i as f64 * 0.1).sin()))
            .collect();
        let long = "ER-1193 Figure 16: Saturn V at t = 80 s, response to the L = 304 filtered 10 x unit impulse (Figure 5)";
        for title in [long, "short"] {
            let plot = XyPlot {
                title,
                x_label: "x",
                y_label: "y",
                curves: vec![Curve {
                    label: "sine",
                    points: &a,
                }],
            };
            let (w, h) = XY_SIZE;
            let buf = render_xy_plot_rgb(&plot, w, h).unwrap();
            let px = |x: u32, y: u32| {
                let i = 3 * (y * w + x) as usize;
                (buf[i], buf[i + 1], buf[i + 2])
            };
            let page = (PAGE.0, PAGE.1, PAGE.2);
            // The title band (above the plot's margin): ink in it, none at its edges.
            let band = 0..56;
            let inked = |x: u32| band.clone().any(|y| px(x, y) != page);
            let cols: Vec<u32> = (0..w).filter(|&x| inked(x)).collect();
            assert!(!cols.is_empty(), "{title}: no title drawn");
            let (first, last) = (cols[0], *cols.last().unwrap());
            assert!(
                first >= TITLE_MARGIN as u32 / 2 && last < w - TITLE_MARGIN as u32 / 2,
                "{title}: title ink spans x = {first}..{last} of {w}: cut at an edge"
            );
            if title == long {
                assert!(
                    last - first > w / 2,
                    "the long title uses the width: {first}..{last}"
                );
            }
        }
    }

    /// A trade study's curves end at the top right, where the old legend
    /// (inside the data box, upper right) hid their last points.
    type Points = Vec<(f64, f64)>;

    fn sweep_like() -> (Points, Points) {
        let a = (0..6)
            .map(|i| (0.016 + 0.0054 * i as f64, 1.0e7 * (1.0 + i as f64)))
            .collect();
        let b = (0..6)
            .map(|i| (0.016 + 0.0054 * i as f64, 0.9e7 * (1.0 + i as f64)))
            .collect();
        (a, b)
    }

    fn ink_near(buf: &[u8], w: u32, (x, y): (i32, i32), ink: RGBColor) -> bool {
        (-3..=3).any(|dx| {
            (-3..=3).any(|dy| {
                let i = 3 * ((y + dy) as u32 * w + (x + dx) as u32) as usize;
                (buf[i], buf[i + 1], buf[i + 2]) == (ink.0, ink.1, ink.2)
            })
        })
    }

    #[test]
    fn the_legend_is_outside_the_data_and_the_last_points_show() {
        let (a, b) = sweep_like();
        let long = "3σ BM (N·m) for a label long enough to need the room of two";
        let plot = XyPlot {
            title: "3σ against g2 — ER-1193 Figure 16",
            x_label: "g2",
            y_label: "3σ",
            curves: vec![
                Curve {
                    label: long,
                    points: &a,
                },
                Curve {
                    label: "3σ Yd (m/s)",
                    points: &b,
                },
            ],
        };
        let (w, h) = XY_SIZE;
        let (buf, l) = render_xy_plot_layout(&plot, w, h).unwrap();
        assert_eq!(l.data.len(), 1);
        assert!(!l.legend.intersects(&l.data[0]), "{l:?}");
        assert!(l.legend.inside(&l.canvas), "{l:?}");
        assert!(l.title.inside(&l.canvas), "{l:?}");
        assert!(!l.title.intersects(&l.data[0]) && !l.title.intersects(&l.legend));
        assert!(
            l.legend.y0 >= l.panels[0].y1,
            "the legend is below the axes: {l:?}"
        );
        assert!(l.data[0].inside(&l.panels[0]));
        // The x axis caption is drawn, and not under the legend.
        let band = l.data[0].y1 + 24..l.panels[0].y1;
        let caption = band.clone().any(|y| {
            (l.data[0].x0..l.data[0].x1).any(|x| {
                let i = 3 * (y as u32 * w + x as u32) as usize;
                (buf[i], buf[i + 1], buf[i + 2]) == (INK.0, INK.1, INK.2)
            })
        });
        assert!(caption, "no x caption in rows {band:?}");
        // Each curve's last point is in ink of its own pen.
        for (i, c) in plot.curves.iter().enumerate() {
            let last = *c.points.last().unwrap();
            let px = l.pixel(0, last);
            assert!(
                ink_near(&buf, w, px, pen(i)),
                "curve {i}'s last point {last:?} at {px:?}"
            );
        }
    }

    #[test]
    fn stacked_panels_keep_their_own_axes() {
        let (a, _) = sweep_like();
        let b: Vec<(f64, f64)> = a.iter().map(|&(x, y)| (x, y * 1e-7)).collect();
        let plot = XyPanels {
            title: "3σ against g2",
            x_label: "g2",
            panels: vec![
                Panel {
                    y_label: "3σ BM (N·m)",
                    curves: vec![Curve {
                        label: "3σ BM (N·m)",
                        points: &a,
                    }],
                },
                Panel {
                    y_label: "3σ Yd (m/s)",
                    curves: vec![Curve {
                        label: "3σ Yd (m/s)",
                        points: &b,
                    }],
                },
            ],
        };
        let (w, h) = panels_size(&plot);
        let (buf, l) = render_xy_panels(&plot, w, h).unwrap();
        assert_eq!(l.data.len(), 2);
        let (top, bottom) = (l.data[0], l.data[1]);
        assert!(top.y1 <= bottom.y0, "stacked, not overlapping: {l:?}");
        assert_eq!((top.x0, top.x1), (bottom.x0, bottom.x1), "one x axis");
        assert_eq!(l.ranges[0].0, l.ranges[1].0);
        // Each y range is its own output's, in its own units (no ÷ its largest value).
        assert!(
            l.ranges[0].1 .1 > 5e7 && l.ranges[1].1 .1 < 10.0,
            "{:?}",
            l.ranges
        );
        for (d, p) in l.data.iter().zip(&l.panels) {
            assert!(!l.legend.intersects(p) && !l.title.intersects(d));
        }
        assert!(l.legend.inside(&l.canvas) && l.title.inside(&l.canvas));
        for (k, p) in plot.panels.iter().enumerate() {
            let last = *p.curves[0].points.last().unwrap();
            assert!(ink_near(&buf, w, l.pixel(k, last), pen(k)), "panel {k}");
        }
    }

    #[test]
    fn nan_splits_segments() {
        let s = segments(&[(0.0, 0.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].len(), 2);
    }

    #[test]
    fn empty_plots_are_rejected() {
        let plot = XyPlot {
            title: "",
            x_label: "",
            y_label: "",
            curves: vec![],
        };
        assert!(matches!(
            render_xy_plot_rgb(&plot, 800, 600),
            Err(RecorderError::Empty { what }) if what == "curves"
        ));
        let nan = [(f64::NAN, 1.0)];
        let plot = XyPlot {
            curves: vec![Curve {
                label: "nan",
                points: &nan,
            }],
            ..plot
        };
        assert!(matches!(
            render_xy_plot_rgb(&plot, 800, 600),
            Err(RecorderError::Empty { .. })
        ));
    }
}
