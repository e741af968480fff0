//! The trace file formats of `anacomp run --format`: one enum, and for each
//! variant its name, its file extension and its writer, so a new format is
//! this file (a variant and its arms) plus its writer's own file beside it.
//!
//! A writer turns a run's [`Recording`] into bytes: `t` (problem seconds)
//! first, then one column per recorder channel in physical units. The CLI
//! only chooses the format and the file name.

pub(crate) mod json;
pub(crate) mod npz;

use std::fmt;
use std::str::FromStr;

use anacomp_run::Recording;

use crate::RecorderError;

/// A traces file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TraceFormat {
    /// Comma-separated values, one row per sample.
    Csv,
    /// One JSON object: the column arrays, their order and their units.
    Json,
    /// A NumPy archive, one f64 array per column.
    Npz,
}

impl TraceFormat {
    pub const ALL: [TraceFormat; 3] = [TraceFormat::Csv, TraceFormat::Json, TraceFormat::Npz];

    /// The name a command line writes, which is also the file extension.
    pub fn name(self) -> &'static str {
        match self {
            TraceFormat::Csv => "csv",
            TraceFormat::Json => "json",
            TraceFormat::Npz => "npz",
        }
    }

    /// Whether the column names can carry units (`BM [N·m]`): only the CSV
    /// needs it, the other formats carry the units beside the arrays (JSON)
    /// or not at all (npz, whose keys stay plain Python identifiers).
    pub fn units_in_header_applies(self) -> bool {
        match self {
            TraceFormat::Csv => true,
            TraceFormat::Json | TraceFormat::Npz => false,
        }
    }

    /// The recording's traces in this format. `units_in_header` names the
    /// CSV's columns `label [units]`.
    pub fn bytes(self, rec: &Recording, units_in_header: bool) -> Result<Vec<u8>, RecorderError> {
        let named: Vec<(String, &[f64])> = rec
            .columns
            .iter()
            .map(|c| {
                let name = if units_in_header {
                    format!("{} [{}]", c.label, c.units)
                } else {
                    c.label.clone()
                };
                (name, c.values.as_slice())
            })
            .collect();
        let columns: Vec<(&str, &[f64])> = named.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        match self {
            TraceFormat::Csv => {
                let t = if units_in_header { "t [s]" } else { "t" };
                Ok(crate::csv_string(t, &rec.time, &columns)?.into_bytes())
            }
            TraceFormat::Npz => {
                let mut all = vec![("t", rec.time.as_slice())];
                all.extend(columns.iter().copied());
                npz::npz_bytes(&all)
            }
            TraceFormat::Json => Ok(json::json_bytes(rec)),
        }
    }
}

impl fmt::Display for TraceFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TraceFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        TraceFormat::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = TraceFormat::ALL.iter().map(|f| f.name()).collect();
                format!("unknown format `{s}`; the formats are {}", names.join(", "))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anacomp_run::Column;

    fn rec() -> Recording {
        Recording {
            title: "t".into(),
            subtitle: String::new(),
            time: vec![0.0, 0.5],
            columns: vec![Column {
                label: "BM".into(),
                units: "N·m".into(),
                scale: 1.0,
                full_scale: 1.0,
                per_division: None,
                values: vec![1.0, -2.5],
            }],
            sheets: Vec::new(),
        }
    }

    #[test]
    fn every_format_is_named_by_its_name_and_writes_the_columns() {
        for f in TraceFormat::ALL {
            assert_eq!(f.name().parse::<TraceFormat>(), Ok(f));
            let b = f.bytes(&rec(), false).unwrap();
            assert!(!b.is_empty(), "{f}");
        }
        assert!("parquet"
            .parse::<TraceFormat>()
            .unwrap_err()
            .contains("csv, json, npz"));
        let csv = String::from_utf8(TraceFormat::Csv.bytes(&rec(), true).unwrap()).unwrap();
        assert!(csv.starts_with("t [s],BM [N·m]\n"), "{csv}");
        let json: serde_json::Value =
            serde_json::from_slice(&TraceFormat::Json.bytes(&rec(), false).unwrap()).unwrap();
        assert_eq!(json["units"]["BM"], "N·m");
        assert_eq!(json["columns"]["BM"][1], -2.5);
    }
}
