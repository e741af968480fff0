//! The console's machine: one shared state (the pots, the mode switch, the
//! latched overload lamps, what the scope and the statistics look at) that
//! every browser tab operates, as several people would stand at one
//! analog computer. Requests change it under a mutex and return at once;
//! the rep-op driver ([`crate::repop`]) and the statistics worker
//! ([`crate::live`]) are woken to compute from a snapshot of it, off the
//! lock, and publish what they computed to every tab.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Instant;

use anacomp_netlist::{validate, ElementId, Netlist, Part, ValidateOptions};
use anacomp_patch::Patch;
use anacomp_run::Solver;
use serde::Serialize;
use serde_json::json;
use tokio::sync::{broadcast, watch};

use crate::live::{default_stats, StatsConfig};
use crate::panel::{self, Panel};
use crate::protocol::{ClientMsg, ModeSwitch, Refusal, SaveTarget, MAX_DESCRIPTION_CHARS};
use crate::save;
use crate::variants::{self, PotChange};

/// The newest of a stream of JSON messages (repetitions, statistics).
pub type Latest = watch::Receiver<Option<Arc<str>>>;

/// A request the machine would not carry out, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused {
    pub code: Refusal,
    pub message: String,
}

impl Refused {
    pub fn new(code: Refusal, message: impl Into<String>) -> Self {
        Refused {
            code,
            message: message.into(),
        }
    }
}

/// What a carried-out request answers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ack {
    /// The first repetition that sees the request's effect.
    pub rep: u64,
    /// The settings' version after it (bumped by every pot change).
    pub settings: u64,
    /// What a save wrote.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saved: Option<String>,
    /// The optimisation a request started, cancelled or applied.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimize: Option<u64>,
}

/// The last full run, kept for the recorder's chart of it.
pub struct LastRun {
    pub net: Netlist,
    pub run: anacomp_run::Run,
    pub rep: u64,
    pub single: bool,
}

pub(crate) struct State {
    pub patch: Patch,
    pub variant: Option<String>,
    /// The variant's netlist, pots as written.
    pub net: Netlist,
    pub panel: Arc<Panel>,
    /// Sheet order.
    pub pots: Vec<ElementId>,
    pub settings: Vec<f64>,
    pub settings_version: u64,
    pub mode: ModeSwitch,
    pub single_pending: bool,
    pub ic_dirty: bool,
    pub amps: Vec<ElementId>,
    pub lamps: Vec<bool>,
    pub scope: Vec<ElementId>,
    pub xy: Option<(ElementId, ElementId)>,
    pub stats: StatsConfig,
    /// Bumped by anything the statistics depend on.
    pub stats_version: u64,
    /// When the oldest change not yet reflected in the statistics came.
    pub stats_pending_since: Option<Instant>,
    /// The number the next repetition gets.
    pub next_rep: u64,
    pub clients: usize,
    pub last_run: Option<Arc<LastRun>>,
    pub shutdown: bool,
    /// The optimiser: the search in progress, the last optimum.
    pub opt: crate::optimise::OptState,
}

impl State {
    /// The netlist with the current pot settings.
    pub fn current_net(&self) -> Netlist {
        let mut net = self.net.clone();
        for (&id, &v) in self.pots.iter().zip(&self.settings) {
            if let Part::Pot { setting, .. } = &mut net.elements[id.index()].part {
                *setting = v;
            }
        }
        net
    }

    fn find(&self, name: &str) -> Option<ElementId> {
        self.net.find(name)
    }

    fn pot_index(&self, name: &str) -> Option<usize> {
        self.pots.iter().position(|&id| self.net.name(id) == name)
    }

    pub fn lit(&self) -> Vec<String> {
        self.amps
            .iter()
            .zip(&self.lamps)
            .filter(|(_, &l)| l)
            .map(|(&id, _)| self.net.name(id).to_string())
            .collect()
    }

    /// The dynamic state, as `welcome`, `panel` and `state` carry it.
    pub fn view(&self) -> serde_json::Value {
        json!({
            "mode": self.mode,
            "settings": self.settings,
            "settings_version": self.settings_version,
            "lamps": self.lit(),
            "scope": self.scope.iter().map(|&id| self.net.name(id)).collect::<Vec<_>>(),
            "xy": self.xy.map(|(x, y)| [self.net.name(x), self.net.name(y)]),
            "stats": self.stats,
            "next_rep": self.next_rep,
            "variant": self.variant,
        })
    }
}

