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

use crate::draw::{encode_png, fit_label, pen, plot_err, put_text, render_rgb, Canvas, INK};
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

/// Writes the plot as a PNG at [`XY_SIZE`].
pub fn write_xy_plot(path: &Path, plot: &XyPlot) -> Result<(), RecorderError> {
    let (w, h) = XY_SIZE;
    let rgb = render_xy_plot_rgb(plot, w, h).map_err(|e| e.at_path(path))?;
    let png = encode_png(&rgb, w, h).map_err(|e| e.at_path(path))?;
    write_atomic(path, &png)
}

/// Renders the plot into a packed RGB8 buffer of `width * height * 3` bytes.
pub fn render_xy_plot_rgb(
    plot: &XyPlot,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, RecorderError> {
    if plot.curves.is_empty() {
        return Err(RecorderError::Empty {
            what: "curves".into(),
        });
    }
    let finite = || {
        plot.curves
            .iter()
            .flat_map(|c| c.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    };
    if finite().next().is_none() {
        return Err(RecorderError::Empty {
            what: "points (no finite x-y pair in any curve)".into(),
        });
    }
    let (xs, ys): (Vec<f64>, Vec<f64>) = finite().copied().unzip();
    let xr = padded_range(&xs);
    let yr = padded_range(&ys);
    render_rgb(width, height, |area| draw_plot(area, plot, xr, yr))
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

fn draw_plot(
    area: &Canvas,
    plot: &XyPlot,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(), RecorderError> {
    area.fill(&PAGE).map_err(plot_err)?;
    let (w, _) = area.dim_in_pixel();
    // The title fits the sheet: one line, smaller if need be, else two
    // smaller lines in the same band, and only then cut with an ellipsis.
    let room = w as i32 - 2 * TITLE_MARGIN;
    let (mut lines, mut size) = fit_label(area, plot.title, room, 26.0, 18.0, false)?;
    if lines[0].ends_with('…') && !plot.title.ends_with('…') {
        (lines, size) = fit_label(area, plot.title, room, 20.0, 12.0, true)?;
    }
    let step = size * 1.2;
    let top = if lines.len() == 1 { 16.0 } else { 6.0 };
    for (i, l) in lines.iter().enumerate() {
        put_text(
            area,
            l,
            w as i32 / 2,
            top + i as f64 * step,
            size,
            &INK,
            HPos::Center,
        )?;
    }
    let body = area.margin(56, 16, 16, 28);

    let mut chart = ChartBuilder::on(&body)
        .x_label_area_size(62)
        .y_label_area_size(96)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_labels(12)
        .y_labels(10)
        .x_desc(plot.x_label)
        .y_desc(plot.y_label)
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

    for (i, curve) in plot.curves.iter().enumerate() {
        let ink = pen(i);
        let line_style = ShapeStyle::from(&ink).stroke_width(2);
        let segs = segments(curve.points);
        chart
            .draw_series(segs.into_iter().map(|s| PathElement::new(s, line_style)))
            .map_err(plot_err)?
            .label(curve.label)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(
                        vec![(0, 0), (28, 0)],
                        ShapeStyle::from(&ink).stroke_width(2),
                    )
                    + marker((14, 0), i, ink)
            });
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

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(12)
        .legend_area_size(40)
        .label_font(font(15.0))
        .background_style(WHITE.mix(0.92))
        .border_style(INK)
        .draw()
        .map_err(plot_err)?;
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
