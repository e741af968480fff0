//! The console's wire protocol: versioned JSON messages over one WebSocket
//! per browser tab (docs/console.md lists every message with an example).
//!
//! The version is agreed once: the page sends `hello` with the protocol it
//! speaks, and the server answers `welcome` (or refuses and closes). Every
//! later message belongs to that version. A client numbers its requests
//! (`seq`, strictly increasing); the server answers each one, in order, with
//! `ack` or `refused`, so a client can tell that nothing it sent was lost or
//! reordered. Repetitions (`rep`) and statistics (`stats`) are snapshots of
//! the machine: a slow client gets the newest one, never a queue of stale ones.

use serde::{Deserialize, Serialize};

/// The protocol this server speaks. Bump it on any change a page would
/// misread; the page shows the server's version next to its own.
pub const PROTOCOL: u32 = 1;

/// The largest client message accepted (bytes of one text message). The
/// largest legitimate one, a save with a long description, is under 1 KiB.
pub const MAX_MESSAGE_BYTES: usize = 4096;

/// What the WebSocket layer itself buffers before it gives up on a frame:
/// the bound on memory per connection. Between [`MAX_MESSAGE_BYTES`] and
/// this, the server answers with a `too-large` refusal before closing.
pub const MAX_FRAME_BYTES: usize = 64 * 1024;

/// Client messages per second a connection may send, sustained, and the
/// burst it may save up: a dragged slider sends about 20 a second.
pub const RATE_PER_SECOND: f64 = 50.0;
pub const RATE_BURST: f64 = 100.0;

/// Browser tabs (WebSocket connections) served at once.
pub const MAX_CLIENTS: usize = 32;

/// Longest variant name and description a save accepts.
pub const MAX_NAME_CHARS: usize = 40;
pub const MAX_DESCRIPTION_CHARS: usize = 400;

/// The operator's mode switch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModeSwitch {
    /// Integrators at their initial conditions; the scope shows the IC state.
    Ic,
    /// Repetitive operation: IC then OP over the whole problem, again and again.
    Op,
    /// Computation stopped; the last traces and values stay as they are.
    Hold,
}

impl ModeSwitch {
    pub fn name(self) -> &'static str {
        match self {
            ModeSwitch::Ic => "IC",
            ModeSwitch::Op => "OP",
            ModeSwitch::Hold => "HOLD",
        }
    }
}

/// Where "Save settings" writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SaveTarget {
    /// A new patch file next to the original, never overwriting one.
    New,
    /// The original file itself: only with `confirm: true`.
    Original,
}

/// A message from a page.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ClientMsg {
    Hello {
        protocol: u32,
    },
    /// Set a pot (by id) to an exact setting in [0, 1].
    SetPot {
        seq: u64,
        pot: String,
        value: f64,
    },
    Mode {
        seq: u64,
        mode: ModeSwitch,
    },
    /// One run of the problem, recorded at full resolution; the machine
    /// ends in HOLD and the recorder's chart of it can be fetched.
    SingleRun {
        seq: u64,
    },
    /// Reset one latched overload lamp, or all of them (no `element`).
    ResetLamps {
        seq: u64,
        #[serde(default)]
        element: Option<String>,
    },
    /// The signals on the scope (element ids; at most 8).
    Scope {
        seq: u64,
        signals: Vec<String>,
    },
    /// The operator's own X-Y pair (both ids), or none.
    Xy {
        seq: u64,
        #[serde(default)]
        x: Option<String>,
        #[serde(default)]
        y: Option<String>,
    },
    /// What the live statistics compute: white noise of two-sided
    /// intensity q at a noise generator, and the outputs (at most 4; the
    /// first two are the trade-study plane's axes).
    Stats {
        seq: u64,
        input: String,
        outputs: Vec<String>,
        intensity: f64,
    },
    /// Switch to a named variant, or to the patch as written (no `name`).
    Variant {
        seq: u64,
        #[serde(default)]
        name: Option<String>,
    },
    /// Optimise pots in the background: minimize a quantity (`3sigma:BM`)
    /// subject to constraints (`3sigma:Yd<=0.04`), as `anacomp optimize`
    /// does; every field is optional (docs/console.md gives the defaults).
    Optimize {
        seq: u64,
        #[serde(default)]
        minimize: Option<String>,
        #[serde(default)]
        subject_to: Option<Vec<String>>,
        #[serde(default)]
        over: Option<Vec<String>>,
        #[serde(default)]
        allow_unstable: bool,
    },
    /// Stop the running optimisation after the evaluation in hand.
    OptimizeCancel {
        seq: u64,
    },
    /// Set the pots to the last optimum found.
    OptimizeApply {
        seq: u64,
    },
    /// Save the current pots as variant `name`.
    Save {
        seq: u64,
        name: String,
        #[serde(default)]
        description: String,
        into: SaveTarget,
        #[serde(default)]
        confirm: bool,
    },
}

