//! The overload watch: every amplifier's peak and overload lamp, checked at
//! t = 0, at the end of every IC or HOLD segment and at every step end.
//!
//! At step ends the watch reads the outputs where the stepper leaves them, in
//! the stepper's own [`Layout`]: the matrix path's buffers, or the amplifier
//! values a stage-wise stepper's ends are gathered into. The common step (no
//! output past its peak) is then one branch-free scan, which also catches
//! NaN (it fails every comparison); the bookkeeping runs only for the
//! outputs the scan flags.

use anacomp_program::Program;

/// Where a stepper keeps the watched outputs at a step end: a buffer of
/// `len` values, and for each watched amplifier (in patch order) its
/// position there and the sign its value has (−1 for an inverter read from
/// its source's place).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layout {
    pub len: usize,
    pub pos: Vec<usize>,
    pub sign: Vec<f64>,
}

/// Per-amplifier bookkeeping.
pub(crate) struct Watch {
    /// Watch index → slot, in patch order.
    pub slots: Vec<u32>,
    /// The values at the last check, for the crossing time of a latch.
    prev: Vec<f64>,
    pub peak: Vec<f64>,
    pub peak_value: Vec<f64>,
    pub peak_time: Vec<f64>,
    pub latched: Vec<Option<f64>>,
    threshold: f64,
    /// The earliest latch of the last check that latched.
    pub first_new: Option<usize>,
    /// The first non-finite output seen: (watch index, machine time, value).
    /// The state may stay finite while an amplifier that is no state (a
    /// summer of huge gains) is not: the run must not end as a result.
    pub bad: Option<(usize, f64, f64)>,
    /// The scan of step ends, in the stepper's layout: peak |value| per
    /// position (`f64::MAX` where nothing is watched, so only NaN or ∞ trips
    /// it), watch index → (position, sign), position → (watch index, sign).
    zpeak: Vec<f64>,
    pos: Vec<usize>,
    sign: Vec<f64>,
    /// Position j's watchers are `watchers[starts[j]..starts[j + 1]]`.
    starts: Vec<usize>,
    watchers: Vec<(usize, f64)>,
    /// Position i is amplifier i, sign +1 (a stage-wise stepper's layout):
    /// no indirection.
    identity: bool,
}

impl Watch {
    pub fn new(prog: &Program, threshold: f64) -> Self {
        let slots = prog.amplifier_slots().to_vec();
        let n = slots.len();
        Watch {
            slots,
            prev: vec![0.0; n],
            peak: vec![0.0; n],
            peak_value: vec![0.0; n],
            peak_time: vec![0.0; n],
            latched: vec![None; n],
            threshold,
            first_new: None,
            bad: None,
            zpeak: Vec::new(),
            pos: Vec::new(),
            sign: Vec::new(),
            starts: Vec::new(),
            watchers: Vec::new(),
            identity: false,
        }
    }

    /// The layout of the stepper whose step ends will be scanned; None for
    /// a stepper that leaves every slot's value in the machine.
    pub fn set_layout(&mut self, layout: Option<&Layout>) {
        let n = self.slots.len();
        let identity = Layout {
            len: n,
            pos: (0..n).collect(),
            sign: vec![1.0; n],
        };
        let layout = layout.unwrap_or(&identity);
        debug_assert_eq!(layout.pos.len(), self.slots.len());
        debug_assert!(layout.pos.iter().all(|&p| p < layout.len));
        let mut by_pos = vec![Vec::new(); layout.len];
        for (i, &p) in layout.pos.iter().enumerate() {
            by_pos[p].push((i, layout.sign[i]));
        }
        self.starts = Vec::with_capacity(layout.len + 1);
        self.watchers = Vec::with_capacity(layout.pos.len());
        for w in by_pos {
            self.starts.push(self.watchers.len());
            self.watchers.extend(w);
        }
        self.starts.push(self.watchers.len());
        self.zpeak = vec![f64::MAX; layout.len];
        self.pos = layout.pos.clone();
        self.sign = layout.sign.clone();
        self.identity = layout.len == self.slots.len()
            && layout.pos.iter().enumerate().all(|(i, &p)| p == i)
            && layout.sign.iter().all(|&s| s == 1.0);
    }

