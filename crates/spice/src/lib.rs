//! An anacomp patch as a SPICE circuit (a sibling of the recorder at the
//! output end of the pipeline: it reads a validated [`Netlist`] and writes
//! text for ngspice).
//!
//! The circuit is the machine's own electronics, in volts: every summer,
//! inverter and integrator is an inverting operational amplifier (a
//! voltage-controlled voltage source of large open-loop gain from its summing
//! junction), an input of gain g is a resistor R0/g into that junction, a
//! summer's feedback is R0 and an integrator's is C0 = 1 s / R0, so one
//! machine second is R0·C0. A pot is an ideal buffered divider (the
//! hardware's pots were set under load, so the setting is the ratio the
//! amplifier sees), a reference is a ±V_ref source, a multiplier is
//! v(a)·v(b)/V_ref, a function generator its breakpoint table in volts, a
//! noise generator the exact held sequence anacomp uses, as a PWL source,
//! and a time base an integrator of −V_ref.
//!
//! The deck starts from the ICs given (SPICE's `uic` transient). A run that
//! is one OP segment (after IC segments at its start) needs nothing more. Any
//! other mode sequence gets the machine's mode relays: a switch in each
//! integrator input, closed in OP, and an IC network (an input and a feedback
//! resistor to the IC voltage), closed in IC, driven by two control sources.

use std::fmt::Write as _;

use anacomp_netlist::{ElementId, Ic, Mode, ModeSegment, Netlist, Part};

#[derive(Debug, Clone, PartialEq)]
pub struct DeckOptions {
    /// Feedback resistor (ohms); an input of gain g is R0/g.
    pub r0: f64,
    /// Open-loop gain of each operational amplifier.
    pub open_loop_gain: f64,
    /// The mode sequence to simulate (machine seconds), from t = 0.
    pub modes: Vec<ModeSegment>,
    /// The IC network's resistors (ohms): in IC mode an integrator settles to
    /// its IC with time constant `ic_resistor`·C0.
    pub ic_resistor: f64,
    /// Output interval, machine seconds (the recorder's sampling interval).
    pub step: f64,
    /// The simulator's largest internal step, machine seconds.
    pub max_step: f64,
    /// Initial output of each state element (machine units), indexed by
    /// element; read for integrators, time bases and comparators (their
    /// relay's first position, ±1).
    pub initial: Vec<f64>,
    /// Held values (machine units) of each noise generator, one per noise
    /// clock period from t = 0, and that period (machine seconds).
    pub noise: Vec<(ElementId, Vec<f64>)>,
    pub noise_clock: f64,
    /// Signals written to the data file, in order.
    pub save: Vec<ElementId>,
    /// The data file ngspice writes (`wrdata`), relative to where it runs.
    pub data_file: String,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpiceError {
    #[error("`{element}` is a noise generator with no held values given for the deck")]
    NoNoiseValues { element: String },
    #[error("the initial values cover {given} elements, the patch has {elements}")]
    InitialLength { given: usize, elements: usize },
    #[error("invalid deck option: {0}")]
    Options(String),
}

/// A SPICE deck and the node of each saved signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Deck {
    pub text: String,
    /// (signal, node name), in the order of the data file's columns.
    pub saved: Vec<(ElementId, String)>,
}

/// The node name of an element's output: its index keeps names unique, its
/// name (reduced to what every SPICE accepts) keeps the deck readable.
pub fn node(net: &Netlist, id: ElementId) -> String {
    let clean: String = net
        .name(id)
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("n{}_{}", id.0, clean)
}

/// A number as SPICE reads it: full precision, no unit suffix (a bare `m`
/// would be milli, `meg` mega).
fn num(x: f64) -> String {
    // −0 (a negated zero IC) reads as plain 0.
    format!("{:e}", if x == 0.0 { 0.0 } else { x })
}