/// How the console is set up (resolved from the command line).
pub struct Setup {
    pub patch: PathBuf,
    pub variant: Option<String>,
    /// Target repetitions per second.
    pub rate: f64,
    /// Statistics overrides; `None` lets the console choose.
    pub input: Option<String>,
    pub outputs: Vec<String>,
    pub intensity: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The patch or variant does not load; the text is the rendered diagnostic.
    #[error("{0}")]
    Patch(String),
    #[error("{0}")]
    Setup(String),
}

pub struct Console {
    pub path: PathBuf,
    pub(crate) st: Mutex<State>,
    /// Wakes the rep-op driver.
    pub(crate) rep_cv: Condvar,
    /// Wakes the statistics worker.
    pub(crate) stats_cv: Condvar,
    pub(crate) frames: watch::Sender<Option<Arc<str>>>,
    pub(crate) stats_out: watch::Sender<Option<Arc<str>>>,
    pub(crate) events: broadcast::Sender<Arc<str>>,
    pub rate: f64,
    pub(crate) integrator: Solver,
}

/// The solver the repetitions use: the patch's own.
fn integrator_of(net: &Netlist) -> Solver {
    net.run.solver
}

fn method_text(i: Solver) -> String {
    i.to_string()
}

fn load_variant(patch: &Patch, name: Option<&str>) -> Result<Netlist, OpenError> {
    let p = variants::apply(patch, name).map_err(OpenError::Patch)?;
    let (net, _warnings) =
        validate(&p, ValidateOptions::default()).map_err(|e| OpenError::Patch(e.to_string()))?;
    anacomp_program::Program::compile(&net).map_err(|e| OpenError::Patch(e.to_string()))?;
    Ok(net)
}

