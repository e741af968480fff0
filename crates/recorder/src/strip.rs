//! The strip-chart recorder: draws sampled traces the way a 1960s
//! multi-channel pen recorder (Brush, Sanborn) put them on paper, one lane
//! per channel on ruled chart paper with the time base running left to right.
//!
//! It sits after the simulation run and before the CLI: it receives plain
//! arrays in physical units and knows nothing about patches or amplifiers.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use crate::draw::{
    cap_height, encode_png_in_place, fill_rect, fit_label, line, pen, plot_err, put_text,
    put_text_mid, render_rgb, text_width, Canvas, ALARM_RED, INK, INK_SOFT,
};
use crate::scale::{fmt_num, fmt_tick, minor_count, nice_step, ticks};
use crate::{write_atomic, RecorderError};

/// One recorder channel: a pen and its lane.
#[derive(Debug, Clone, Copy)]
pub struct Channel<'a> {
    pub label: &'a str,
    pub units: &'a str,
    /// Samples in physical units, one per entry of [`StripChart::time`].
    pub values: &'a [f64],
    /// Physical value at the lane's edge; the lane spans ±`full_scale`, as a
    /// recorder's attenuator was set so the largest expected swing just fits.
    pub full_scale: f64,
    /// Physical units per chart division; `None` gives `full_scale / 5`.
    pub per_division: Option<f64>,
}

impl Channel<'_> {
    /// Units per major division as drawn.
    pub fn division(&self) -> f64 {
        self.per_division.unwrap_or(self.full_scale / 5.0)
    }
}

/// A complete chart: a common time base and its stacked channels.
#[derive(Debug, Clone)]
pub struct StripChart<'a> {
    pub title: &'a str,
    pub subtitle: Option<&'a str>,
    pub time: &'a [f64],
    /// Axis caption, e.g. "time, s".
    pub time_label: &'a str,
    pub channels: Vec<Channel<'a>>,
}

/// Default image width in pixels.
pub const STRIP_WIDTH: u32 = 1400;
/// Default height of one lane (including its gutter) in pixels.
pub const LANE_HEIGHT: u32 = 220;

const LEFT_MARGIN: i32 = 260;
const RIGHT_MARGIN: i32 = 34;
const BOTTOM_MARGIN: i32 = 66;
/// Space between lanes; it also carries the "OVER" tags, outside the paper
/// so they can never hide a trace.
const LANE_GAP: f64 = 20.0;

fn top_margin(chart: &StripChart) -> i32 {
    if chart.subtitle.is_some() {
        86
    } else {
        62
    }
}

impl StripChart<'_> {
    /// Image size used by [`write_strip_chart`]: 1400 px wide, 220 px per lane
    /// plus room for the title and the time axis.
    pub fn default_size(&self) -> (u32, u32) {
        let lanes = self.channels.len().max(1) as u32;
        (
            STRIP_WIDTH,
            top_margin(self) as u32 + lanes * LANE_HEIGHT + BOTTOM_MARGIN as u32,
        )
    }
}

// Chart-paper colours: cream stock with a sepia ruling, as on the orange-grid
// paper many recorders used; light enough that every pen ink stands out.
const PAGE: RGBColor = RGBColor(247, 246, 242);
const PAPER: RGBColor = RGBColor(254, 250, 236);
const GRID_MINOR: RGBColor = RGBColor(240, 222, 200);
const GRID_MAJOR: RGBColor = RGBColor(216, 170, 130);
const GRID_ZERO: RGBColor = RGBColor(160, 100, 60);
const LANE_EDGE: RGBColor = RGBColor(150, 105, 70);