/// One comment line (SPICE comments end at the line's end).
fn comment(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

/// Writes a long list of values as SPICE continuation lines.
fn wrap(out: &mut String, head: &str, items: &[String]) {
    let mut line = head.to_string();
    for it in items {
        if line.len() + it.len() > 100 {
            let _ = writeln!(out, "{line}");
            line = "+".to_string();
        }
        line.push(' ');
        line.push_str(it);
    }
    let _ = writeln!(out, "{line}");
}

/// The deck of `net`: its circuit, the mode relays when the modes need
/// them, the transient over the modes and the `wrdata` of the saved signals.
pub fn deck(net: &Netlist, o: &DeckOptions) -> Result<Deck, SpiceError> {
    if o.initial.len() != net.elements.len() {
        return Err(SpiceError::InitialLength {
            given: o.initial.len(),
            elements: net.elements.len(),
        });
    }
    for (what, v) in [
        ("r0", o.r0),
        ("open-loop gain", o.open_loop_gain),
        (
            "the modes' total duration",
            o.modes.iter().map(|m| m.duration).sum(),
        ),
        ("ic_resistor", o.ic_resistor),
        ("step", o.step),
        ("max_step", o.max_step),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(SpiceError::Options(format!(
                "{what} must be positive, got {v}"
            )));
        }
    }
    let vref = net.machine.reference_volts;
    let c0 = 1.0 / o.r0;
    let a = num(o.open_loop_gain);
    // Leading IC segments are the capacitors' ICs; one OP segment after them
    // needs no relays.
    let rest: Vec<Mode> = o
        .modes
        .iter()
        .map(|m| m.mode)
        .skip_while(|&m| m == Mode::Ic)
        .collect();
    let relays = rest != [Mode::Op];
    let t_stop: f64 = o.modes.iter().map(|m| m.duration).sum();
    let ctx = Ctx {
        vref,
        c0,
        a: a.clone(),
        relays,
        r_ic: o.ic_resistor,
    };
    let mut d = String::new();
    let _ = writeln!(d, "* {}", comment(&net.title));
    let _ = writeln!(
        d,
        "* anacomp patch `{}` as the machine's circuit: reference {vref} V (1 machine unit),",
        comment(&net.file.name)
    );
    let _ = writeln!(
        d,
        "* R0 = {} ohm, C0 = {} F (R0·C0 = 1 machine second), op-amp open-loop gain {a}.",
        num(o.r0),
        num(c0)
    );
    let _ = writeln!(
        d,
        "* Node voltages are volts: divide by {vref} for machine units."
    );
    let mut neg_ref = false;
    for (i, e) in net.elements.iter().enumerate() {
        let id = ElementId(i as u32);
        let out = node(net, id);
        let _ = writeln!(d);
        let mut head = format!("* {} ({})", comment(&e.name), e.kind().name());
        if let Some(n) = e.number {
            let _ = write!(head, " no. {n}");
        }
        if let Some(def) = &e.provenance.definition {
            let _ = write!(head, ": {}", comment(def));
        }
        let _ = writeln!(d, "{head}");
        // An inverting amplifier: its inputs into the summing junction, the op-amp.
        let amplifier = |d: &mut String, inputs: &[(ElementId, f64)], feedback: &str| {
            let sj = format!("sj{}", id.0);
            for (j, &(src, g)) in inputs.iter().enumerate() {
                let _ = writeln!(d, "R{}_{j} {} {sj} {}", id.0, node(net, src), num(o.r0 / g));
            }
            let _ = writeln!(d, "{feedback}");
            let _ = writeln!(d, "E{} {out} 0 0 {sj} {a}", id.0);
            sj
        };
        match &e.part {
            Part::Summer { inputs } => {
                let ins: Vec<_> = inputs.iter().map(|x| (x.source, x.gain)).collect();
                amplifier(
                    &mut d,
                    &ins,
                    &format!("Rf{} {out} sj{} {}", id.0, id.0, num(o.r0)),
                );
            }
            Part::Inverter { input } => {
                amplifier(
                    &mut d,
                    &[(*input, 1.0)],
                    &format!("Rf{} {out} sj{} {}", id.0, id.0, num(o.r0)),
                );
            }
            Part::Integrator { inputs, ic } => {
                let ins: Vec<(String, f64)> = inputs
                    .iter()
                    .map(|x| (node(net, x.source), o.r0 / x.gain))
                    .collect();
                let ic = match ic {
                    Ic::Value(v) => IcSource::Value(*v),
                    Ic::From(s) => IcSource::Node(node(net, *s)),
                };
                state_amplifier(&mut d, id.0, &out, &ins, ic, o.initial[i], &ctx);
            }
            Part::TimeBase { rate, start } => {
                // An integrator of −V_ref: −∫ rate·(−1) dt from its start.
                neg_ref = true;
                if *rate == 0.0 {
                    let _ = writeln!(d, "V{} {out} 0 DC {}", id.0, num(o.initial[i] * vref));
                } else {
                    // A negative rate reads +V_ref instead.
                    let rail = if *rate > 0.0 { "negref" } else { "posref" };
                    state_amplifier(
                        &mut d,
                        id.0,
                        &out,
                        &[(rail.to_string(), o.r0 / rate.abs())],
                        IcSource::Value(*start),
                        o.initial[i],
                        &ctx,
                    );
                }
            }
            Part::Pot { setting, input, .. } => {
                let _ = writeln!(
                    d,
                    "E{} {out} 0 {} 0 {}",
                    id.0,
                    node(net, *input),
                    num(*setting)
                );
            }
            Part::Reference { value } => {
                let _ = writeln!(d, "V{} {out} 0 DC {}", id.0, num(value * vref));
            }
            Part::Multiplier { a: x, b: y } => {
                let _ = writeln!(
                    d,
                    "B{} {out} 0 V = v({})*v({})/{}",
                    id.0,
                    node(net, *x),
                    node(net, *y),
                    num(vref)
                );
            }
            Part::Function { input, table } => {
                // Constant beyond the end points, as anacomp's tables are.
                let (lo, hi) = (table[0].0, table[table.len() - 1].0);
                let mut items = vec![format!(
                    "B{} {out} 0 V = {}*pwl(max(min(v({})/{}, {}), {}),",
                    id.0,
                    num(vref),
                    node(net, *input),
                    num(vref),
                    num(hi),
                    num(lo)
                )];
                let pts: Vec<String> = table
                    .iter()
                    .map(|&(x, y)| format!("{}, {}", num(x), num(y)))
                    .collect();
                items.push(pts.join(", "));
                items.push(")".into());
                let head = items.remove(0);
                wrap(&mut d, &head, &items);
            }
            Part::Comparator { inputs, hysteresis } => {
                // The input sum as a B-source, a voltage-controlled switch
                // with the hysteresis band (on above +h, off below −h, as
                // ngspice's VH), and the ±V_ref output from the switch.
                let sum: Vec<String> = inputs
                    .iter()
                    .map(|x| format!("{}*v({})", num(x.gain), node(net, x.source)))
                    .collect();
                let _ = writeln!(d, "Bsig{} sig{} 0 V = {}", id.0, id.0, sum.join(" + "));
                let _ = writeln!(
                    d,
                    ".model SWC{} SW(VT=0 VH={} RON=1e-3 ROFF=1e12)",
                    id.0,
                    num(hysteresis * vref)
                );
                let _ = writeln!(d, "Vq{} qhi{} 0 DC 1", id.0, id.0);
                let first = if o.initial[i] > 0.0 { "ON" } else { "OFF" };
                let _ = writeln!(
                    d,
                    "S{} qhi{} q{} sig{} 0 SWC{} {first}",
                    id.0, id.0, id.0, id.0, id.0
                );
                let _ = writeln!(d, "Rq{} q{} 0 1e6", id.0, id.0);
                let _ = writeln!(
                    d,
                    "B{} {out} 0 V = v(q{}) > 0.5 ? {} : {}",
                    id.0,
                    id.0,
                    num(vref),
                    num(-vref)
                );
            }
            Part::Switch {
                control,
                a: x,
                b: y,
            } => {
                // Relay contacts: the first input while the comparator is high.
                let _ = writeln!(
                    d,
                    "B{} {out} 0 V = v({}) > 0 ? v({}) : v({})",
                    id.0,
                    node(net, *control),
                    node(net, *x),
                    node(net, *y)
                );
            }
            Part::Limiter { inputs, lo, hi } => {
                // The inverting summer's output between its diode bounds.
                let sum: Vec<String> = inputs
                    .iter()
                    .map(|x| format!("{}*v({})", num(x.gain), node(net, x.source)))
                    .collect();
                let _ = writeln!(
                    d,
                    "B{} {out} 0 V = min(max(-({}), {}), {})",
                    id.0,
                    sum.join(" + "),
                    num(lo * vref),
                    num(hi * vref)
                );
            }
            Part::TrackHold { input, control } => {
                // A switch closed while the comparator is high charges the
                // hold capacitor through 1 ohm (1 ns), a buffer reads it.
                let _ = writeln!(d, ".model SWT{} SW(VT=0 VH=0 RON=1 ROFF=1e12)", id.0);
                let _ = writeln!(
                    d,
                    "S{} {} hold{} {} 0 SWT{}",
                    id.0,
                    node(net, *input),
                    id.0,
                    node(net, *control),
                    id.0
                );
                let _ = writeln!(d, "Ch{} hold{} 0 1e-9", id.0, id.0);
                let _ = writeln!(d, "E{} {out} 0 hold{} 0 1", id.0, id.0);
            }
            Part::Noise { .. } => {
                let held = o
                    .noise
                    .iter()
                    .find(|(n, _)| *n == id)
                    .map(|(_, v)| v)
                    .ok_or_else(|| SpiceError::NoNoiseValues {
                        element: e.name.clone(),
                    })?;
                if held.iter().all(|&v| v == held[0]) {
                    // A silent generator (intensity 0, as in the impulse runs).
                    let _ = writeln!(d, "V{} {out} 0 DC {}", id.0, num(held[0] * vref));
                    continue;
                }
                // Each value held over its clock period. A change is a short ramp
                // just after the tick, so a sample on the tick reads the value
                // before it, as anacomp's do. SPICE merges breakpoints closer than
                // 5e-5 of its largest step, so the ramp is no shorter than 2e-4 of it.
                let c = o.noise_clock;
                let rise = (c * 1e-6).max(o.max_step * 2e-4);
                let mut pts = Vec::with_capacity(2 * held.len());
                pts.push(format!("0e0 {}", num(held[0] * vref)));
                for k in 1..held.len() {
                    if held[k] == held[k - 1] {
                        continue;
                    }
                    let tk = k as f64 * c;
                    pts.push(format!("{} {}", num(tk), num(held[k - 1] * vref)));
                    pts.push(format!("{} {}", num(tk + rise), num(held[k] * vref)));
                }
                wrap(&mut d, &format!("V{} {out} 0 PWL(", id.0), &pts);
                let _ = writeln!(d, "+ )");
            }
        }
    }
    if neg_ref {
        let _ = writeln!(d);
        let _ = writeln!(d, "* the reference rails that feed the time bases");
        let _ = writeln!(d, "Vnegref negref 0 DC {}", num(-vref));
        let _ = writeln!(d, "Vposref posref 0 DC {}", num(vref));
    }
    if relays {
        let _ = writeln!(d);
        let _ = writeln!(
            d,
            "* the mode relays: opctl is 1 V in OP, icctl 1 V in IC (both 0 in HOLD)"
        );
        let _ = writeln!(d, ".model relay SW(VT=0.5 VH=0 RON=1e-6 ROFF=1e18)");
        let rise = o.max_step * 2e-4;
        for (name, node, mode) in [("Vopctl", "opctl", Mode::Op), ("Vicctl", "icctl", Mode::Ic)] {
            let level = |m: Mode| if m == mode { "1" } else { "0" };
            let mut pts = vec![format!("0e0 {}", level(o.modes[0].mode))];
            let mut t = 0.0;
            for w in o.modes.windows(2) {
                t += w[0].duration;
                if level(w[0].mode) != level(w[1].mode) {
                    // The switch takes effect just after the boundary, so a sample
                    // on it reads the state before, as anacomp's do.
                    pts.push(format!("{} {}", num(t), level(w[0].mode)));
                    pts.push(format!("{} {}", num(t + rise), level(w[1].mode)));
                }
            }
            wrap(&mut d, &format!("{name} {node} 0 PWL("), &pts);
            let _ = writeln!(d, "+ )");
        }
    }
    let saved: Vec<(ElementId, String)> = o.save.iter().map(|&s| (s, node(net, s))).collect();
    let vecs: Vec<String> = saved.iter().map(|(_, n)| format!("v({n})")).collect();
    let _ = writeln!(d);
    let _ = writeln!(d, ".options reltol=1e-7 abstol=1e-15 vntol=1e-9");
    let _ = writeln!(
        d,
        ".tran {} {} 0 {} uic",
        num(o.step),
        num(t_stop),
        num(o.max_step)
    );
    let _ = writeln!(d, ".control");
    let _ = writeln!(d, "run");
    wrap(&mut d, "linearize", &vecs);
    let _ = writeln!(d, "set wr_singlescale");
    let _ = writeln!(d, "set wr_vecnames");
    let _ = writeln!(d, "option numdgt=12");
    wrap(&mut d, &format!("wrdata {}", o.data_file), &vecs);
    let _ = writeln!(d, ".endc");
    let _ = writeln!(d, ".end");
    Ok(Deck { text: d, saved })
}

