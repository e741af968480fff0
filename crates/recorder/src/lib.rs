//! `anacomp-recorder`: the output end of the virtual analog computer.
//!
//! After a run has produced sampled traces (time plus one array per
//! recorder channel, in physical units) and before the CLI reports to the
//! user, this crate turns them into what the 1965 study's instruments drew:
//! a multi-channel strip chart ([`write_strip_chart`]), an X-Y plotter
//! sheet ([`write_xy_plot`]), plus a CSV file ([`write_csv`]) for numbers.
//! It knows nothing about patches, amplifiers or the solver: a run reaches it
//! as an `anacomp_run::Recording`, already in physical units
//! ([`write_recording`]), and every other caller passes plain arrays.
//!
//! Every file goes through [`write_atomic`], so a failure never leaves a
//! half-written chart behind. Text uses an embedded DejaVu Sans, so output is
//! identical on every machine and no system font library is linked.

mod atomic;
mod csv;
mod draw;
mod error;
mod font;
mod format;
mod recording;
mod scale;
mod strip;
mod xy;

pub use atomic::write_atomic;
pub use csv::{csv_string, table_string, write_csv, write_table, Cell};
pub use draw::encode_png;
pub use error::RecorderError;
pub use format::npz::{npy_f64, npz_bytes, write_npz, zip_stored};
pub use format::TraceFormat;
pub use recording::{write_recording, write_sheet, write_sheets, Outputs};
pub use strip::{
    render_strip_chart_rgb, write_strip_chart, Channel, StripChart, LANE_HEIGHT, STRIP_WIDTH,
};
pub use xy::{render_xy_plot_rgb, write_xy_plot, Curve, XyPlot, XY_SIZE};