/// Writes the chart as a PNG at its default size.
pub fn write_strip_chart(path: &Path, chart: &StripChart) -> Result<(), RecorderError> {
    let (w, h) = chart.default_size();
    anacomp_guard::Budget::current()
        .memory(
            w as f64 * h as f64 * 6.0,
            format!(
                "a strip chart of {} channels ({w} × {h} pixels)",
                chart.channels.len()
            ),
        )
        .map_err(|e| e.hint("record fewer channels (a recorder: section) or skip the chart"))?;
    let mut rgb = render_strip_chart_rgb(chart, w, h).map_err(|e| e.at_path(path))?;
    let png = encode_png_in_place(&mut rgb, w, h).map_err(|e| e.at_path(path))?;
    write_atomic(path, &png)
}

/// Renders the chart into a packed RGB8 buffer of `width * height * 3` bytes.
pub fn render_strip_chart_rgb(
    chart: &StripChart,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, RecorderError> {
    validate(chart)?;
    let layout = Layout::new(chart, width, height)?;
    render_rgb(width, height, |area| draw_chart(area, chart, &layout))
}

fn validate(chart: &StripChart) -> Result<(), RecorderError> {
    if chart.time.is_empty() {
        return Err(RecorderError::Empty {
            what: "time".into(),
        });
    }
    if chart.channels.is_empty() {
        return Err(RecorderError::Empty {
            what: "channels".into(),
        });
    }
    if !chart.time.iter().any(|t| t.is_finite()) {
        return Err(RecorderError::Empty {
            what: "time (no finite samples)".into(),
        });
    }
    for ch in &chart.channels {
        if ch.values.len() != chart.time.len() {
            return Err(RecorderError::LengthMismatch {
                channel: ch.label.to_string(),
                expected: chart.time.len(),
                got: ch.values.len(),
            });
        }
        if !(ch.full_scale.is_finite() && ch.full_scale > 0.0) {
            return Err(RecorderError::InvalidScale {
                channel: ch.label.to_string(),
                message: format!("full scale {} must be positive and finite", ch.full_scale),
            });
        }
        let d = ch.division();
        if !(d.is_finite() && d > 0.0) {
            return Err(RecorderError::InvalidScale {
                channel: ch.label.to_string(),
                message: format!("{d} units per division must be positive and finite"),
            });
        }
    }
    Ok(())
}

/// Pixel geometry of a chart, shared by drawing and the tests.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    width: i32,
    height: i32,
    pub(crate) left: i32,
    pub(crate) right: i32,
    top: f64,
    pitch: f64,
    gap: f64,
    t0: f64,
    t1: f64,
}

impl Layout {
    pub(crate) fn new(chart: &StripChart, width: u32, height: u32) -> Result<Self, RecorderError> {
        let (w, h) = (width as i32, height as i32);
        let left = LEFT_MARGIN.min(w / 4);
        let right = w - RIGHT_MARGIN;
        let top = top_margin(chart);
        let n = chart.channels.len().max(1) as f64;
        let pitch = (h - top - BOTTOM_MARGIN) as f64 / n;
        if right - left < 100 || pitch < 30.0 {
            return Err(RecorderError::Render {
                message: format!(
                    "{width}x{height} px is too small for {} lanes",
                    chart.channels.len()
                ),
            });
        }
        let (mut t0, mut t1) = chart
            .time
            .iter()
            .filter(|t| t.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                (a.min(t), b.max(t))
            });
        if t1 <= t0 {
            // A single instant still needs a visible span around it.
            let pad = if t0 == 0.0 { 0.5 } else { t0.abs() * 0.01 };
            t0 -= pad;
            t1 += pad;
        }
        Ok(Layout {
            width: w,
            height: h,
            left,
            right,
            top: top as f64,
            pitch,
            gap: LANE_GAP.min(pitch * 0.1),
            t0,
            t1,
        })
    }

    /// Lane `i`'s paper rectangle: (x0, y0, x1, y1), inclusive pixels.
    pub(crate) fn lane_rect(&self, i: usize) -> (i32, i32, i32, i32) {
        let y0 = self.top + i as f64 * self.pitch + self.gap / 2.0;
        let y1 = self.top + (i + 1) as f64 * self.pitch - self.gap / 2.0;
        (self.left, y0.round() as i32, self.right, y1.round() as i32)
    }

    fn x_of(&self, t: f64) -> f64 {
        self.left as f64 + (t - self.t0) / (self.t1 - self.t0) * (self.right - self.left) as f64
    }

    fn bottom(&self, lanes: usize) -> i32 {
        self.lane_rect(lanes.saturating_sub(1)).3
    }
}

