//! The serde structures of a patch file, exactly as written by the operator.
//!
//! Every value the validator may complain about is wrapped in [`Sp`], which
//! carries its line and column. Elements are one flat struct with a `kind`
//! field rather than a tagged enum: serde buffers tagged enums and loses the
//! location of a bad field, and a flat struct also lets the validator say
//! "`setting` is not a field of an integrator" instead of a generic serde error.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::diagnostic::Loc;

/// A value with the place in the patch file it came from.
///
/// Patches built in code (the adjoint pass, tests) use [`Sp::new`], whose
/// location is [`Loc::UNKNOWN`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sp<T> {
    pub value: T,
    pub loc: Loc,
}

impl<T> Sp<T> {
    pub fn new(value: T) -> Self {
        Sp {
            value,
            loc: Loc::UNKNOWN,
        }
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Sp<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Both loaders are asked by the same name: the fast one
        // (crate::stream) answers with a map of the location and the value,
        // serde-saphyr with a newtype that its own `Spanned` reads.
        d.deserialize_newtype_struct(crate::stream::SPANNED, SpVisitor(std::marker::PhantomData))
    }
}

struct SpVisitor<T>(std::marker::PhantomData<T>);

impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for SpVisitor<T> {
    type Value = Sp<T>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a value with its location")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Sp<T>, A::Error> {
        let missing = || serde::de::Error::custom("a spanned value without its parts");
        map.next_key::<serde::de::IgnoredAny>()?
            .ok_or_else(missing)?;
        let loc = crate::stream::unpack(map.next_value::<u64>()?);
        map.next_key::<serde::de::IgnoredAny>()?
            .ok_or_else(missing)?;
        let value = map.next_value::<T>()?;
        Ok(Sp { value, loc })
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Sp<T>, D::Error> {
        let s = serde_saphyr::Spanned::<T>::deserialize(Renamed(d))?;
        Ok(Sp {
            value: s.value,
            loc: Loc {
                line: s.referenced.line() as u32,
                col: s.referenced.column() as u32,
            },
        })
    }
}

/// Hands serde-saphyr's spanned-value deserializer back to its own
/// `Spanned`, which asks for the newtype again.
struct Renamed<D>(D);

impl<'de, D: Deserializer<'de>> Deserializer<'de> for Renamed<D> {
    type Error = D::Error;

    fn deserialize_newtype_struct<V: serde::de::Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, D::Error> {
        v.visit_newtype_struct(self.0)
    }

    fn deserialize_any<V: serde::de::Visitor<'de>>(self, v: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_any(v)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct seq tuple tuple_struct map struct enum identifier ignored_any
    }
}

impl<T: Serialize> Serialize for Sp<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.value.serialize(s)
    }
}

/// The whole patch file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PatchFile {
    /// Shown on the recorder chart and in every summary.
    pub title: Sp<String>,
    /// Where the patch comes from: report, figure, page.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Free text for the operator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notes: Option<String>,
    pub machine: Sp<MachineSpec>,
    pub elements: Sp<Vec<Sp<ElementSpec>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorder: Option<RecorderSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<Sp<RunSpec>>,
    /// Named overlays: the same board with some elements, the run, the
    /// machine or the recorder changed (crate::variant).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<Sp<VariantSpec>>,
    /// The scaling sheets this patch goes with, by paths relative to the
    /// patch file; a command's `--pots`/`--max`/`--coefficients`/`--claims`
    /// win over them, and the built-in ER-1193 sheets stand in for any not named.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sheets: Option<SheetsSpec>,
}

/// `sheets:`: the patch's own scaling sheets, each a path relative to the patch file.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SheetsSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pots: Option<Sp<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_values: Option<Sp<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients: Option<Sp<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub claims: Option<Sp<String>>,
}

/// The computer the patch was drawn for. A `preset` fills in the rest; any
/// field given explicitly overrides the preset.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MachineSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<Sp<String>>,
    /// Volts that correspond to one machine unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_volts: Option<Sp<f64>>,
    /// The input gains the amplifiers offer (resistor ratios), e.g. [1, 4, 10].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gains: Option<Sp<Vec<f64>>>,
    /// |output| in machine units above which an amplifier is overloaded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overload: Option<Sp<f64>>,
}

/// One amplifier input: which signal and through which input resistor.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    pub from: Sp<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain: Option<Sp<f64>>,
}

impl InputSpec {
    pub fn new(from: impl Into<String>, gain: f64) -> Self {
        InputSpec {
            from: Sp::new(from.into()),
            gain: Some(Sp::new(gain)),
        }
    }
}

