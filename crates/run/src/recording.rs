//! What the recorder draws and writes, in physical units: a [`Recording`]
//! built from a run (or from traces another simulator gave) and the patch's
//! recorder settings. The rules of the recorder live here: which signals
//! are columns, their labels, units and scales, the chart lanes, the X-Y
//! plotter sheets. `anacomp-recorder` turns a recording into files, and the
//! command line only says where.

use anacomp_netlist::{Netlist, Plotter};

use crate::result::{Run, StopReason};

/// Traces in physical units, ready for the CSV, the strip chart and the X-Y
/// plotter.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub title: String,
    /// The chart's subtitle: the source and how the run ended.
    pub subtitle: String,
    /// Problem seconds.
    pub time: Vec<f64>,
    /// The time axis's caption: "time, s", or what the patch's run says its
    /// time is (t̄ = t₂ − t₁ in an adjoint patch).
    pub time_label: String,
    /// The CSV columns and chart lanes, in order.
    pub columns: Vec<Column>,
    /// The X-Y plotter sheets.
    pub sheets: Vec<Sheet>,
}

/// One recorder pen: a CSV column and a chart lane.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub label: String,
    pub units: String,
    /// Physical value of one machine unit.
    pub scale: f64,
    /// The lane spans ±`full_scale` (physical units).
    pub full_scale: f64,
    /// Physical units per chart division; None: `full_scale / 5`.
    pub per_division: Option<f64>,
    /// Physical units, one per sample.
    pub values: Vec<f64>,
}

/// One X-Y plotter sheet.
#[derive(Debug, Clone, PartialEq)]
pub struct Sheet {
    /// File name without `.png`.
    pub name: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
}

/// One pen on a sheet: points in physical units.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

impl Column {
    /// A pen recording `values_mu` (machine units) at `scale` physical units
    /// per machine unit. A chart scale sets the recorder's attenuator: the
    /// lane then spans five divisions either side of zero, as on the paper.
    pub fn new(
        label: &str,
        units: &str,
        scale: f64,
        per_division: Option<f64>,
        values_mu: &[f64],
    ) -> Column {
        Column {
            label: label.to_string(),
            units: units.to_string(),
            scale,
            full_scale: per_division.map(|p| 5.0 * p).unwrap_or(scale),
            per_division,
            values: values_mu.iter().map(|v| v * scale).collect(),
        }
    }
}

/// The slots a recording of `net` needs: the recorder channels' signals
/// (every amplifier when the patch has none), then the signals only the X-Y
/// plotters read.
pub fn recorded_slots(net: &Netlist) -> Vec<u32> {
    let mut slots = chart_slots(net);
    for p in &net.plotters {
        for s in [p.x.signal.0, p.y.signal.0] {
            if !slots.contains(&s) {
                slots.push(s);
            }
        }
    }
    slots
}

/// The chart's signals: the channels', or every amplifier in patch order.
pub fn chart_slots(net: &Netlist) -> Vec<u32> {
    if net.channels.is_empty() {
        net.ids()
            .filter(|&id| net.element(id).kind().is_amplifier())
            .map(|id| id.0)
            .collect()
    } else {
        net.channels.iter().map(|c| c.signal.0).collect()
    }
}

impl Recording {
    /// A run of `net` that recorded (at least) [`recorded_slots`]: the
    /// channels in their physical units, or, without channels, every
    /// amplifier in machine units; and the patch's plotters.
    pub fn of_run(net: &Netlist, run: &Run) -> Recording {
        let recorded: Vec<(u32, &[f64])> = run
            .signals
            .iter()
            .zip(&run.traces)
            .map(|((s, _), tr)| (*s, tr.as_slice()))
            .collect();
        let source = net
            .source
            .as_deref()
            .map(|s| format!("{s} — "))
            .unwrap_or_default();
        let end = match &run.stop {
            StopReason::Completed { time } => format!("run to t = {time} s"),
            StopReason::HaltedOnOverload { time, element } => {
                format!("HALTED on overload of {element} at t = {time:.4} s")
            }
        };
        Recording::new(net, &run.time, &recorded, format!("{source}{end}"))
    }

    /// Traces in machine units at `time` (problem seconds), by slot, as
    /// `net`'s recorder puts them on paper. A channel or plotter whose
    /// signal is not among `recorded` is left out.
    pub fn new(
        net: &Netlist,
        time: &[f64],
        recorded: &[(u32, &[f64])],
        subtitle: String,
    ) -> Recording {
        let trace = |slot: u32| recorded.iter().find(|r| r.0 == slot).map(|r| r.1);
        let columns = if net.channels.is_empty() {
            chart_slots(net)
                .into_iter()
                .filter_map(|s| {
                    let name = &net.elements[s as usize].name;
                    trace(s).map(|tr| Column::new(name, "MU", 1.0, None, tr))
                })
                .collect()
        } else {
            net.channels
                .iter()
                .filter_map(|c| {
                    let tr = trace(c.signal.0)?;
                    Some(Column::new(&c.label, &c.units, c.max, c.per_division, tr))
                })
                .collect()
        };
        let sheets = net
            .plotters
            .iter()
            .filter_map(|p| sheet(p, trace(p.x.signal.0)?, trace(p.y.signal.0)?))
            .collect();
        Recording {
            title: net.title.clone(),
            subtitle,
            time: time.to_vec(),
            time_label: net
                .run
                .time_axis
                .clone()
                .unwrap_or_else(|| "time, s".into()),
            columns,
            sheets,
        }
    }
}

/// A plotter's sheet: y against x through the run, each axis in its own
/// physical units.
fn sheet(p: &Plotter, x: &[f64], y: &[f64]) -> Option<Sheet> {
    let points = x
        .iter()
        .zip(y)
        .map(|(a, b)| (a * p.x.max, b * p.y.max))
        .collect();
    Some(Sheet {
        name: p.name.clone(),
        title: p.title.clone(),
        x_label: p.x.label.clone(),
        y_label: p.y.label.clone(),
        curves: vec![Curve {
            label: format!("{} against {}", p.y.name, p.x.name),
            points,
        }],
    })
}