/// Vertical mapping inside one lane: physical value → pixel row.
pub(crate) struct LaneScale {
    mid: f64,
    half: f64,
    fs: f64,
}

impl LaneScale {
    pub(crate) fn new(rect: (i32, i32, i32, i32), fs: f64) -> Self {
        let (_, y0, _, y1) = rect;
        LaneScale {
            mid: (y0 + y1) as f64 / 2.0,
            half: (y1 - y0) as f64 / 2.0,
            fs,
        }
    }
    fn y_of(&self, v: f64) -> f64 {
        self.mid - v / self.fs * self.half
    }
}

fn draw_chart(area: &Canvas, chart: &StripChart, lay: &Layout) -> Result<(), RecorderError> {
    area.fill(&PAGE).map_err(plot_err)?;

    let centre = lay.width / 2;
    let max_w = lay.width - 40;
    let (title, size) = fit_label(area, chart.title, max_w, 26.0, 16.0, false)?;
    put_text(area, &title[0], centre, 16.0, size, &INK, HPos::Center)?;
    if let Some(sub) = chart.subtitle {
        let (sub, size) = fit_label(area, sub, max_w, 16.0, 11.0, false)?;
        put_text(area, &sub[0], centre, 52.0, size, &INK_SOFT, HPos::Center)?;
    }

    let span = lay.t1 - lay.t0;
    let plot_w = (lay.right - lay.left) as f64;
    // About one labelled time division per 110 px keeps labels from touching.
    let t_step = nice_step(span / (plot_w / 110.0));
    let t_major = ticks(lay.t0, lay.t1, t_step);
    let t_minor = subdivisions(lay.t0, lay.t1, t_step, t_step / span * plot_w, 14.0);

    let mut gutters = Gutters::default();
    for (i, ch) in chart.channels.iter().enumerate() {
        let runs = draw_lane(area, chart, lay, i, ch, &t_major, &t_minor)?;
        draw_over_tags(area, lay, i, &runs, &mut gutters)?;
    }

    // Time axis under the last lane; the major ruling above doubles as the
    // tick marks, leaving the strip just below the paper free for OVER tags.
    let bottom = lay.bottom(chart.channels.len());
    for &t in &t_major {
        let label = fmt_tick(t, t_step);
        // Keep end labels inside the image rather than cut at its edge.
        let half = text_width(area, &label, 14.0)? / 2;
        let x = (lay.x_of(t).round() as i32).clamp(half + 2, lay.width - half - 2);
        put_text(
            area,
            &label,
            x,
            bottom as f64 + 16.0,
            14.0,
            &INK,
            HPos::Center,
        )?;
    }
    let caption_y = (bottom as f64 + 40.0).min(lay.height as f64 - 18.0);
    put_text(
        area,
        chart.time_label,
        (lay.left + lay.right) / 2,
        caption_y,
        15.0,
        &INK,
        HPos::Center,
    )?;
    put_text(
        area,
        &format!("grid {} /div", fmt_num(t_step)),
        lay.right,
        caption_y,
        13.0,
        &INK_SOFT,
        HPos::Right,
    )?;
    Ok(())
}

/// Minor grid values between major lines, or none if they would be closer
/// than `min_px` apart (a grid that dense reads as grey noise, not paper).
fn subdivisions(lo: f64, hi: f64, step: f64, major_px: f64, min_px: f64) -> Vec<f64> {
    let n = [minor_count(step), 2]
        .into_iter()
        .find(|&c| major_px / c as f64 >= min_px);
    match n {
        Some(c) => ticks(lo, hi, step / c as f64),
        None => Vec::new(),
    }
}

