//! The linear state-space form of a patch as the claims read it: every
//! integrator of the part of the board that is linear (the mean-square
//! squarers and what they feed are cut off), the response of every amplifier
//! as a row over those states, the 10 × impulse as the initial state, and the
//! split into the weighting filter and the vehicle.

use std::collections::HashMap;

use anacomp_netlist::{ElementId, Linearity, Netlist, Part};
use anacomp_program::{Program, StateKind};
use nalgebra::{DMatrix, DVector};

use crate::ClaimsError;

/// One amplifier's output as a linear function of the states.
#[derive(Debug, Clone)]
pub struct Row {
    /// Machine units of the output per machine unit of each state.
    pub c: DVector<f64>,
    /// Physical value of one machine unit (the patch's `max`).
    pub max: f64,
    /// The max-value symbol it declares.
    pub variable: Option<String>,
    /// Sign of what it carries (+1 for `+x`, −1 for `−x`), from its definition.
    pub sign: f64,
    pub is_filter: bool,
}

/// ẋ = A x (+ B u), x(0) = x0, y = C x, in machine units and problem seconds.
#[derive(Debug, Clone)]
pub struct LinearBoard {
    /// Integrator ids, in state order.
    pub states: Vec<String>,
    pub a: DMatrix<f64>,
    /// The noise input's column: ẋ = A x + B n, n in machine units.
    pub b: DVector<f64>,
    /// The ICs (the 10 × impulse lives here).
    pub x0: DVector<f64>,
    /// Impulse area in machine units of the noise input: x0 = area · B.
    pub impulse: f64,
    /// Physical value of one machine unit of the noise input.
    pub input_max: f64,
    /// Indices of the filter's states and of the vehicle's.
    pub filter: Vec<usize>,
    pub vehicle: Vec<usize>,
    pub rows: HashMap<String, Row>,
    /// Amplifier ids in patch order (for listings).
    pub amplifiers: Vec<String>,
}

/// The sign an element's definition says it carries: `+x/x_m` or `−x/x_m`.
pub fn carried_sign(net: &Netlist, id: ElementId) -> Option<f64> {
    let d = net
        .element(id)
        .provenance
        .definition
        .as_deref()?
        .trim_start();
    match d.chars().next()? {
        '+' => Some(1.0),
        '−' | '-' => Some(-1.0),
        _ => None,
    }
}

/// The sign with which a pot's term enters the equation of the amplifier it
/// feeds: the sign its source carries, times the sign the amplifier carries,
/// times the amplifier's inversion. None when the pot feeds no amplifier, or
/// several, or an end has no signed definition.
pub fn term_sign(net: &Netlist, pot: &str) -> Option<f64> {
    let id = net.find(pot)?;
    let Part::Pot { input, .. } = net.element(id).part else {
        return None;
    };
    let targets: Vec<ElementId> = net
        .ids()
        .filter(|&e| match &net.element(e).part {
            Part::Summer { inputs } | Part::Integrator { inputs, .. } => {
                inputs.iter().any(|i| i.source == id)
            }
            Part::Inverter { input } => *input == id,
            // A limiter is an inverting summer with bounds: its terms carry
            // signs the same way.
            Part::Limiter { inputs, .. } => inputs.iter().any(|i| i.source == id),
            // The other elements carry no signed term of the pot.
            Part::Pot { .. }
            | Part::Multiplier { .. }
            | Part::Function { .. }
            | Part::Noise { .. }
            | Part::Reference { .. }
            | Part::TimeBase { .. }
            | Part::Comparator { .. }
            | Part::Switch { .. }
            | Part::TrackHold { .. } => false,
        })
        .collect();
    let [t] = targets[..] else { return None };
    Some(-carried_sign(net, input)? * carried_sign(net, t)?)
}

/// Every element's pot setting (0 for other elements), by element index.
pub fn settings_of(net: &Netlist) -> Vec<f64> {
    net.elements
        .iter()
        .map(|e| match e.part {
            Part::Pot { setting, .. } => setting,
            Part::Summer { .. }
            | Part::Inverter { .. }
            | Part::Integrator { .. }
            | Part::Multiplier { .. }
            | Part::Function { .. }
            | Part::Noise { .. }
            | Part::Reference { .. }
            | Part::TimeBase { .. }
            | Part::Comparator { .. }
            | Part::Switch { .. }
            | Part::Limiter { .. }
            | Part::TrackHold { .. } => 0.0,
        })
        .collect()
}

/// Sets a pot's setting in a netlist (signed: a negative setting is the pot
/// wired through an inverter, which is how the search turns a sign).
pub fn set_pot(net: &mut Netlist, pot: &str, value: f64) -> Result<(), ClaimsError> {
    let id = net
        .find(pot)
        .ok_or_else(|| ClaimsError::Board(format!("the patch has no pot {pot}")))?;
    match &mut net.elements[id.index()].part {
        Part::Pot { setting, .. } => {
            *setting = value;
            Ok(())
        }
        other => Err(ClaimsError::Board(format!(
            "{pot} is a {}, not a pot",
            other.kind().name()
        ))),
    }
}