    /// The scan's peaks from the watch's, at the start of a segment.
    pub fn arm(&mut self) {
        self.zpeak.fill(f64::MAX);
        for (i, &p) in self.pos.iter().enumerate() {
            self.zpeak[p] = self.zpeak[p].min(self.peak[i]);
        }
    }

    /// True when some value of a step end (in the layout) is past its peak,
    /// or not finite: only then can the step set a peak or latch.
    #[inline]
    pub fn grew(&self, now: &[f64]) -> bool {
        let mut grew = false;
        for (x, p) in now.iter().zip(&self.zpeak) {
            grew |= past(*x, *p);
        }
        grew
    }

    /// A step ending at `t` with the slot values `v` (the previous check at
    /// `t0`): the bookkeeping for the outputs past their peaks. Returns true
    /// when a new overload was latched.
    #[inline]
    pub fn check_slots(&mut self, v: &[f64], t0: f64, t: f64) -> bool {
        let mut latched = false;
        let n = self.slots.len();
        let mut i = 0;
        while i < n {
            // The common case, a value within its peak, only moves `prev`:
            // scanned over zipped slices (no bounds checks but the value's)
            // up to the next output past its peak.
            let within = self.slots[i..]
                .iter()
                .zip(&self.zpeak[i..n])
                .zip(&mut self.prev[i..n])
                .take_while(|((&s, &z), _)| !past(v[s as usize], z))
                .map(|((&s, _), p)| *p = v[s as usize])
                .count();
            i += within;
            if i < n {
                let x = v[self.slots[i] as usize];
                self.observe_one(i, x, self.prev[i], t0, t, false, &mut latched);
                self.zpeak[i] = self.peak[i];
                self.prev[i] = x;
                i += 1;
            }
        }
        latched
    }

    /// The bookkeeping of a step from `prev` (at `t0`) to `now` (at `t`),
    /// both in the layout, for the outputs past their peaks. Returns true
    /// when a new overload was latched.
    pub fn update(&mut self, prev: &[f64], now: &[f64], t0: f64, t: f64) -> bool {
        let mut latched = false;
        if self.identity {
            for i in 0..now.len() {
                if past(now[i], self.zpeak[i]) {
                    self.observe_one(i, now[i], prev[i], t0, t, false, &mut latched);
                    self.zpeak[i] = self.peak[i];
                }
            }
            return latched;
        }
        // Where many outputs pass their peaks at once (a large patch
        // starting from rest), one pass over every watched amplifier with no
        // branch per output costs less than a branch per position that
        // mispredicts; where a few do, visiting only those is cheaper.
        if self.pos.len() >= DENSE_MIN {
            let grown = now
                .iter()
                .zip(&self.zpeak)
                .map(|(x, p)| past(*x, *p) as usize)
                .sum::<usize>();
            if 4 * grown >= self.pos.len() {
                return self.update_all(prev, now, t0, t);
            }
        }
        for j in 0..now.len() {
            let (x, p) = (now[j], self.zpeak[j]);
            if !past(x, p) {
                continue;
            }
            let mut least = f64::MAX;
            for k in self.starts[j]..self.starts[j + 1] {
                let (i, sg) = self.watchers[k];
                self.observe_one(i, sg * x, sg * prev[j], t0, t, false, &mut latched);
                least = least.min(self.peak[i]);
            }
            self.zpeak[j] = least;
        }
        latched
    }