impl Console {
    /// Loads the patch (the only file the console reads) and sets the machine up.
    pub fn open(setup: Setup) -> Result<Arc<Console>, OpenError> {
        if !(setup.rate > 0.0 && setup.rate <= 1000.0) {
            return Err(OpenError::Setup(format!(
                "--rate must be in (0, 1000] repetitions per second, got {}",
                setup.rate
            )));
        }
        let patch =
            anacomp_patch::load_file(&setup.patch).map_err(|e| OpenError::Patch(e.to_string()))?;
        let net = load_variant(&patch, setup.variant.as_deref())?;
        let stats = default_stats(
            &net,
            setup.input.as_deref(),
            &setup.outputs,
            setup.intensity,
        )
        .map_err(OpenError::Setup)?;
        let integrator = integrator_of(&net);
        let list = variants::list(&patch);
        let panel = Arc::new(Panel::new(
            &net,
            &setup.patch.display().to_string(),
            setup.variant.clone(),
            list,
            method_text(integrator),
            setup.rate,
        ));
        let pots = panel::pot_order(&net);
        let settings = pots.iter().map(|&id| panel::setting(&net, id)).collect();
        let amps = panel::amplifiers(&net);
        let state = State {
            lamps: vec![false; amps.len()],
            amps,
            scope: panel::default_scope(&net),
            xy: None,
            stats,
            stats_version: 1,
            stats_pending_since: Some(Instant::now()),
            pots,
            settings,
            settings_version: 1,
            mode: ModeSwitch::Op,
            single_pending: false,
            ic_dirty: false,
            next_rep: 1,
            clients: 0,
            last_run: None,
            shutdown: false,
            opt: Default::default(),
            panel,
            net,
            variant: setup.variant,
            patch,
        };
        Ok(Arc::new(Console {
            path: setup.patch,
            st: Mutex::new(state),
            rep_cv: Condvar::new(),
            stats_cv: Condvar::new(),
            frames: watch::channel(None).0,
            stats_out: watch::channel(None).0,
            events: broadcast::channel(1024).0,
            rate: setup.rate,
            integrator,
        }))
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, State> {
        // A panic in a worker must not take every tab down with it: the
        // state is plain data and stays usable.
        self.st.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn title(&self) -> String {
        self.lock().net.title.clone()
    }

    /// The first message of a connection.
    pub fn welcome(&self) -> String {
        let st = self.lock();
        json!({
            "type": "welcome",
            "protocol": crate::protocol::PROTOCOL,
            "server": concat!("anacomp-console ", env!("CARGO_PKG_VERSION")),
            "panel": &*st.panel,
            "state": st.view(),
        })
        .to_string()
    }

    pub(crate) fn broadcast(&self, v: serde_json::Value) {
        // No receiver (no tab open) is not an error.
        let _ = self.events.send(Arc::from(v.to_string()));
    }

    fn state_event(&self, st: &State) {
        self.broadcast(json!({"type": "state", "state": st.view()}));
    }

    /// The repetitions, the statistics and the events, for one more tab.
    pub fn subscribe(&self) -> (Latest, Latest, broadcast::Receiver<Arc<str>>) {
        (
            self.frames.subscribe(),
            self.stats_out.subscribe(),
            self.events.subscribe(),
        )
    }

    pub fn connect(&self) {
        let mut st = self.lock();
        st.clients += 1;
        self.rep_cv.notify_all();
    }

    pub fn disconnect(&self) {
        let mut st = self.lock();
        st.clients = st.clients.saturating_sub(1);
    }

    pub fn clients(&self) -> usize {
        self.lock().clients
    }

    /// Stops the workers (they finish what they are computing first).
    pub fn shutdown(&self) {
        let mut st = self.lock();
        st.shutdown = true;
        if let Some(r) = &st.opt.running {
            r.cancel.store(true, std::sync::atomic::Ordering::SeqCst);
        }
        self.rep_cv.notify_all();
        self.stats_cv.notify_all();
    }

    pub fn last_run(&self) -> Option<Arc<LastRun>> {
        self.lock().last_run.clone()
    }

    pub(crate) fn settings_changed(&self, st: &mut State) {
        st.settings_version += 1;
        self.stats_changed(st);
        if st.mode == ModeSwitch::Ic {
            st.ic_dirty = true;
        }
        self.rep_cv.notify_all();
    }

    fn stats_changed(&self, st: &mut State) {
        st.stats_version += 1;
        st.stats_pending_since.get_or_insert_with(Instant::now);
        self.stats_cv.notify_all();
    }

    fn ack(st: &State) -> Ack {
        Ack {
            rep: st.next_rep,
            settings: st.settings_version,
            saved: None,
            optimize: None,
        }
    }

    fn optimise_ack(&self, run: u64) -> Ack {
        Ack {
            optimize: Some(run),
            ..Self::ack(&self.lock())
        }
    }

    /// Carries out one request. `Save` and `Variant` read or write files:
    /// the server calls those off its event loop. `Optimize` starts the
    /// optimiser's thread and returns.
    pub fn handle(self: &Arc<Self>, msg: ClientMsg) -> Result<Ack, Refused> {
        match msg {
            ClientMsg::Hello { .. } => {
                Err(Refused::new(Refusal::Protocol, "hello is sent once, first"))
            }
            ClientMsg::SetPot { pot, value, .. } => {
                let mut st = self.lock();
                let i = st.pot_index(&pot).ok_or_else(|| {
                    Refused::new(Refusal::Unknown, format!("no pot `{pot}` in this patch"))
                })?;
                if !(0.0..=1.0).contains(&value) {
                    return Err(Refused::new(
                        Refusal::PotRange,
                        format!(
                            "pot {pot}: setting {value} is outside [0, 1]; a coefficient pot can only attenuate"
                        ),
                    ));
                }
                st.settings[i] = value;
                self.settings_changed(&mut st);
                self.broadcast(json!({
                    "type": "pot", "pot": pot, "value": value, "settings": st.settings_version
                }));
                Ok(Self::ack(&st))
            }
            ClientMsg::Mode { mode, .. } => {
                let mut st = self.lock();
                st.mode = mode;
                st.single_pending = false;
                if mode == ModeSwitch::Ic {
                    st.ic_dirty = true;
                }
                self.rep_cv.notify_all();
                self.state_event(&st);
                Ok(Self::ack(&st))
            }
            ClientMsg::SingleRun { .. } => {
                let mut st = self.lock();
                st.single_pending = true;
                self.rep_cv.notify_all();
                Ok(Self::ack(&st))
            }
            ClientMsg::ResetLamps { element, .. } => {
                let mut st = self.lock();
                match element {
                    None => st.lamps.iter_mut().for_each(|l| *l = false),
                    Some(name) => {
                        let i = st
                            .amps
                            .iter()
                            .position(|&id| st.net.name(id) == name)
                            .ok_or_else(|| {
                                Refused::new(
                                    Refusal::Unknown,
                                    format!("no amplifier `{name}`: only amplifiers have overload lamps"),
                                )
                            })?;
                        st.lamps[i] = false;
                    }
                }
                self.broadcast(json!({"type": "lamps", "lamps": st.lit()}));
                Ok(Self::ack(&st))
            }
            ClientMsg::Scope { signals, .. } => {
                let mut st = self.lock();
                if signals.is_empty() || signals.len() > 8 {
                    return Err(Refused::new(
                        Refusal::BadValue,
                        format!("the scope shows 1 to 8 signals, not {}", signals.len()),
                    ));
                }
                let ids = signals
                    .iter()
                    .map(|s| {
                        st.find(s).ok_or_else(|| {
                            Refused::new(Refusal::Unknown, format!("no element `{s}`"))
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                st.scope = ids;
                if st.mode == ModeSwitch::Ic {
                    st.ic_dirty = true;
                }
                self.state_event(&st);
                Ok(Self::ack(&st))
            }
            ClientMsg::Xy { x, y, .. } => {
                let mut st = self.lock();
                st.xy = match (x, y) {
                    (None, None) => None,
                    (Some(x), Some(y)) => {
                        let f = |s: &str| {
                            st.find(s).ok_or_else(|| {
                                Refused::new(Refusal::Unknown, format!("no element `{s}`"))
                            })
                        };
                        Some((f(&x)?, f(&y)?))
                    }
                    _ => {
                        return Err(Refused::new(
                            Refusal::BadValue,
                            "an X-Y pair needs both x and y (or neither, to clear it)",
                        ))
                    }
                };
                self.state_event(&st);
                Ok(Self::ack(&st))
            }
            ClientMsg::Stats {
                input,
                outputs,
                intensity,
                ..
            } => {
                let mut st = self.lock();
                let cfg = default_stats(&st.net, Some(&input), &outputs, Some(intensity)).map_err(
                    |m| {
                        let code = if m.starts_with("no element") {
                            Refusal::Unknown
                        } else {
                            Refusal::BadValue
                        };
                        Refused::new(code, m)
                    },
                )?;
                st.stats = cfg;
                self.stats_changed(&mut st);
                self.state_event(&st);
                Ok(Self::ack(&st))
            }
            ClientMsg::Optimize {
                minimize,
                subject_to,
                over,
                allow_unstable,
                ..
            } => {
                let run = self.start_optimise(crate::optimise::Ask {
                    minimize,
                    subject_to,
                    over,
                    allow_unstable,
                })?;
                Ok(self.optimise_ack(run))
            }
            ClientMsg::OptimizeCancel { .. } => {
                let run = self.cancel_optimise()?;
                Ok(self.optimise_ack(run))
            }
            ClientMsg::OptimizeApply { .. } => {
                let run = self.apply_optimum()?;
                Ok(self.optimise_ack(run))
            }
            ClientMsg::Variant { name, .. } => self.switch_variant(name),
            ClientMsg::Save {
                name,
                description,
                into,
                confirm,
                ..
            } => self.save(&name, &description, into, confirm),
        }
    }

    fn switch_variant(&self, name: Option<String>) -> Result<Ack, Refused> {
        let (patch, rate) = {
            let st = self.lock();
            (st.patch.clone(), self.rate)
        };
        let net = load_variant(&patch, name.as_deref())
            .map_err(|e| Refused::new(Refusal::Variant, e.to_string()))?;
        let mut st = self.lock();
        let old = st.stats.clone();
        st.stats = default_stats(&net, Some(&old.input), &old.outputs, Some(old.intensity))
            .or_else(|_| default_stats(&net, None, &[], None))
            .map_err(|m| Refused::new(Refusal::Variant, m))?;
        st.panel = Arc::new(Panel::new(
            &net,
            &self.path.display().to_string(),
            name.clone(),
            variants::list(&patch),
            method_text(integrator_of(&net)),
            rate,
        ));
        st.pots = panel::pot_order(&net);
        st.settings = st.pots.iter().map(|&id| panel::setting(&net, id)).collect();
        st.amps = panel::amplifiers(&net);
        st.lamps = vec![false; st.amps.len()];
        st.scope = panel::default_scope(&net);
        st.xy = None;
        st.variant = name;
        st.net = net;
        st.last_run = None;
        st.ic_dirty = st.mode == ModeSwitch::Ic;
        self.settings_changed(&mut st);
        self.broadcast(json!({"type": "panel", "panel": &*st.panel, "state": st.view()}));
        Ok(Self::ack(&st))
    }

    fn save(
        &self,
        name: &str,
        description: &str,
        into: SaveTarget,
        confirm: bool,
    ) -> Result<Ack, Refused> {
        if !save::valid_name(name) {
            return Err(Refused::new(
                Refusal::BadName,
                format!("`{name}` is not a variant name: use 1 to 40 letters, digits, - or _, starting with a letter or digit"),
            ));
        }
        if description.chars().count() > MAX_DESCRIPTION_CHARS {
            return Err(Refused::new(
                Refusal::BadValue,
                format!("the description is over {MAX_DESCRIPTION_CHARS} characters"),
            ));
        }
        let (patch, changes, ack) = {
            let st = self.lock();
            let changes: Vec<PotChange> = st
                .pots
                .iter()
                .zip(&st.settings)
                .map(|(&id, &new)| PotChange {
                    pot: st.net.name(id).to_string(),
                    old: panel::setting(&st.net, id),
                    new,
                })
                .collect();
            (st.patch.clone(), changes, Self::ack(&st))
        };
        let target = match into {
            SaveTarget::New => save::new_file_path(&self.path, name),
            SaveTarget::Original if !confirm => {
                return Err(Refused::new(
                    Refusal::ConfirmRequired,
                    format!(
                        "writing into {} itself needs confirm: true (its other lines and comments are kept)",
                        self.path.display()
                    ),
                ))
            }
            SaveTarget::Original => self.path.clone(),
        };
        if into == SaveTarget::New && target.exists() {
            return Err(Refused::new(
                Refusal::Exists,
                format!("{} exists already: choose another name", target.display()),
            ));
        }
        let from = self
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let text = variants::save(&patch, name, description, &from, &changes)
            .map_err(|m| Refused::new(Refusal::Io, m))?;
        check_saved(&text, &target, &changes)?;
        save::write_file(&target, text.as_bytes(), into == SaveTarget::Original).map_err(|e| {
            let code = match e {
                save::SaveError::Exists(_) => Refusal::Exists,
                _ => Refusal::Io,
            };
            Refused::new(code, e.to_string())
        })?;
        if into == SaveTarget::Original {
            // The original now holds these settings as written.
            let reloaded = anacomp_patch::load_str(&patch.source.name, &text)
                .map_err(|e| Refused::new(Refusal::Io, e.to_string()))?;
            self.lock().patch = reloaded;
        }
        Ok(Ack {
            saved: Some(target.display().to_string()),
            ..ack
        })
    }
}

/// The saved text must load, validate and hold exactly the settings asked
/// for, before it is written anywhere.
fn check_saved(text: &str, target: &Path, changes: &[PotChange]) -> Result<(), Refused> {
    let bad = |m: String| Refused::new(Refusal::Io, m);
    let p = anacomp_patch::load_str(&target.display().to_string(), text)
        .map_err(|e| bad(format!("the saved patch would not load: {e}")))?;
    let (net, _) = validate(&p, ValidateOptions::default())
        .map_err(|e| bad(format!("the saved patch would not validate: {e}")))?;
    for c in changes {
        let got = net.find(&c.pot).map(|id| panel::setting(&net, id));
        if got.map(f64::to_bits) != Some(c.new.to_bits()) {
            return Err(bad(format!(
                "the saved patch would hold {:?} for {}, not {}",
                got, c.pot, c.new
            )));
        }
    }
    Ok(())
}