fn draw_lane(
    area: &Canvas,
    chart: &StripChart,
    lay: &Layout,
    i: usize,
    ch: &Channel,
    t_major: &[f64],
    t_minor: &[f64],
) -> Result<Vec<OverRun>, RecorderError> {
    let rect = lay.lane_rect(i);
    let (x0, y0, x1, y1) = rect;
    let sc = LaneScale::new(rect, ch.full_scale);
    let ink = pen(i);

    fill_rect(area, (x0, y0), (x1, y1), &PAPER)?;

    // Ruling: minor first so heavier lines are drawn over it.
    let div = ch.division();
    let div_px = div / ch.full_scale * sc.half;
    let v_minor = subdivisions(-ch.full_scale, ch.full_scale, div, div_px, 7.0);
    for &v in &v_minor {
        let y = sc.y_of(v).round() as i32;
        line(area, (x0, y), (x1, y), &GRID_MINOR, 1)?;
    }
    for &t in t_minor {
        let x = lay.x_of(t).round() as i32;
        line(area, (x, y0), (x, y1), &GRID_MINOR, 1)?;
    }
    // If divisions are packed tighter than 6 px, rule every k-th one only.
    let stride = if div_px < 6.0 {
        (6.0 / div_px).ceil() as i64
    } else {
        1
    };
    for v in ticks(-ch.full_scale, ch.full_scale, div) {
        let k = (v / div).round() as i64;
        if k % stride != 0 {
            continue;
        }
        let y = sc.y_of(v).round() as i32;
        line(area, (x0, y), (x1, y), &GRID_MAJOR, 1)?;
    }
    for &t in t_major {
        let x = lay.x_of(t).round() as i32;
        line(area, (x, y0), (x, y1), &GRID_MAJOR, 1)?;
    }
    let yz = sc.y_of(0.0).round() as i32;
    fill_rect(area, (x0, yz), (x1, yz + 1), &GRID_ZERO)?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        ShapeStyle::from(&LANE_EDGE).stroke_width(1),
    ))
    .map_err(plot_err)?;

    if !ch.values.iter().any(|v| !v.is_nan()) {
        // An empty lane would look like a dead pen; say it was recorded blank.
        put_text_mid(
            area,
            "no data",
            (x0 + x1) / 2,
            (y0 + y1) as f64 / 2.0 - 20.0,
            16.0,
            &INK_SOFT,
            HPos::Center,
        )?;
    }
    let runs = over_runs(chart.time, ch.values, ch.full_scale);

    // The pen.
    let segs = trace_segments(chart.time, ch.values, lay, &sc);
    for seg in &segs {
        if seg.len() == 1 {
            // An isolated sample between NaNs: a dot, as a pen tapped once.
            area.draw(&Circle::new(seg[0], 2, ink.filled()))
                .map_err(plot_err)?;
        } else {
            area.draw(&PathElement::new(
                seg.clone(),
                ShapeStyle::from(&ink).stroke_width(2),
            ))
            .map_err(plot_err)?;
        }
    }

    // Over the ink: recolours the stretch where the pen sat on its stop.
    draw_over_bars(area, lay, rect, &runs)?;

    draw_lane_labels(area, rect, ch, &ink, !runs.is_empty())?;
    Ok(runs)
}