/// One element of the patchboard. Which fields apply depends on `kind`;
/// the validator rejects the others by name.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ElementSpec {
    /// The name used to wire to this element's output (e.g. `A12`, `P31`).
    pub id: Sp<String>,
    /// summer, inverter, integrator, pot, multiplier, function, noise,
    /// reference, timebase, comparator, switch, limiter, track_hold.
    pub kind: Sp<String>,
    /// The number printed on the machine's sheet (pot or amplifier number).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub number: Option<Sp<u32>>,
    /// Summer, inverter, integrator and multiplier inputs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Sp<Vec<Sp<InputSpec>>>>,
    /// The single input of a pot or function generator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<Sp<String>>,
    /// Pot setting, in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setting: Option<Sp<f64>>,
    /// Integrator initial output, machine units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ic: Option<Sp<f64>>,
    /// Integrator IC input (the output starts at minus this signal, as on the machine).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ic_from: Option<Sp<String>>,
    /// Function generator breakpoints `[x, y]`, x increasing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<Sp<Vec<[f64; 2]>>>,
    /// Noise: two-sided intensity q in machine units² · s (⟨n(t)n(t+τ)⟩ = q δ(τ)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<Sp<f64>>,
    /// Noise: the seed of its random sequence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<Sp<u64>>,
    /// Reference source: +1 or −1 machine unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<Sp<f64>>,
    /// Time base: output at the start of the run, machine units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Sp<f64>>,
    /// Time base: machine units per machine second.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<Sp<f64>>,
    /// Comparator: half-width h of the hysteresis band, machine units (the
    /// output rises to +1 when the input sum passes +h, falls to −1 below −h).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<Sp<f64>>,
    /// Switch and track-and-hold: the comparator whose relay drives it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<Sp<String>>,
    /// Limiter: the diode bounds `[lo, hi]` of its output, machine units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Sp<[f64; 2]>>,
    /// Scaling: the problem variable this output represents (its symbol in
    /// the max-value sheet, e.g. `Yd`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variable: Option<String>,
    /// Scaling: the physical value of one machine unit of this output (its max value).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Sp<f64>>,
    /// Scaling: physical units of the variable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<String>,
    /// Provenance: what the element represents, as printed (e.g. a pot definition).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub definition: Option<String>,
    /// Provenance: the equation the element serves, e.g. "Appendix A (1)".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub equation: Option<String>,
    /// Provenance: free text (readings, sign choices, origin of a generated element).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The recorder: which outputs get a pen.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderSpec {
    #[serde(default)]
    pub channels: Vec<Sp<ChannelSpec>>,
    /// X-Y plotters: one signal against another.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plotters: Vec<Sp<PlotterSpec>>,
}

/// An X-Y plotter: the pen follows `y` against `x` through the run.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlotterSpec {
    /// Element driving the X axis.
    pub x: Sp<String>,
    /// Element driving the Y axis.
    pub y: Sp<String>,
    /// Sheet title (default: the patch title).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// Output file name without `.png` (default `xy-N`, N from 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Sp<String>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// Element whose output is recorded.
    pub signal: Sp<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Physical units of the recorded quantity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<String>,
    /// Physical value of one machine unit (the max value of the scaling sheet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Sp<f64>>,
    /// Chart scale: physical units per division.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_division: Option<Sp<f64>>,
}

/// How the patch is run by default; the CLI can override each field.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// rk4 or dopri5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<Sp<String>>,
    /// Fixed step (rk4), machine seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<Sp<f64>>,
    /// Relative tolerance (dopri5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<Sp<f64>>,
    /// Absolute tolerance (dopri5), machine units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<Sp<f64>>,
    /// Largest step (dopri5), machine seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<Sp<f64>>,
    /// Recorder sampling interval, machine seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample: Option<Sp<f64>>,
    /// Machine seconds per problem second.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_scale: Option<Sp<f64>>,
    /// Hold interval of the noise generators, machine seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_clock: Option<Sp<f64>>,
    /// The mode sequence, e.g. IC 0 s, OP 10 s, HOLD 1 s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes: Option<Sp<Vec<Sp<ModeSpec>>>>,
    /// What the run's time is, as the strip chart's time axis names it
    /// (default `time, s`). An adjoint patch runs in t̄ = t₂ − t₁.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_axis: Option<String>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModeSpec {
    /// ic, op or hold.
    pub mode: Sp<String>,
    /// Machine seconds spent in this mode.
    pub duration: Sp<f64>,
}

/// One named overlay of a patch: what differs from the board above it.
/// Applied by [`crate::Patch::variant`]; every value keeps the line and
/// column it has in the overlay, so a bad value is reported there.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    /// How `--variant` names it: one word (letters, digits, `-`, `_`, `.`).
    pub name: Sp<String>,
    /// What the variant is and why it exists; shown by `anacomp variants`.
    pub description: Sp<String>,
    /// Replaces the patch title (default: the title with the variant's name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<Sp<String>>,
    /// Elements removed, by id (applied first).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub remove: Vec<Sp<String>>,
    /// Fields of existing elements replaced, by id (applied second).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub change: Vec<Sp<ElementChange>>,
    /// Elements added at the end of the board (applied last).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub add: Vec<Sp<ElementSpec>>,
    /// Machine fields replaced (the others are kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub machine: Option<Sp<MachineSpec>>,
    /// Run fields replaced (the others are kept; `modes` is replaced whole).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<Sp<RunSpec>>,
    /// Recorder lists replaced (a list given replaces the base's list).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorder: Option<Sp<RecorderChange>>,
}

/// The fields of an element that an overlay replaces. `id` picks the
/// element; every other field given replaces the element's own (a list such
/// as `inputs` is replaced whole). To rename an element or drop a field,
/// remove it and add it again.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ElementChange {
    pub id: Sp<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<Sp<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub number: Option<Sp<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Sp<Vec<Sp<InputSpec>>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<Sp<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setting: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ic: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ic_from: Option<Sp<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<Sp<Vec<[f64; 2]>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<Sp<u64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<Sp<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Sp<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variable: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Sp<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub definition: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub equation: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The recorder lists an overlay replaces.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderChange {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<Vec<Sp<ChannelSpec>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plotters: Option<Vec<Sp<PlotterSpec>>>,
}