/// What every state amplifier needs to know of the deck.
struct Ctx {
    vref: f64,
    c0: f64,
    /// The op-amps' open-loop gain, as written.
    a: String,
    relays: bool,
    r_ic: f64,
}

/// Where an integrator's IC comes from in IC mode.
enum IcSource {
    /// This output, in machine units.
    Value(f64),
    /// Minus this node's voltage (the hardware's IC input).
    Node(String),
}

/// An integrator (or time base) on the machine: input resistors into the
/// summing junction, the feedback capacitor charged to `initial` (machine
/// units), the op-amp; with relays, each input through a switch closed in OP
/// and the IC network through switches closed in IC.
fn state_amplifier(
    d: &mut String,
    i: u32,
    out: &str,
    inputs: &[(String, f64)],
    ic: IcSource,
    initial: f64,
    c: &Ctx,
) {
    let sj = format!("sj{i}");
    for (j, (src, r)) in inputs.iter().enumerate() {
        if c.relays {
            let _ = writeln!(d, "R{i}_{j} {src} m{i}_{j} {}", num(*r));
            let _ = writeln!(d, "S{i}_{j} m{i}_{j} {sj} opctl 0 relay");
        } else {
            let _ = writeln!(d, "R{i}_{j} {src} {sj} {}", num(*r));
        }
    }
    let _ = writeln!(
        d,
        "C{i} {out} {sj} {} IC={}",
        num(c.c0),
        num(initial * c.vref)
    );
    let _ = writeln!(d, "E{i} {out} 0 0 {sj} {}", c.a);
    if c.relays {
        // In IC the amplifier is an inverter of the IC voltage with a time
        // constant r_ic·C0.
        let icv = match ic {
            IcSource::Value(v) => {
                let _ = writeln!(d, "Vic{i} icv{i} 0 DC {}", num(-v * c.vref));
                format!("icv{i}")
            }
            IcSource::Node(n) => n,
        };
        let _ = writeln!(d, "Ric{i} {icv} icm{i} {}", num(c.r_ic));
        let _ = writeln!(d, "Sic{i} icm{i} {sj} icctl 0 relay");
        let _ = writeln!(d, "Rfic{i} {out} icf{i} {}", num(c.r_ic));
        let _ = writeln!(d, "Sfic{i} icf{i} {sj} icctl 0 relay");
    }
}

/// Reads ngspice's `wrdata` output (one time column, then one per saved
/// vector, a header line of names): (time, rows of values in volts).
pub fn read_data(text: &str, columns: usize) -> Result<(Vec<f64>, Vec<Vec<f64>>), String> {
    let mut time = Vec::new();
    let mut rows = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.is_empty() {
            continue;
        }
        let parsed: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
        let Ok(v) = parsed else {
            if ln == 0 {
                continue; // the header of vector names
            }
            return Err(format!("line {}: not a row of numbers: {line}", ln + 1));
        };
        if v.len() != columns + 1 {
            return Err(format!(
                "line {}: {} columns, expected {} (time and {columns} signals)",
                ln + 1,
                v.len(),
                columns + 1
            ));
        }
        time.push(v[0]);
        rows.push(v[1..].to_vec());
    }
    if time.is_empty() {
        return Err("no data rows".into());
    }
    Ok((time, rows))
}

#[cfg(test)]
mod tests;