/// Left-hand legend of a lane: a pen-coloured tab, the channel name with its
/// units, the sensitivity in units per division and the full-scale value.
fn draw_lane_labels(
    area: &Canvas,
    rect: (i32, i32, i32, i32),
    ch: &Channel,
    ink: &RGBColor,
    over: bool,
) -> Result<(), RecorderError> {
    let (x0, y0, _, y1) = rect;
    fill_rect(area, (8, y0), (13, y1), ink)?;

    // Full-scale and zero values beside the lane edge, where a reader's eye
    // lands when judging a peak.
    let scale_x = x0 - 6;
    let fs = fmt_num(ch.full_scale);
    put_text(
        area,
        &format!("+{fs}"),
        scale_x,
        y0 as f64,
        13.0,
        &INK_SOFT,
        HPos::Right,
    )?;
    put_text_mid(
        area,
        "0",
        scale_x,
        (y0 + y1) as f64 / 2.0,
        13.0,
        &INK_SOFT,
        HPos::Right,
    )?;
    put_text(
        area,
        &format!("−{fs}"),
        scale_x,
        y1 as f64 - cap_height(13.0),
        13.0,
        &INK_SOFT,
        HPos::Right,
    )?;
    let scale_w = text_width(area, &format!("−{fs}"), 13.0)?;

    let text_x = 22;
    let max_w = (scale_x - scale_w - 10 - text_x).max(40);
    let name = if ch.units.is_empty() {
        // Physical (scaled by a max) but with no units given: say so.
        format!("{} (units not declared)", ch.label)
    } else {
        format!("{} ({})", ch.label, ch.units)
    };
    let (name_lines, name_size) = fit_label(area, &name, max_w, 19.0, 13.0, true)?;
    let unit_suffix = if ch.units.is_empty() {
        "/div".to_string()
    } else {
        format!(" {}/div", ch.units)
    };
    let mut lines: Vec<(String, f64, RGBColor)> = name_lines
        .into_iter()
        .map(|l| (l, name_size, *ink))
        .collect();
    let detail = [
        (
            format!("{}{}", fmt_num(ch.division()), unit_suffix),
            15.0,
            INK,
        ),
        (format!("FS ±{} {}", fs, ch.units), 13.0, INK_SOFT),
    ];
    for (text, size, color) in detail {
        let (l, s) = fit_label(area, &text, max_w, size, 10.0, false)?;
        lines.extend(l.into_iter().map(|l| (l, s, color)));
    }
    if over {
        lines.push(("▲▼ OVER RANGE".to_string(), 13.0, ALARM_RED));
    }

    // Stack the lines centred on the lane, with leading proportional to size.
    let leading = |s: f64| s * 1.45;
    let total: f64 = lines.iter().map(|(_, s, _)| leading(*s)).sum::<f64>();
    let mut y = (y0 + y1) as f64 / 2.0 - total / 2.0;
    for (text, size, color) in &lines {
        put_text(
            area,
            text,
            text_x,
            y + (leading(*size) - cap_height(*size)) / 2.0,
            *size,
            color,
            HPos::Left,
        )?;
        y += leading(*size);
    }
    Ok(())
}

/// Converts samples to pixel polylines: clamped to the lane (the pen stops
/// at its mechanical limit), broken at NaN, and thinned to at most four
/// points per pixel column (first, min, max, last) so a million-sample run
/// draws as fast as a short one and still shows every peak.
pub(crate) fn trace_segments(
    time: &[f64],
    values: &[f64],
    lay: &Layout,
    sc: &LaneScale,
) -> Vec<Vec<(i32, i32)>> {
    let mut segs = Vec::new();
    let mut cur: Vec<(i32, i32)> = Vec::new();
    let mut col = Column::default();
    for (&t, &v) in time.iter().zip(values) {
        if t.is_nan() || v.is_nan() || !t.is_finite() {
            col.flush(&mut cur);
            if !cur.is_empty() {
                segs.push(std::mem::take(&mut cur));
            }
            continue;
        }
        let v = v.clamp(-sc.fs, sc.fs);
        let x = lay.x_of(t).round() as i32;
        let y = sc.y_of(v).round() as i32;
        col.push(x, y, &mut cur);
    }
    col.flush(&mut cur);
    if !cur.is_empty() {
        segs.push(cur);
    }
    segs
}

/// Samples falling into one pixel column, reduced to the four that matter.
#[derive(Default)]
struct Column {
    x: Option<i32>,
    first: (i32, i32),
    last: (i32, i32),
    // (sample order, y) so min and max are emitted in time order.
    min: (usize, i32),
    max: (usize, i32),
    n: usize,
}