impl ClientMsg {
    pub fn seq(&self) -> Option<u64> {
        match self {
            ClientMsg::Hello { .. } => None,
            ClientMsg::SetPot { seq, .. }
            | ClientMsg::Mode { seq, .. }
            | ClientMsg::SingleRun { seq }
            | ClientMsg::ResetLamps { seq, .. }
            | ClientMsg::Scope { seq, .. }
            | ClientMsg::Xy { seq, .. }
            | ClientMsg::Stats { seq, .. }
            | ClientMsg::Variant { seq, .. }
            | ClientMsg::Optimize { seq, .. }
            | ClientMsg::OptimizeCancel { seq }
            | ClientMsg::OptimizeApply { seq }
            | ClientMsg::Save { seq, .. } => Some(*seq),
        }
    }
}

/// Why a request was refused. The page shows the message; tests match the code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Refusal {
    /// The page speaks another protocol version, or skipped `hello`.
    Protocol,
    /// Not JSON, or not a message of this protocol.
    BadMessage,
    /// Over [`MAX_MESSAGE_BYTES`]; the connection is closed after this.
    TooLarge,
    /// Over the per-connection rate; the request was not carried out.
    RateLimited,
    /// `seq` did not increase.
    Sequence,
    /// No pot, element or noise generator of that id.
    Unknown,
    /// A pot setting outside [0, 1], or not a number.
    PotRange,
    /// A value that cannot be used (too many signals, a bad intensity…).
    BadValue,
    /// A variant name that is not `[A-Za-z0-9_-]`, 1 to 40 characters.
    BadName,
    /// The new file (or the variant in it) exists already.
    Exists,
    /// Writing into the original file needs `confirm: true`.
    ConfirmRequired,
    /// The variant could not be loaded, or this patch format has none.
    Variant,
    /// Reading or writing a file failed.
    Io,
    /// An optimisation is running already.
    Busy,
}

/// Rounds to four significant digits: traces travel as short numbers (the
/// scope is a few hundred pixels high; the readout has the exact values).
pub fn round4(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() { 0.0 } else { v };
    }
    let e = 3 - v.abs().log10().floor() as i32;
    if !(-300..=300).contains(&e) {
        return v;
    }
    let p = 10f64.powi(e.abs());
    if e >= 0 {
        (v * p).round() / p
    } else {
        (v / p).round() * p
    }
}

/// Indices of at most `max` samples out of `n`, evenly strided, always
/// keeping the first and the last.
pub fn decimate(n: usize, max: usize) -> Vec<usize> {
    if n <= max || max < 2 {
        return (0..n).collect();
    }
    let stride = n.div_ceil(max - 1);
    let mut idx: Vec<usize> = (0..n).step_by(stride).collect();
    if *idx.last().expect("n > max ≥ 2") != n - 1 {
        idx.push(n - 1);
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn client_messages_parse_and_carry_their_seq() {
        let m: ClientMsg =
            serde_json::from_str(r#"{"type":"set_pot","seq":7,"pot":"P23","value":0.45}"#).unwrap();
        assert_eq!(
            m,
            ClientMsg::SetPot {
                seq: 7,
                pot: "P23".into(),
                value: 0.45
            }
        );
        assert_eq!(m.seq(), Some(7));
        let m: ClientMsg =
            serde_json::from_str(r#"{"type":"mode","seq":1,"mode":"hold"}"#).unwrap();
        assert_eq!(
            m,
            ClientMsg::Mode {
                seq: 1,
                mode: ModeSwitch::Hold
            }
        );
        let m: ClientMsg =
            serde_json::from_str(r#"{"type":"save","seq":3,"name":"a","into":"new"}"#).unwrap();
        assert!(matches!(m, ClientMsg::Save { confirm: false, .. }));
        assert!(serde_json::from_str::<ClientMsg>(r#"{"type":"launch","seq":1}"#).is_err());
        assert!(
            serde_json::from_str::<ClientMsg>(r#"{"type":"mode","seq":1,"mode":"run"}"#).is_err()
        );
    }

    #[test]
    fn refusal_codes_are_kebab_case() {
        assert_eq!(
            serde_json::to_string(&Refusal::ConfirmRequired).unwrap(),
            "\"confirm-required\""
        );
        assert_eq!(
            serde_json::to_string(&Refusal::PotRange).unwrap(),
            "\"pot-range\""
        );
    }

    #[test]
    fn round4_keeps_four_significant_digits() {
        assert_eq!(round4(0.123456), 0.1235);
        assert_eq!(round4(-0.00123456), -0.001235);
        assert_eq!(round4(123456.0), 123500.0);
        assert_eq!(round4(0.0), 0.0);
        assert_eq!(round4(1.0), 1.0);
        assert!(round4(f64::NAN).is_nan());
        // The JSON of a rounded value is short.
        assert_eq!(
            serde_json::to_string(&round4(0.0123456)).unwrap(),
            "0.01235"
        );
    }

    #[test]
    fn decimate_keeps_the_ends_and_the_bound() {
        assert_eq!(decimate(5, 10), vec![0, 1, 2, 3, 4]);
        let d = decimate(1001, 400);
        assert!(d.len() <= 400, "{}", d.len());
        assert_eq!(d[0], 0);
        assert_eq!(*d.last().unwrap(), 1000);
        assert!(d.windows(2).all(|w| w[0] < w[1]));
    }
}