/// A pot's setting.
pub fn pot_setting(net: &Netlist, pot: &str) -> Result<f64, ClaimsError> {
    let id = net
        .find(pot)
        .ok_or_else(|| ClaimsError::Board(format!("the patch has no pot {pot}")))?;
    match net.element(id).part {
        Part::Pot { setting, .. } => Ok(setting),
        ref other => Err(ClaimsError::Board(format!(
            "{pot} is a {}, not a pot",
            other.kind().name()
        ))),
    }
}

impl LinearBoard {
    /// Extracts the linear board. `filter` names the weighting filter's
    /// integrators; every other integrator is the vehicle's.
    pub fn new(net: &Netlist, filter: &[String]) -> Result<LinearBoard, ClaimsError> {
        Self::with_settings(net, filter, &settings_of(net))
    }

    /// The board with every pot at `settings[element index]` instead of its
    /// own (signed: a negative setting is the pot wired from the other sign).
    pub fn with_settings(
        net: &Netlist,
        filter: &[String],
        settings: &[f64],
    ) -> Result<LinearBoard, ClaimsError> {
        Self::check_time_scale(net)?;
        let tainted = Self::tainted(net);
        match Self::direct(net, filter, &tainted, settings)? {
            Some(b) => Ok(b),
            None => {
                let mut net = net.clone();
                for (i, e) in net.elements.iter_mut().enumerate() {
                    if let Part::Pot { setting, .. } = &mut e.part {
                        *setting = settings[i];
                    }
                }
                Self::via_compiler(&net, filter, &tainted)
            }
        }
    }

    fn check_time_scale(net: &Netlist) -> Result<(), ClaimsError> {
        if (net.run.time_scale - 1.0).abs() > 1e-12 {
            return Err(ClaimsError::Board(format!(
                "the claims read problem time as machine time; this patch has time scale {}",
                net.run.time_scale
            )));
        }
        Ok(())
    }

    /// Elements downstream of a nonlinear element — a multiplier, function
    /// generator or one of the switching family (cut off).
    fn tainted(net: &Netlist) -> Vec<bool> {
        let n = net.elements.len();
        let mut tainted: Vec<bool> = net
            .elements
            .iter()
            .map(|e| match e.kind().linearity() {
                Linearity::Product | Linearity::Nonlinear => true,
                Linearity::Linear | Linearity::Source => false,
            })
            .collect();
        // To a fixed point: taint crosses integrators and loops alike.
        let mut changed = true;
        while changed {
            changed = false;
            for i in 0..n {
                if !tainted[i]
                    && net.elements[i]
                        .part
                        .sources()
                        .iter()
                        .any(|s| tainted[s.index()])
                {
                    tainted[i] = true;
                    changed = true;
                }
            }
        }
        tainted
    }