impl Column {
    fn push(&mut self, x: i32, y: i32, out: &mut Vec<(i32, i32)>) {
        if self.x != Some(x) {
            self.flush(out);
            *self = Column {
                x: Some(x),
                first: (x, y),
                last: (x, y),
                min: (0, y),
                max: (0, y),
                n: 1,
            };
            return;
        }
        if y < self.min.1 {
            self.min = (self.n, y);
        }
        if y > self.max.1 {
            self.max = (self.n, y);
        }
        self.last = (x, y);
        self.n += 1;
    }

    fn flush(&mut self, out: &mut Vec<(i32, i32)>) {
        let Some(x) = self.x.take() else { return };
        let (a, b) = if self.min.0 <= self.max.0 {
            (self.min, self.max)
        } else {
            (self.max, self.min)
        };
        for p in [self.first, (x, a.1), (x, b.1), self.last] {
            if out.last() != Some(&p) {
                out.push(p);
            }
        }
    }
}

/// A stretch of samples beyond full scale: start and end time, and which
/// stop the pen hit (+1 top, -1 bottom).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OverRun {
    pub(crate) t_start: f64,
    pub(crate) t_end: f64,
    pub(crate) side: i8,
}

pub(crate) fn over_runs(time: &[f64], values: &[f64], fs: f64) -> Vec<OverRun> {
    let mut runs = Vec::new();
    let mut open: Option<OverRun> = None;
    for (&t, &v) in time.iter().zip(values) {
        let side = if !t.is_finite() || v.is_nan() {
            0
        } else if v > fs {
            1
        } else if v < -fs {
            -1
        } else {
            0
        };
        match (&mut open, side) {
            (Some(run), s) if s == run.side => run.t_end = t,
            (_, s) => {
                if let Some(run) = open.take() {
                    runs.push(run);
                }
                if s != 0 {
                    open = Some(OverRun {
                        t_start: t,
                        t_end: t,
                        side: s,
                    });
                }
            }
        }
    }
    runs.extend(open);
    runs
}

/// Pixel span of an over-range run along the lane, at least a few pixels
/// wide so a single clipped sample is still visible.
fn run_span(lay: &Layout, rect: (i32, i32, i32, i32), run: &OverRun) -> (i32, i32) {
    let (x0, _, x1, _) = rect;
    let xs = (lay.x_of(run.t_start).round() as i32).clamp(x0, x1);
    let xe = (lay.x_of(run.t_end).round() as i32).clamp(xs, x1);
    (xs, xe.max(xs + 3).min(x1))
}

/// Red bars along the lane edge where the pen sat on its stop, so clipping
/// is never mistaken for a flat-topped signal.
fn draw_over_bars(
    area: &Canvas,
    lay: &Layout,
    rect: (i32, i32, i32, i32),
    runs: &[OverRun],
) -> Result<(), RecorderError> {
    let (_, y0, _, y1) = rect;
    for run in runs {
        let (xs, xe) = run_span(lay, rect, run);
        let (ya, yb) = if run.side > 0 {
            (y0, y0 + 3)
        } else {
            (y1 - 3, y1)
        };
        fill_rect(area, (xs, ya), (xe, yb), &ALARM_RED)?;
    }
    Ok(())
}

/// Horizontal spans already taken by tags, per gutter (gutter `g` lies
/// above lane `g`; the last one is below the bottom lane). Lane `i`'s bottom
/// tags and lane `i + 1`'s top tags share a gutter, so they must not overlap.
#[derive(Default)]
struct Gutters {
    taken: Vec<Vec<(i32, i32)>>,
}

impl Gutters {
    fn claim(&mut self, g: usize, span: (i32, i32)) -> bool {
        if self.taken.len() <= g {
            self.taken.resize(g + 1, Vec::new());
        }
        let free = self.taken[g].iter().all(|&(a, b)| span.1 < a || span.0 > b);
        if free {
            self.taken[g].push(span);
        }
        free
    }
}

