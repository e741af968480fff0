//! A run's [`Recording`] (built by `anacomp-run`: columns in physical units,
//! chart lanes, X-Y sheets) written as files: the CSV, the strip chart and
//! one PNG per plotter sheet. Which files a command wants is its choice
//! ([`Outputs`]); what goes into them is the recording's.

use std::path::{Path, PathBuf};

use anacomp_run::{Recording, Sheet};

use crate::{write_csv, write_strip_chart, write_xy_plot, Channel, RecorderError, StripChart};

/// Which files to write; each is optional.
#[derive(Debug, Clone, Copy, Default)]
pub struct Outputs<'a> {
    /// The CSV: column `t`, then one per column.
    pub csv: Option<&'a Path>,
    /// The strip chart (PNG).
    pub chart: Option<&'a Path>,
    /// A directory for the X-Y sheets, `NAME.png` each.
    pub sheets: Option<&'a Path>,
}

/// Writes the recording; returns the files written, in order.
pub fn write_recording(rec: &Recording, out: &Outputs) -> Result<Vec<PathBuf>, RecorderError> {
    let mut written = Vec::new();
    if let Some(csv) = out.csv {
        let columns: Vec<(&str, &[f64])> = rec
            .columns
            .iter()
            .map(|c| (c.label.as_str(), c.values.as_slice()))
            .collect();
        write_csv(csv, "t", &rec.time, &columns)?;
        written.push(csv.to_path_buf());
    }
    if let Some(png) = out.chart {
        let chart = StripChart {
            title: &rec.title,
            subtitle: Some(&rec.subtitle),
            time: &rec.time,
            time_label: &rec.time_label,
            channels: rec
                .columns
                .iter()
                .map(|c| Channel {
                    label: &c.label,
                    units: &c.units,
                    values: &c.values,
                    full_scale: c.full_scale,
                    per_division: c.per_division,
                })
                .collect(),
        };
        write_strip_chart(png, &chart)?;
        written.push(png.to_path_buf());
    }
    if let Some(dir) = out.sheets {
        written.extend(write_sheets(&rec.sheets, dir)?);
    }
    Ok(written)
}

/// Each sheet as `dir/NAME.png`; returns the files written.
pub fn write_sheets(sheets: &[Sheet], dir: &Path) -> Result<Vec<PathBuf>, RecorderError> {
    let mut written = Vec::new();
    for s in sheets {
        let path = dir.join(format!("{}.png", s.name));
        write_sheet(s, &path)?;
        written.push(path);
    }
    Ok(written)
}

/// One X-Y sheet as a PNG at `path`.
pub fn write_sheet(s: &Sheet, path: &Path) -> Result<(), RecorderError> {
    let plot = crate::XyPlot {
        title: &s.title,
        x_label: &s.x_label,
        y_label: &s.y_label,
        curves: s
            .curves
            .iter()
            .map(|c| crate::Curve {
                label: &c.label,
                points: &c.points,
            })
            .collect(),
    };
    write_xy_plot(path, &plot)
}