    /// [`Watch::update`] for every watched amplifier, grown or not: the same
    /// bookkeeping (an amplifier within its peak changes nothing), a new
    /// peak taken by selects, and the full bookkeeping only past the
    /// overload limit or for a value that is not finite. The positions'
    /// least peaks are then rebuilt.
    fn update_all(&mut self, prev: &[f64], now: &[f64], t0: f64, t: f64) -> bool {
        let mut latched = false;
        let limit = (self.threshold * (1.0 + 1e-9)).min(f64::MAX);
        let n = self.pos.len();
        assert!(
            self.sign.len() == n
                && self.peak.len() == n
                && self.peak_value.len() == n
                && self.peak_time.len() == n
                && prev.len() == now.len()
                && self.zpeak.len() == now.len()
        );
        for i in 0..n {
            let p = self.pos[i];
            assert!(p < now.len());
            let x = self.sign[i] * now[p];
            let a = x.abs();
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(a <= limit) {
                let before = self.sign[i] * prev[p];
                self.observe_one(i, x, before, t0, t, false, &mut latched);
                continue;
            }
            // g is 1 where the output passes its peak, else 0; every value
            // here is finite, so p·(1 − g) + q·g is exactly p or q. (A
            // select is compiled back into a branch, which mispredicts:
            // whether an output passes its peak is as good as random.)
            let g = (a > self.peak[i]) as u8 as f64;
            let k = 1.0 - g;
            self.peak[i] = self.peak[i] * k + a * g;
            self.peak_value[i] = self.peak_value[i] * k + x * g;
            self.peak_time[i] = self.peak_time[i] * k + t * g;
        }
        for &p in &self.pos {
            self.zpeak[p] = f64::MAX;
        }
        for (&p, &pk) in self.pos.iter().zip(&self.peak) {
            self.zpeak[p] = self.zpeak[p].min(pk);
        }
        latched
    }

    /// At the end of a segment, the last values (in the layout) become the
    /// reference of the next check.
    pub fn sync_prev(&mut self, now: &[f64]) {
        for ((p, &i), sg) in self.prev.iter_mut().zip(&self.pos).zip(&self.sign) {
            *p = sg * now[i];
        }
    }

    /// Records the slot values `v` at `t`; `t_prev` is the time of the last
    /// check (for the crossing time). Returns true when a new overload was
    /// latched.
    pub fn observe(&mut self, v: &[f64], t_prev: f64, t: f64, first: bool) -> bool {
        let mut new = false;
        for i in 0..self.slots.len() {
            let x = v[self.slots[i] as usize];
            self.observe_one(i, x, self.prev[i], t_prev, t, first, &mut new);
            self.prev[i] = x;
        }
        new
    }

    /// Amplifier `i` at `x` (at `t`; `prev` at `t_prev`): its peak, and its
    /// latch if it passes the limit now. `new` tells whether an earlier call
    /// of the same check latched, so the halt can name the earliest crossing.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn observe_one(
        &mut self,
        i: usize,
        x: f64,
        prev: f64,
        t_prev: f64,
        t: f64,
        first: bool,
        new: &mut bool,
    ) {
        let a = x.abs();
        // Inf and NaN: one compare, which NaN fails too.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(a <= f64::MAX) && self.bad.is_none() {
            self.bad = Some((i, t, x));
        }
        if a > self.peak[i] {
            self.peak[i] = a;
            self.peak_value[i] = x;
            self.peak_time[i] = t;
        }
        // A relative 1e-9 above the limit: a ramp that ends exactly at
        // reference is not an overload because of its last rounding bit.
        if a > self.threshold * (1.0 + 1e-9) && self.latched[i].is_none() {
            let p = prev.abs();
            // Linear interpolation of |x| over the step places the crossing
            // within it. A step that began at the reference (inside the
            // rounding allowance, so not latched) crossed at its start, not
            // at its end.
            let tc = if first || p >= a {
                t
            } else {
                t_prev + (t - t_prev) * ((self.threshold - p) / (a - p)).max(0.0)
            };
            self.latched[i] = Some(tc);
            // Several outputs may cross in one step: the halt names the earliest,
            // and of a tie (an inverter and its source) the one listed first,
            // whatever order the outputs were looked at in.
            if !*new
                || self.first_new.is_some_and(|j| {
                    self.latched[j].is_some_and(|tj| tc < tj || (tc == tj && i < j))
                })
            {
                self.first_new = Some(i);
            }
            *new = true;
        }
    }

    /// The halt of the last latching check: its time and the output's slot.
    pub fn first_latch(&self) -> (f64, u32) {
        let i = self.first_new.expect("a check latched");
        (self.latched[i].expect("latched"), self.slots[i])
    }
}

/// The fewest watched amplifiers for which [`Watch::update`] considers one
/// pass over all of them.
const DENSE_MIN: usize = 256;

/// True unless |x| ≤ p, so NaN (which fails every comparison) counts too.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn past(x: f64, p: f64) -> bool {
    !(x.abs() <= p)
}