/// An "OVER" tag in the gutter beside the edge the pen hit, at the start of
/// each excursion; skipped where it would crowd a tag already there.
fn draw_over_tags(
    area: &Canvas,
    lay: &Layout,
    lane: usize,
    runs: &[OverRun],
    gutters: &mut Gutters,
) -> Result<(), RecorderError> {
    let rect = lay.lane_rect(lane);
    let (x0, y0, x1, y1) = rect;
    let size = 11.0;
    let cap = cap_height(size);
    let tag_w = text_width(area, "▲ OVER", size)?;
    for run in runs {
        let (xs, _) = run_span(lay, rect, run);
        let top = run.side > 0;
        let tx = xs.clamp(x0, x1 - tag_w);
        // Keep a little air between neighbouring tags.
        let span = (tx - 12, tx + tag_w + 12);
        let gutter = if top { lane } else { lane + 1 };
        if !gutters.claim(gutter, span) {
            continue;
        }
        let (tag, ty) = if top {
            ("▲ OVER", y0 as f64 - 5.0 - cap)
        } else {
            ("▼ OVER", y1 as f64 + 5.0)
        };
        put_text(area, tag, tx, ty, size, &ALARM_RED, HPos::Left)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart<'a>(time: &'a [f64], chans: Vec<Channel<'a>>) -> StripChart<'a> {
        StripChart {
            title: "test",
            subtitle: Some("sub"),
            time,
            time_label: "time, s",
            channels: chans,
        }
    }

    fn ch<'a>(label: &'a str, values: &'a [f64], fs: f64) -> Channel<'a> {
        Channel {
            label,
            units: "u",
            values,
            full_scale: fs,
            per_division: None,
        }
    }

    fn near(p: &[u8], c: RGBColor, tol: i32) -> bool {
        (p[0] as i32 - c.0 as i32).abs() <= tol
            && (p[1] as i32 - c.1 as i32).abs() <= tol
            && (p[2] as i32 - c.2 as i32).abs() <= tol
    }

    #[test]
    fn buffer_size_and_ink_in_every_lane() {
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.02).collect();
        let a: Vec<f64> = t.iter().map(|t| (t * 3.0).sin()).collect();
        let b: Vec<f64> = t.iter().map(|t| (-t).exp() * 4.0).collect();
        let c: Vec<f64> = t.iter().map(|t| t * 0.5).collect();
        let c = chart(
            &t,
            vec![ch("a", &a, 1.0), ch("b", &b, 5.0), ch("c", &c, 2.0)],
        );
        let (w, h) = c.default_size();
        let buf = render_strip_chart_rgb(&c, w, h).unwrap();
        assert_eq!(buf.len(), (w * h * 3) as usize);
        let lay = Layout::new(&c, w, h).unwrap();
        for i in 0..3 {
            let (x0, y0, x1, y1) = lay.lane_rect(i);
            let mut inked = 0;
            for y in y0 + 1..y1 {
                for x in x0 + 1..x1 {
                    let o = ((y as u32 * w + x as u32) * 3) as usize;
                    if near(&buf[o..o + 3], pen(i), 40) {
                        inked += 1;
                    }
                }
            }
            assert!(inked > 200, "lane {i} has only {inked} pen pixels");
        }
    }

    #[test]
    fn custom_size_is_respected() {
        let t = [0.0, 1.0, 2.0];
        let v = [0.0, 1.0, 0.0];
        let c = chart(&t, vec![ch("a", &v, 1.0)]);
        let buf = render_strip_chart_rgb(&c, 640, 300).unwrap();
        assert_eq!(buf.len(), 640 * 300 * 3);
    }

    #[test]
    fn too_small_is_an_error_not_a_panic() {
        let t = [0.0, 1.0];
        let v = [0.0, 1.0];
        let c = chart(&t, vec![ch("a", &v, 1.0)]);
        assert!(matches!(
            render_strip_chart_rgb(&c, 50, 50),
            Err(RecorderError::Render { .. })
        ));
    }

    #[test]
    fn length_mismatch_is_reported_per_channel() {
        let t = [0.0, 1.0, 2.0];
        let ok = [0.0, 1.0, 2.0];
        let short = [0.0, 1.0];
        let c = chart(&t, vec![ch("ok", &ok, 1.0), ch("short", &short, 1.0)]);
        match render_strip_chart_rgb(&c, 800, 600).unwrap_err() {
            RecorderError::LengthMismatch {
                channel,
                expected,
                got,
            } => assert_eq!((channel.as_str(), expected, got), ("short", 3, 2)),
            e => panic!("unexpected {e:?}"),
        }
    }

    #[test]
    fn empty_inputs_are_reported() {
        let c = chart(&[], vec![ch("a", &[], 1.0)]);
        assert!(matches!(
            render_strip_chart_rgb(&c, 800, 600),
            Err(RecorderError::Empty { what }) if what == "time"
        ));
        let c = chart(&[0.0], vec![]);
        assert!(matches!(
            render_strip_chart_rgb(&c, 800, 600),
            Err(RecorderError::Empty { what }) if what == "channels"
        ));
    }

    #[test]
    fn bad_scale_is_rejected() {
        let t = [0.0, 1.0];
        let v = [0.0, 1.0];
        for fs in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let c = chart(&t, vec![ch("a", &v, fs)]);
            assert!(matches!(
                render_strip_chart_rgb(&c, 800, 600),
                Err(RecorderError::InvalidScale { .. })
            ));
        }
    }

    #[test]
    fn over_range_runs_are_found_on_both_sides() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let v = [0.0, 2.0, 3.0, 0.5, -2.0, f64::NAN, -2.0];
        let runs = over_runs(&t, &v, 1.0);
        assert_eq!(
            runs,
            [
                OverRun {
                    t_start: 1.0,
                    t_end: 2.0,
                    side: 1
                },
                OverRun {
                    t_start: 4.0,
                    t_end: 4.0,
                    side: -1
                },
                OverRun {
                    t_start: 6.0,
                    t_end: 6.0,
                    side: -1
                },
            ]
        );
    }

    #[test]
    fn trace_is_clamped_and_broken_at_nan() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [0.0, 10.0, f64::NAN, -10.0, 0.0];
        let values = [0.0; 5];
        let c = chart(&t, vec![ch("a", &values, 1.0)]);
        let lay = Layout::new(&c, 1400, 400).unwrap();
        let rect = lay.lane_rect(0);
        let sc = LaneScale::new(rect, 1.0);
        let segs = trace_segments(&t, &v, &lay, &sc);
        assert_eq!(segs.len(), 2);
        let ys: Vec<i32> = segs.iter().flatten().map(|p| p.1).collect();
        assert!(ys.iter().all(|&y| y >= rect.1 && y <= rect.3));
        assert!(ys.contains(&rect.1) && ys.contains(&rect.3));
    }

    #[test]
    fn dense_traces_are_thinned_per_column() {
        let n = 200_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let v: Vec<f64> = t.iter().map(|t| (t * 2000.0).sin()).collect();
        let c = chart(&t, vec![ch("a", &v, 1.0)]);
        let lay = Layout::new(&c, 1400, 400).unwrap();
        let rect = lay.lane_rect(0);
        let sc = LaneScale::new(rect, 1.0);
        let segs = trace_segments(&t, &v, &lay, &sc);
        let pts: usize = segs.iter().map(Vec::len).sum();
        assert!(pts <= 4 * 1200, "{pts} points survived");
        // Peaks must survive the thinning.
        let ys: Vec<i32> = segs.iter().flatten().map(|p| p.1).collect();
        assert!(ys.contains(&rect.1) && ys.contains(&rect.3));
    }
}