    fn via_compiler(
        net: &Netlist,
        filter: &[String],
        tainted: &[bool],
    ) -> Result<LinearBoard, ClaimsError> {
        let keep: Vec<ElementId> = net
            .ids()
            .filter(|e| net.element(*e).kind().is_amplifier() && !tainted[e.index()])
            .collect();
        let cone = net.upstream_of(&keep);
        let prog = Program::compile(&cone).map_err(|e| ClaimsError::Board(e.to_string()))?;
        let lf = prog.linear_form().ok_or_else(|| {
            ClaimsError::Board("the linear part of the patch is not linear (a bug)".into())
        })?;
        if lf.n_noise != 1 {
            return Err(ClaimsError::Board(format!(
                "the claims need exactly one noise input in the linear part; it has {}",
                lf.n_noise
            )));
        }
        let slots: Vec<u32> = prog.state_slots().collect();
        let ns = lf.n_states;
        for k in 0..ns {
            if let StateKind::TimeBase { .. } = prog.state_kind(k) {
                return Err(ClaimsError::Board(
                    "a time base makes the board time-varying; the claims need constant coefficients".into(),
                ));
            }
        }
        let states: Vec<String> = slots.iter().map(|&s| prog.name(s).to_string()).collect();
        let mut a = DMatrix::zeros(ns, ns);
        let mut b = DVector::zeros(ns);
        let noise_col = lf.noise_col(0);
        for (i, row) in lf.derivs.iter().enumerate() {
            for &(c, v) in row {
                if (c as usize) < ns {
                    a[(i, c as usize)] = v;
                } else if c == noise_col {
                    b[i] = v;
                }
            }
        }
        let mut ws = prog.new_workspace();
        let mut y = vec![0.0; ns];
        prog.initial_state(&mut ws, &mut y)
            .map_err(|e| ClaimsError::Board(e.to_string()))?;
        let x0 = DVector::from_vec(y);
        let bb = b.dot(&b);
        let impulse = if bb > 0.0 { x0.dot(&b) / bb } else { 0.0 };
        let noise = cone
            .ids()
            .find(|e| matches!(cone.element(*e).part, Part::Noise { .. }))
            .expect("one noise element");
        let input_max = cone.element(noise).scale.as_ref().map_or(1.0, |s| s.max);
        let filter_idx: Vec<usize> = filter
            .iter()
            .map(|f| {
                states.iter().position(|s| s == f).ok_or_else(|| {
                    ClaimsError::Board(format!(
                        "the filter integrator {f} is not a state of the patch"
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let vehicle: Vec<usize> = (0..ns).filter(|i| !filter_idx.contains(i)).collect();
        let mut rows = HashMap::new();
        let mut amplifiers = Vec::new();
        for e in cone.ids() {
            let el = cone.element(e);
            if !el.kind().is_amplifier() {
                continue;
            }
            let mut c = DVector::zeros(ns);
            for &(col, v) in &lf.rows[e.index()] {
                if (col as usize) < ns {
                    c[col as usize] = v;
                }
            }
            let is_filter = (0..ns).all(|j| c[j] == 0.0 || filter_idx.contains(&j));
            let (max, variable) = el
                .scale
                .as_ref()
                .map_or((1.0, None), |s| (s.max, s.variable.clone()));
            rows.insert(
                el.name.clone(),
                Row {
                    c,
                    max,
                    variable,
                    sign: carried_sign(&cone, e).unwrap_or(1.0),
                    is_filter,
                },
            );
            amplifiers.push(el.name.clone());
        }
        Ok(LinearBoard {
            states,
            a,
            b,
            x0,
            impulse,
            input_max,
            filter: filter_idx,
            vehicle,
            rows,
            amplifiers,
        })
    }

    /// The linear form straight from the netlist, in element order (the
    /// compiler's state order), for boards without algebraic loops, IC
    /// inputs or constants: a few microseconds where compiling takes a third
    /// of a millisecond, which is what lets the search score thousands of
    /// boards. None: use the compiler.
    fn direct(
        net: &Netlist,
        filter: &[String],
        tainted: &[bool],
        settings: &[f64],
    ) -> Result<Option<LinearBoard>, ClaimsError> {
        let n = net.elements.len();
        let mut state_of = vec![usize::MAX; n];
        let mut states = Vec::new();
        let mut noise = None;
        for (i, e) in net.elements.iter().enumerate() {
            if tainted[i] {
                continue;
            }
            match &e.part {
                Part::Integrator { ic, .. } => {
                    if matches!(ic, anacomp_netlist::Ic::From(_)) {
                        return Ok(None);
                    }
                    state_of[i] = states.len();
                    states.push(i);
                }
                Part::Noise { .. } if noise.replace(i).is_some() => return Ok(None),
                Part::Reference { .. } | Part::TimeBase { .. } => return Ok(None),
                // Algebraic elements: ordered below, where a nonlinear one
                // sends the board to the compiler.
                Part::Noise { .. }
                | Part::Summer { .. }
                | Part::Inverter { .. }
                | Part::Pot { .. }
                | Part::Multiplier { .. }
                | Part::Function { .. }
                | Part::Comparator { .. }
                | Part::Switch { .. }
                | Part::Limiter { .. }
                | Part::TrackHold { .. } => {}
            }
        }
        let Some(noise) = noise else { return Ok(None) };
        let ns = states.len();
        // Evaluation order of the algebraic elements: sources first; a cycle
        // (an algebraic loop) sends the board to the compiler.
        let mut order = Vec::with_capacity(n);
        let mut mark = vec![0u8; n];
        for root in 0..n {
            if tainted[root] || mark[root] != 0 {
                continue;
            }
            let mut stack = vec![(root, false)];
            while let Some((i, done)) = stack.pop() {
                if done {
                    mark[i] = 2;
                    order.push(i);
                    continue;
                }
                match mark[i] {
                    2 => continue,
                    1 => return Ok(None),
                    _ => {}
                }
                mark[i] = 1;
                stack.push((i, true));
                if state_of[i] == usize::MAX && i != noise {
                    for s in net.elements[i].part.sources() {
                        match mark[s.index()] {
                            0 => stack.push((s.index(), false)),
                            1 => return Ok(None),
                            _ => {}
                        }
                    }
                }
            }
        }
        // Rows over [states…, noise], one column per element.
        let mut rows = DMatrix::<f64>::zeros(ns + 1, n);
        let mut acc = DVector::<f64>::zeros(ns + 1);
        for &i in &order {
            acc.fill(0.0);
            if state_of[i] != usize::MAX {
                acc[state_of[i]] = 1.0;
            } else if i == noise {
                acc[ns] = 1.0;
            } else {
                let mut add = |src: ElementId, k: f64| acc.axpy(k, &rows.column(src.index()), 1.0);
                match &net.elements[i].part {
                    Part::Summer { inputs } => {
                        for x in inputs {
                            add(x.source, -x.gain);
                        }
                    }
                    Part::Inverter { input } => add(*input, -1.0),
                    Part::Pot { input, .. } => add(*input, settings[i]),
                    // Not a linear algebraic element (states, the noise and
                    // sources were taken above): the compiler's path.
                    Part::Integrator { .. }
                    | Part::Noise { .. }
                    | Part::Reference { .. }
                    | Part::TimeBase { .. }
                    | Part::Multiplier { .. }
                    | Part::Function { .. }
                    | Part::Comparator { .. }
                    | Part::Switch { .. }
                    | Part::Limiter { .. }
                    | Part::TrackHold { .. } => return Ok(None),
                }
            }
            rows.set_column(i, &acc);
        }
        let mut a = DMatrix::zeros(ns, ns);
        let mut b = DVector::zeros(ns);
        let mut x0 = DVector::zeros(ns);
        for (k, &i) in states.iter().enumerate() {
            let Part::Integrator { inputs, ic } = &net.elements[i].part else {
                unreachable!("states are integrators")
            };
            if let anacomp_netlist::Ic::Value(v) = ic {
                x0[k] = *v;
            }
            acc.fill(0.0);
            for x in inputs {
                if tainted[x.source.index()] {
                    return Ok(None);
                }
                acc.axpy(-x.gain, &rows.column(x.source.index()), 1.0);
            }
            for j in 0..ns {
                a[(k, j)] = acc[j];
            }
            b[k] = acc[ns];
        }
        let names: Vec<String> = states
            .iter()
            .map(|&i| net.elements[i].name.clone())
            .collect();
        let filter_idx: Vec<usize> = filter
            .iter()
            .map(|f| {
                names.iter().position(|s| s == f).ok_or_else(|| {
                    ClaimsError::Board(format!(
                        "the filter integrator {f} is not a state of the patch"
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let vehicle: Vec<usize> = (0..ns).filter(|i| !filter_idx.contains(i)).collect();
        let mut out_rows = HashMap::new();
        let mut amplifiers = Vec::new();
        for e in net.ids() {
            let i = e.index();
            let el = net.element(e);
            if tainted[i] || !el.kind().is_amplifier() {
                continue;
            }
            let c = rows
                .view((0, i), (ns, 1))
                .clone_owned()
                .column(0)
                .into_owned();
            let is_filter = (0..ns).all(|j| c[j] == 0.0 || filter_idx.contains(&j));
            let (max, variable) = el
                .scale
                .as_ref()
                .map_or((1.0, None), |s| (s.max, s.variable.clone()));
            out_rows.insert(
                el.name.clone(),
                Row {
                    c,
                    max,
                    variable,
                    sign: carried_sign(net, e).unwrap_or(1.0),
                    is_filter,
                },
            );
            amplifiers.push(el.name.clone());
        }
        let bb = b.dot(&b);
        let impulse = if bb > 0.0 { x0.dot(&b) / bb } else { 0.0 };
        let input_max = net.elements[noise].scale.as_ref().map_or(1.0, |s| s.max);
        Ok(Some(LinearBoard {
            states: names,
            a,
            b,
            x0,
            impulse,
            input_max,
            filter: filter_idx,
            vehicle,
            rows: out_rows,
            amplifiers,
        }))
    }

    /// The board through the compiler, whatever the patch (the tests check
    /// that it agrees with the direct form).
    pub fn compiled(net: &Netlist, filter: &[String]) -> Result<LinearBoard, ClaimsError> {
        Self::check_time_scale(net)?;
        Self::via_compiler(net, filter, &Self::tainted(net))
    }

    /// The board by the direct form only (None where it needs the compiler).
    pub fn direct_only(
        net: &Netlist,
        filter: &[String],
    ) -> Result<Option<LinearBoard>, ClaimsError> {
        Self::check_time_scale(net)?;
        Self::direct(net, filter, &Self::tainted(net), &settings_of(net))
    }

    pub fn row(&self, name: &str) -> Result<&Row, ClaimsError> {
        self.rows.get(name).ok_or_else(|| {
            ClaimsError::Board(format!(
                "{name} is not an amplifier of the linear part of the patch"
            ))
        })
    }

    /// The vehicle block of A.
    pub fn a_vehicle(&self) -> DMatrix<f64> {
        let v = &self.vehicle;
        DMatrix::from_fn(v.len(), v.len(), |i, j| self.a[(v[i], v[j])])
    }

    /// Index of a state.
    pub fn state(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s == name)
    }
}
