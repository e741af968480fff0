// The operator's console page: plain JavaScript and canvas, no library.
// It speaks the protocol of docs/console.md over one WebSocket, draws what
// the server computes (repetitions, statistics) and sends what the operator
// does (pots, mode switch, lamps, saves). All the machine's state lives in
// the server; this page only shows it, so every open tab shows the same.
'use strict';
(function () {
  const PROTOCOL = {{PROTOCOL}};
  const FINE = 0.0001;
  const COARSE = 0.01;
  const SEND_EVERY_MS = 50; // a dragged slider sends at most 20 settings a second
  const COLOURS = ['#ffd43b', '#74c0fc', '#8ce99a', '#ff8787', '#e599f7', '#ffa94d', '#63e6be', '#f8f9fa'];
  const token = new URLSearchParams(location.search).get('token') || '';

  const $ = (id) => document.getElementById(id);
  const el = (tag, attrs, ...kids) => {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === 'class') e.className = v;
      else if (k === 'text') e.textContent = v;
      else if (k.startsWith('data-')) e.setAttribute(k, v);
      else e[k] = v;
    }
    for (const k of kids) e.append(k);
    return e;
  };

  // What the page knows: the static panel, the dynamic state, and the last
  // repetition and statistics received.
  const view = {
    panel: null, state: null, rep: null, stats: null, seq: 0,
    plane: [], pending: new Map(), hidden: new Set(), dvm: null,
    gain: new Map(), // signal → the scope's own attenuator: divisions shown per channel division
  };
  window.anacomp = view; // for the browser test and the curious operator

  let ws = null;
  let retry = 0;

  function message(text, error) {
    const m = $('message');
    m.textContent = text || '';
    m.className = 'message' + (error ? ' error' : '');
  }

  function connect() {
    $('conn').dataset.state = 'connecting';
    $('conn').textContent = 'connecting';
    ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.onopen = () => {
      retry = 0;
      ws.send(JSON.stringify({ type: 'hello', protocol: PROTOCOL }));
    };
    ws.onmessage = (ev) => {
      let m;
      try { m = JSON.parse(ev.data); } catch (e) { return; }
      onMessage(m);
    };
    ws.onclose = (ev) => {
      $('conn').dataset.state = 'closed';
      $('conn').textContent = 'disconnected';
      if (ev.code === 1001) {
        message('The console stopped (' + (ev.reason || 'server closed') + ').', true);
        return;
      }
      if (ev.reason) message('Connection closed: ' + ev.reason, true);
      retry = Math.min(retry + 1, 5);
      setTimeout(connect, 1000 * retry);
    };
  }

  function request(msg) {
    if (!ws || ws.readyState !== WebSocket.OPEN) {
      message('Not connected to the console.', true);
      return 0;
    }
    msg.seq = ++view.seq;
    view.pending.set(msg.seq, msg);
    ws.send(JSON.stringify(msg));
    return msg.seq;
  }

  function onMessage(m) {
    switch (m.type) {
      case 'welcome':
        $('conn').dataset.state = 'open';
        $('conn').textContent = `connected · protocol ${m.protocol}`;
        $('conn').title = m.server;
        setPanel(m.panel, m.state);
        break;
      case 'panel':
        setPanel(m.panel, m.state);
        message(`Variant: ${m.panel.variant || '(as written)'}.`);
        break;
      case 'state':
        view.state = m.state;
        applyState();
        break;
      case 'pot': {
        const i = view.panel.pots.findIndex((p) => p.id === m.pot);
        if (i >= 0) {
          view.state.settings[i] = m.value;
          view.state.settings_version = Math.max(view.state.settings_version, m.settings);
          showPot(i);
        }
        break;
      }
      case 'lamps':
        view.state.lamps = m.lamps;
        drawLamps();
        break;
      case 'ack': onAck(m); break;
      case 'refused': onRefused(m); break;
      case 'rep': onRep(m); break;
      case 'stats': onStats(m); break;
      case 'optimize': onOptimize(m); break;
      default: break;
    }
  }

  function onAck(m) {
    const req = view.pending.get(m.seq);
    view.pending.delete(m.seq);
    if (!req) return;
    if (req.type === 'set_pot') {
      const row = potRow(req.pot);
      if (row) {
        row.dataset.settings = m.settings;
        row.classList.remove('refused');
      }
    } else if (req.type === 'save') {
      $('save-status').textContent = `Saved: ${m.saved}`;
      $('save-status').dataset.saved = m.saved;
      message(`Saved settings "${req.name}" to ${m.saved}.`);
    } else if (req.type === 'mode') {
      message(`Mode ${req.mode.toUpperCase()}.`);
    } else if (req.type === 'single_run') {
      message('Single run…');
    } else if (req.type === 'optimize') {
      message(`Optimisation ${m.optimize} started.`);
    } else if (req.type === 'optimize_apply') {
      message(`The optimum of optimisation ${m.optimize} is on the pots.`);
    } else if (req.type === 'optimize_cancel') {
      message(`Cancelling optimisation ${m.optimize}…`);
    }
  }

  function onRefused(m) {
    const req = m.seq != null ? view.pending.get(m.seq) : null;
    if (m.seq != null) view.pending.delete(m.seq);
    message(`Refused (${m.code}): ${m.message}`, true);
    if (req && req.type === 'set_pot') {
      const row = potRow(req.pot);
      if (row) row.classList.add('refused');
      const i = view.panel.pots.findIndex((p) => p.id === req.pot);
      if (i >= 0) showPot(i);
    }
    if (req && req.type === 'save') {
      $('save-status').textContent = `Not saved: ${m.message}`;
    }
  }

  // ---------------------------------------------------------------- panel

  function setPanel(panel, state) {
    view.panel = panel;
    view.state = state;
    view.plane = [];
    document.title = `anacomp console — ${panel.title}`;
    $('title').textContent = `${panel.title} (${panel.patch})`;
    $('title').title = panel.source || '';
    const vs = $('variant');
    vs.replaceChildren(el('option', { value: '', text: '(as written)' }));
    for (const v of panel.variants) {
      vs.append(el('option', { value: v.name, text: v.name, title: v.description }));
    }
    vs.value = panel.variant || '';
    vs.disabled = panel.variants.length === 0;
    vs.title = panel.variants.length === 0 ? 'this patch has no named variants' : 'the patch\'s named variants';
    const m = panel.machine;
    $('reference').textContent =
      `reference ±${m.reference_volts} V = ±1 MU · overload above ${m.overload} MU (${m.overload * m.reference_volts} V)\n` +
      `machine ${m.name} · gains ${m.gains.join(', ')} · ${panel.run.method}\n` +
      `problem ${panel.run.duration} s per repetition · target ${panel.rate} rep/s`;
    $('reference').style.whiteSpace = 'pre-wrap';
    buildLamps();
    buildPots();
    buildSelectors();
    applyState();
  }

  function amplifierLabel(a) {
    return a.number != null ? `${a.id} (${a.number})` : a.id;
  }

  function buildLamps() {
    const box = $('lamps');
    box.replaceChildren();
    for (const a of view.panel.amplifiers) {
      const d = el('div', { class: 'lamp', 'data-element': a.id, text: amplifierLabel(a), title: `${a.id}: ${a.definition || a.kind} — click to reset this lamp, or to read it` });
      d.addEventListener('click', () => {
        view.dvm = a.id;
        $('dvm-select').value = a.id;
        if (d.classList.contains('lit')) request({ type: 'reset_lamps', element: a.id });
        drawReadout();
        drawLamps();
      });
      box.append(d);
    }
  }

  function drawLamps() {
    const lit = new Set(view.state.lamps);
    for (const d of $('lamps').children) {
      d.classList.toggle('lit', lit.has(d.dataset.element));
      d.classList.toggle('selected', d.dataset.element === view.dvm);
    }
  }

  function potRow(id) {
    return document.querySelector(`#pots tbody tr[data-pot="${CSS.escape(id)}"]`);
  }

  const pendingPot = new Map(); // pot id → { timer, value, sent }

  function sendPot(id, value) {
    let p = pendingPot.get(id);
    if (!p) { p = { timer: null, value, sent: null }; pendingPot.set(id, p); }
    p.value = value;
    if (p.timer) return;
    const flush = () => {
      p.timer = null;
      if (p.sent !== p.value) {
        p.sent = p.value;
        request({ type: 'set_pot', pot: id, value: p.value });
        p.timer = setTimeout(flush, SEND_EVERY_MS);
      }
    };
    flush();
  }

  function clamp(v) { return Math.min(1, Math.max(0, v)); }
  function roundFine(v) { return Math.round(v / FINE) * FINE; }

  function buildPots() {
    const body = $('pots').querySelector('tbody');
    body.replaceChildren();
    view.panel.pots.forEach((p, i) => {
      const setting = el('input', { class: 'setting', type: 'text', spellcheck: false, title: 'type an exact setting and press Enter' });
      const slider = el('input', { type: 'range', min: 0, max: 1, step: FINE, title: 'drag to turn the pot' });
      const step = (d) => {
        const v = clamp(roundFine(view.state.settings[i] + d));
        view.state.settings[i] = v;
        showPot(i);
        sendPot(p.id, v);
      };
      const btn = (text, d, title) => {
        const b = el('button', { class: 'small', text, title });
        b.dataset.step = String(d);
        b.addEventListener('click', () => step(d));
        return b;
      };
      setting.addEventListener('keydown', (ev) => {
        if (ev.key === 'Enter') setting.dispatchEvent(new Event('change'));
      });
      setting.addEventListener('change', () => {
        const text = setting.value.trim();
        if (text === '') return; // cleared, not yet typed
        const v = Number(text);
        if (!Number.isFinite(v)) {
          message(`Pot ${p.id}: "${setting.value}" is not a number.`, true);
          showPot(i);
          return;
        }
        // Out of range goes to the server too: it refuses it, and says why.
        if (v >= 0 && v <= 1) view.state.settings[i] = v;
        request({ type: 'set_pot', pot: p.id, value: v });
      });
      slider.addEventListener('input', () => {
        const v = Number(slider.value);
        view.state.settings[i] = v;
        setting.value = v.toFixed(4);
        potRow(p.id).classList.toggle('changed', v !== p.setting);
        sendPot(p.id, v);
      });
      const tip = [p.definition, p.equation, p.note].filter(Boolean).join(' — ');
      const row = el('tr', { 'data-pot': p.id, 'data-settings': '0' },
        el('td', { class: 'num', text: p.number != null ? String(p.number) : '' }),
        el('td', { class: 'id', text: p.id }),
        el('td', { class: 'def', text: p.definition || '', title: tip }),
        el('td', { class: 'from', text: p.input }),
        el('td', {}, setting),
        el('td', {}, slider),
        el('td', { class: 'steps' }, btn('−−', -COARSE, 'coarse: −0.01'), btn('−', -FINE, 'fine: −0.0001'),
          btn('+', FINE, 'fine: +0.0001'), btn('++', COARSE, 'coarse: +0.01')),
        el('td', { class: 'written', text: String(p.setting) }));
      body.append(row);
    });
    const numbered = view.panel.pots.filter((p) => p.number != null).length;
    $('pots-info').textContent = `${view.panel.pots.length} pots (${numbered} numbered); fine step ${FINE}, coarse ${COARSE}; type an exact setting and press Enter`;
  }

  function showPot(i) {
    const p = view.panel.pots[i];
    const row = potRow(p.id);
    if (!row) return;
    const v = view.state.settings[i];
    const input = row.querySelector('input.setting');
    if (document.activeElement !== input) input.value = String(v);
    row.querySelector('input[type=range]').value = v;
    row.classList.toggle('changed', v !== p.setting);
  }

  function buildSelectors() {
    const amps = view.panel.amplifiers;
    for (const id of ['dvm-select', 'xy-x', 'xy-y']) {
      const s = $(id);
      s.replaceChildren();
      for (const a of amps) s.append(el('option', { value: a.id, text: amplifierLabel(a) }));
    }
    if (!view.dvm || !amps.some((a) => a.id === view.dvm)) view.dvm = amps.length ? amps[0].id : null;
    $('dvm-select').value = view.dvm || '';
    const si = $('stats-input');
    si.replaceChildren();
    for (const n of view.panel.noise) si.append(el('option', { value: n, text: n }));
  }

  function applyState() {
    const st = view.state;
    const mode = st.mode;
    $('mode-lamp').dataset.mode = mode;
    $('mode-lamp').textContent = mode.toUpperCase();
    for (const b of document.querySelectorAll('.mode-btn')) {
      b.classList.toggle('active', b.dataset.mode === mode);
    }
    view.panel.pots.forEach((_, i) => showPot(i));
    drawLamps();
    $('scope-signals').value = st.scope.join(', ');
    if (document.activeElement !== $('stats-q')) $('stats-q').value = String(st.stats.intensity);
    if (document.activeElement !== $('stats-outputs')) $('stats-outputs').value = st.stats.outputs.join(', ');
    $('stats-input').value = st.stats.input;
    buildChannels();
    drawScope();
    drawXY();
    drawReadout();
  }

  // ---------------------------------------------------------------- scope

  function channelOf(signal) {
    return view.panel.signals.find((c) => c.signal === signal) ||
      { signal, label: signal, units: 'MU', max: 1, per_division: 0.2 };
  }

  function buildChannels() {
    const box = $('channels');
    box.replaceChildren();
    view.state.scope.forEach((s, k) => {
      const c = channelOf(s);
      const cb = el('input', { type: 'checkbox', checked: !view.hidden.has(s) });
      cb.addEventListener('change', () => {
        if (cb.checked) view.hidden.delete(s); else view.hidden.add(s);
        drawScope();
      });
      const sw = el('span', { class: 'swatch' });
      sw.style.background = COLOURS[k % COLOURS.length];
      const g = view.gain.get(s) || 1;
      const knob = (text, f, title) => {
        const b = el('button', { class: 'small knob', text, title });
        b.addEventListener('click', () => { view.gain.set(s, (view.gain.get(s) || 1) * f); buildChannels(); drawScope(); });
        return b;
      };
      box.append(el('label', { title: `${s}: 1 MU = ${c.max} ${c.units}` }, cb, sw,
        `${c.label}: ${fmt(c.per_division / g)} ${c.units}/div`,
        knob('▲', 2, 'twice as sensitive'), knob('▼', 0.5, 'half as sensitive')));
    });
  }

  function fmt(v) {
    if (v == null || !Number.isFinite(v)) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(3);
    return String(Number(v.toPrecision(5)));
  }

  function drawScope() {
    const cv = $('scope');
    const g = cv.getContext('2d');
    const W = cv.width, H = cv.height;
    const L = 46, R = 10, T = 10, B = 26;
    const w = W - L - R, h = H - T - B;
    g.fillStyle = '#0d1a14';
    g.fillRect(0, 0, W, H);
    // The graticule: 10 × 10 divisions; each channel spans ±5 of its divisions.
    g.strokeStyle = '#23463a';
    g.lineWidth = 1;
    for (let i = 0; i <= 10; i++) {
      g.beginPath(); g.moveTo(L + (w * i) / 10 + 0.5, T); g.lineTo(L + (w * i) / 10 + 0.5, T + h); g.stroke();
      g.beginPath(); g.moveTo(L, T + (h * i) / 10 + 0.5); g.lineTo(L + w, T + (h * i) / 10 + 0.5); g.stroke();
    }
    g.strokeStyle = '#3f7a64';
    g.beginPath(); g.moveTo(L, T + h / 2 + 0.5); g.lineTo(L + w, T + h / 2 + 0.5); g.stroke();
    const dur = view.panel ? view.panel.run.duration : 1;
    g.fillStyle = '#8fbfa8';
    g.font = '11px sans-serif';
    g.textAlign = 'center';
    for (let i = 0; i <= 10; i += 2) g.fillText(fmt((dur * i) / 10), L + (w * i) / 10, H - 9);
    g.textAlign = 'right';
    for (let i = 0; i <= 10; i += 1) g.fillText(String(5 - i), L - 6, T + (h * i) / 10 + 4);
    g.save();
    g.translate(12, T + h / 2); g.rotate(-Math.PI / 2); g.textAlign = 'center';
    g.fillText('divisions', 0, 0);
    g.restore();
    const r = view.rep;
    if (!r || !r.time || r.time.length === 0) {
      g.fillStyle = '#8fbfa8'; g.textAlign = 'center';
      g.fillText(r && r.error ? r.error : 'no trace yet', L + w / 2, T + h / 2 - 8);
      return;
    }
    const x = (t) => L + (w * t) / dur;
    r.scope.forEach((s, k) => {
      if (view.hidden.has(s)) return;
      const c = channelOf(s);
      const tr = r.traces[k];
      if (!tr) return;
      const per = c.per_division / (view.gain.get(s) || 1);
      const y = (v) => {
        const d = Math.max(-5.15, Math.min(5.15, (v * c.max) / per));
        return T + h / 2 - (h / 10) * d;
      };
      g.strokeStyle = COLOURS[view.state.scope.indexOf(s) % COLOURS.length] || COLOURS[k % COLOURS.length];
      g.lineWidth = 1.6;
      g.beginPath();
      if (tr.length === 1) {
        g.moveTo(x(0), y(tr[0])); g.lineTo(x(dur), y(tr[0]));
      } else {
        for (let i = 0; i < tr.length; i++) {
          if (i === 0) g.moveTo(x(r.time[i]), y(tr[i])); else g.lineTo(x(r.time[i]), y(tr[i]));
        }
      }
      g.stroke();
    });
    if (r.error) {
      g.fillStyle = '#ff8787'; g.textAlign = 'left';
      g.fillText(r.error.slice(0, 140), L + 6, T + 14);
    }
  }

  function drawXY() {
    const box = $('xy');
    const pairs = view.panel.plotters.map((p) => ({ x: p.x.signal, y: p.y.signal, title: p.title, xl: p.x.label, yl: p.y.label, xm: p.x.max, ym: p.y.max }));
    if (view.state.xy) {
      const [xs, ys] = view.state.xy;
      const cx = channelOf(xs), cy = channelOf(ys);
      pairs.push({ x: xs, y: ys, title: 'operator\'s pair', xl: `${cx.label} (${cx.units})`, yl: `${cy.label} (${cy.units})`, xm: cx.max, ym: cy.max });
    }
    if (box.children.length !== pairs.length) {
      box.replaceChildren();
      if (pairs.length === 0) box.append(el('p', { class: 'note', text: 'This patch has no X-Y plotters: choose a pair below.' }));
      pairs.forEach((_, n) => box.append(el('canvas', { width: 440, height: 300, 'data-plotter': String(n) })));
    }
    const r = view.rep;
    pairs.forEach((p, n) => {
      const cv = box.querySelector(`canvas[data-plotter="${n}"]`);
      if (!cv) return;
      const tr = r && r.xy ? r.xy[n] : null;
      const pts = tr ? tr.x.map((xv, i) => [xv * p.xm, tr.y[i] * p.ym]) : [];
      plotXY(cv, pts, p.xl, p.yl, p.title);
    });
  }

  function niceRange(lo, hi) {
    if (!(hi > lo)) { const d = Math.abs(lo) || 1; return [lo - d, hi + d]; }
    const pad = (hi - lo) * 0.08;
    return [lo - pad, hi + pad];
  }

  function axes(g, W, H, box, xr, yr, xl, yl) {
    const { L, T, w, h } = box;
    g.fillStyle = '#fbfaf5'; g.fillRect(0, 0, W, H);
    g.strokeStyle = '#d9d5c9'; g.lineWidth = 1;
    g.fillStyle = '#333'; g.font = '11px sans-serif';
    for (let i = 0; i <= 4; i++) {
      const xx = L + (w * i) / 4, yy = T + (h * i) / 4;
      g.beginPath(); g.moveTo(xx + 0.5, T); g.lineTo(xx + 0.5, T + h); g.stroke();
      g.beginPath(); g.moveTo(L, yy + 0.5); g.lineTo(L + w, yy + 0.5); g.stroke();
      g.textAlign = 'center'; g.fillText(fmt(xr[0] + ((xr[1] - xr[0]) * i) / 4), xx, T + h + 14);
      g.textAlign = 'right'; g.fillText(fmt(yr[1] - ((yr[1] - yr[0]) * i) / 4), L - 4, yy + 4);
    }
    g.strokeStyle = '#555'; g.strokeRect(L + 0.5, T + 0.5, w, h);
    g.textAlign = 'center'; g.fillText(xl, L + w / 2, H - 4);
    g.save(); g.translate(11, T + h / 2); g.rotate(-Math.PI / 2); g.fillText(yl, 0, 0); g.restore();
  }

  function plotXY(cv, pts, xl, yl, title, exactX) {
    const g = cv.getContext('2d');
    const W = cv.width, H = cv.height;
    const box = { L: 70, T: 22, w: W - 84, h: H - 58 };
    const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
    const xr = !pts.length ? [-1, 1]
      : exactX ? [Math.min(...xs), Math.max(...xs)] : niceRange(Math.min(...xs), Math.max(...xs));
    const yr = pts.length ? niceRange(Math.min(...ys), Math.max(...ys)) : [-1, 1];
    axes(g, W, H, box, xr, yr, xl, yl);
    g.fillStyle = '#333'; g.textAlign = 'left'; g.fillText(title, box.L, 14);
    const X = (v) => box.L + (box.w * (v - xr[0])) / (xr[1] - xr[0]);
    const Y = (v) => box.T + box.h - (box.h * (v - yr[0])) / (yr[1] - yr[0]);
    g.strokeStyle = '#1c4f9c'; g.lineWidth = 1.5; g.beginPath();
    pts.forEach((p, i) => { if (i === 0) g.moveTo(X(p[0]), Y(p[1])); else g.lineTo(X(p[0]), Y(p[1])); });
    g.stroke();
  }

  // ---------------------------------------------------------------- rep

  function onRep(r) {
    view.rep = r;
    const c = $('rep-counter');
    c.dataset.rep = String(r.rep);
    c.dataset.settings = String(r.settings);
    c.textContent = `rep ${r.rep} · ${r.rate.toFixed(0)}/s · ${r.compute_ms.toFixed(1)} ms`;
    $('scope-info').textContent = `${r.mode} · repetition ${r.rep} · settings v${r.settings} · ${r.rate.toFixed(0)} rep/s · ${r.compute_ms.toFixed(1)} ms each`;
    view.state.lamps = r.lamps;
    drawLamps();
    drawScope();
    drawXY();
    drawReadout();
    if (r.single) {
      message(`Single run done (repetition ${r.rep}): the machine holds at t = ${r.t_stop} s.`);
      showRecorder(r.rep);
    }
  }

  function drawReadout() {
    const d = $('dvm');
    const r = view.rep;
    const i = view.panel ? view.panel.amplifiers.findIndex((a) => a.id === view.dvm) : -1;
    if (!r || i < 0 || !r.values || r.values.length <= i) { d.textContent = '—'; return; }
    const a = view.panel.amplifiers[i];
    const v = r.values[i];
    const volts = v * view.panel.machine.reference_volts;
    const where = r.mode === 'IC' ? 'at IC' : `at t = ${fmt(r.t_stop)} s`;
    d.textContent = `${v >= 0 ? '+' : ''}${v.toFixed(4)} MU   ${volts >= 0 ? '+' : ''}${volts.toFixed(2)} V\n` +
      `= ${fmt(v * a.max)} ${a.units}  (${where})\npeak ${r.peaks[i].toFixed(4)} MU`;
    d.dataset.value = String(v);
  }

  function showRecorder(rep) {
    const box = $('recorder');
    box.replaceChildren();
    const q = `token=${encodeURIComponent(token)}&rep=${rep}`;
    const strip = el('img', { id: 'strip', alt: 'strip chart of the last run', src: `/recorder/strip.png?${q}` });
    box.append(strip);
    const n = view.panel.plotters.length + (view.state.xy ? 1 : 0);
    for (let k = 0; k < n; k++) {
      box.append(el('img', { alt: `X-Y plotter sheet ${k + 1}`, src: `/recorder/xy.png?${q}&n=${k}` }));
    }
    $('strip-info').textContent = `repetition ${rep}, as anacomp run draws it`;
  }

  // ---------------------------------------------------------------- statistics

  function onStats(s) {
    view.stats = s;
    const tb = $('stats').querySelector('tbody');
    tb.replaceChildren();
    $('stats').dataset.settings = String(s.settings);
    $('stats').dataset.estimator = s.estimator || '';
    for (const r of s.results) {
      if (r.error) {
        tb.append(el('tr', { 'data-output': r.output }, el('td', { text: r.output }),
          el('td', { text: r.error, colSpan: 4 })));
        continue;
      }
      const tr = el('tr', { 'data-output': r.output },
        el('td', { text: r.output }),
        el('td', { text: fmt(r.mean_square), title: r.error_estimate == null ? 'error estimate: computing' : `±${fmt(r.error_estimate)} (step doubling)` }),
        el('td', { text: fmt(r.sigma) }),
        el('td', { class: 'three-sigma', text: fmt(r.three_sigma) }),
        el('td', { text: r.units }));
      tr.dataset.threeSigma = String(r.three_sigma);
      tr.dataset.meanSquare = String(r.mean_square);
      tr.dataset.settings = String(s.settings);
      tb.append(tr);
    }
    const cfg = s.config;
    const timing = (s.choice || []).map((c) => `${c.method} ${c.error ? 'fails' : c.ms.toFixed(0) + ' ms'}`).join(', ');
    $('stats-info').textContent = s.estimator
      ? `${s.estimator} · ${s.elapsed_ms.toFixed(0)} ms` + (s.latency_ms != null ? ` · ${s.latency_ms.toFixed(0)} ms after the change` : '') + ` · settings v${s.settings}`
      : '';
    $('stats-note').textContent = s.note ||
      `White noise at ${cfg.input}, q = ${fmt(cfg.intensity)} MU²·s (${cfg.intensity_note}); t2 = ${cfg.t2} s. ` +
      `Estimator chosen by measurement: ${timing}.`;
    const ok = s.results.filter((r) => !r.error);
    if (ok.length >= 2) {
      view.plane.push([ok[0].three_sigma, ok[1].three_sigma, s.settings]);
      if (view.plane.length > 500) view.plane.shift();
    }
    drawWeighting();
    drawPlane();
  }

  function drawWeighting() {
    const cv = $('weighting');
    const g = cv.getContext('2d');
    const W = cv.width, H = cv.height;
    g.fillStyle = '#fbfaf5'; g.fillRect(0, 0, W, H);
    const s = view.stats;
    const ws = s && s.weighting ? s.weighting : [];
    if (ws.length === 0) {
      g.fillStyle = '#555'; g.font = '12px sans-serif'; g.textAlign = 'center';
      g.fillText(s && s.estimator === 'lyapunov' ? 'the Lyapunov estimator gives no weighting function' : 'no weighting function', W / 2, H / 2);
      return;
    }
    const each = H / ws.length;
    ws.forEach((wf, k) => {
      const sub = document.createElement('canvas');
      sub.width = W; sub.height = Math.floor(each);
      const pts = wf.tbar.map((t, i) => [t, wf.w[i]]);
      plotXY(sub, pts, 't̄ (s)', `W (${wf.units})`, `weighting function of ${wf.output}: W(t2, t2 − t̄)`, true);
      g.drawImage(sub, 0, Math.floor(k * each));
    });
  }

  function drawPlane() {
    const cv = $('plane');
    const s = view.stats;
    const ok = s ? s.results.filter((r) => !r.error) : [];
    const g = cv.getContext('2d');
    const W = cv.width, H = cv.height;
    if (ok.length < 2) {
      g.fillStyle = '#fbfaf5'; g.fillRect(0, 0, W, H);
      g.fillStyle = '#555'; g.textAlign = 'center'; g.font = '12px sans-serif';
      g.fillText('the trade-study plane needs two outputs', W / 2, H / 2);
      return;
    }
    const [a, b] = ok;
    const box = { L: 78, T: 24, w: W - 92, h: H - 62 };
    const xs = view.plane.map((p) => p[0]), ys = view.plane.map((p) => p[1]);
    const xr = [0, Math.max(...xs) * 1.2 || 1], yr = [0, Math.max(...ys) * 1.2 || 1];
    axes(g, W, H, box, xr, yr, `3σ ${a.output} (${a.units})`, `3σ ${b.output} (${b.units})`);
    g.fillStyle = '#333'; g.textAlign = 'left';
    g.fillText(`trade study: 3σ ${b.output} against 3σ ${a.output}, every setting tried`, box.L, 14);
    const X = (v) => box.L + (box.w * (v - xr[0])) / (xr[1] - xr[0]);
    const Y = (v) => box.T + box.h - (box.h * (v - yr[0])) / (yr[1] - yr[0]);
    g.strokeStyle = '#b0aa9a'; g.beginPath();
    view.plane.forEach((p, i) => { if (i === 0) g.moveTo(X(p[0]), Y(p[1])); else g.lineTo(X(p[0]), Y(p[1])); });
    g.stroke();
    g.fillStyle = '#8a8476';
    for (const p of view.plane) { g.beginPath(); g.arc(X(p[0]), Y(p[1]), 2.5, 0, 2 * Math.PI); g.fill(); }
    const cur = view.plane[view.plane.length - 1];
    g.fillStyle = '#d9480f'; g.strokeStyle = '#222';
    g.beginPath(); g.arc(X(cur[0]), Y(cur[1]), 6, 0, 2 * Math.PI); g.fill(); g.stroke();
    g.fillStyle = '#222'; g.textAlign = 'left';
    g.fillText(`now: ${fmt(cur[0])}, ${fmt(cur[1])}`, Math.min(X(cur[0]) + 9, W - 150), Y(cur[1]) - 8);
  }

  // ---------------------------------------------------------------- optimise

  // The optimiser's path, as its iterates arrive: objective per evaluation
  // (left) and each pot's setting per evaluation (right).
  view.opt = { run: 0, start: null, points: [], done: null };

  function onOptimize(m) {
    const o = view.opt;
    if (m.event === 'start') {
      view.opt = { run: m.run, start: m, points: [], done: null };
      $('btn-opt-cancel').disabled = false;
      $('btn-optimise').disabled = true;
      const st = $('opt-status');
      st.dataset.run = String(m.run);
      st.dataset.state = 'running';
      const cons = m.subject_to.map((c) => `${c.label} ${c.op === '<=' ? '≤' : '≥'} ${fmt(c.limit)} ${c.units}`);
      st.textContent = `Optimisation ${m.run}: minimize ${m.minimize.label} over ${m.over.join(', ')}` +
        (cons.length ? ` subject to ${cons.join(', ')}` : '') + (m.stability ? ', every root in the left half-plane' : '') +
        ` (${m.estimator}, t2 = ${m.t2} s) — running…`;
    } else if (m.run !== o.run) {
      return;
    } else if (m.event === 'iterate') {
      o.points.push(m.point);
      const st = $('opt-status');
      st.dataset.evaluations = String(o.points.length);
      if (o.start) {
        st.textContent = st.textContent.replace(/ — .*$/, '') +
          ` — ${o.points.length} evaluations, best ${m.best == null ? '(none feasible yet)' : fmt(m.best) + ' ' + o.start.minimize.units}`;
      }
    } else if (m.event === 'done' || m.event === 'error') {
      o.done = m;
      $('btn-opt-cancel').disabled = true;
      $('btn-optimise').disabled = false;
      const st = $('opt-status');
      st.dataset.state = m.event === 'error' ? 'error' : (m.cancelled ? 'cancelled' : 'done');
      if (m.event === 'error') {
        st.textContent = `Optimisation ${m.run} failed: ${m.message}`;
      } else if (m.optimum) {
        const at = m.over.map((p, i) => `${p} = ${m.optimum.x[i].toFixed(6)}`).join(', ');
        const f0 = m.start ? m.start.objective : NaN;
        st.textContent = `Optimisation ${m.run} ${m.cancelled ? 'cancelled' : 'done'} (${m.status}, ${m.evaluations} evaluations): ` +
          `optimum ${o.start.minimize.label} = ${fmt(m.optimum.objective)} ${o.start.minimize.units} at ${at}` +
          (Number.isFinite(f0) ? ` (${(100 * (f0 - m.optimum.objective) / f0).toFixed(2)} % below the start)` : '');
        st.dataset.optimum = JSON.stringify(m.optimum.x);
        $('btn-opt-apply').disabled = false;
      } else {
        st.textContent = `Optimisation ${m.run} ${m.cancelled ? 'cancelled' : 'done'}: no feasible point in ${m.evaluations} evaluations.`;
      }
    }
    drawOptimise();
  }

  function drawOptimise() {
    const cv = $('opt-path');
    const g = cv.getContext('2d');
    const W = cv.width, H = cv.height, half = Math.floor(W / 2);
    const o = view.opt;
    g.fillStyle = '#fbfaf5'; g.fillRect(0, 0, W, H);
    if (!o.start) {
      g.fillStyle = '#555'; g.textAlign = 'center'; g.font = '12px sans-serif';
      g.fillText('Optimise runs anacomp optimize on the pots; its path is drawn here', W / 2, H / 2);
      return;
    }
    const pts = o.points.filter((p) => Number.isFinite(p.objective));
    const panel = (x0, w, series, yl, title, yr) => {
      const box = { L: x0 + 70, T: 22, w: w - 84, h: H - 58 };
      const n = Math.max(o.points.length - 1, 1);
      const xr = [0, n];
      const ys = series.flatMap((s) => s.pts.concat(s.dots || []).map((p) => p[1]));
      yr = yr || (ys.length ? niceRange(Math.min(...ys), Math.max(...ys)) : [0, 1]);
      g.save(); g.beginPath(); g.rect(x0, 0, w, H); g.clip(); g.translate(x0, 0);
      axes(g, w, H, { ...box, L: 70 }, xr, yr, 'evaluation', yl);
      g.fillStyle = '#333'; g.textAlign = 'left'; g.fillText(title, 70, 14);
      const X = (v) => 70 + (box.w * (v - xr[0])) / (xr[1] - xr[0]);
      const Y = (v) => box.T + box.h - (box.h * (v - yr[0])) / (yr[1] - yr[0]);
      series.forEach((s, k) => {
        g.strokeStyle = s.colour || COLOURS[k % COLOURS.length]; g.lineWidth = 1.5; g.beginPath();
        s.pts.forEach((p, i) => { if (i === 0) g.moveTo(X(p[0]), Y(p[1])); else g.lineTo(X(p[0]), Y(p[1])); });
        g.stroke();
        for (const p of s.dots || []) {
          g.fillStyle = p[2] ? '#1c4f9c' : '#fbfaf5'; g.strokeStyle = '#1c4f9c';
          g.beginPath(); g.arc(X(p[0]), Y(p[1]), 2.5, 0, 2 * Math.PI); g.fill(); g.stroke();
        }
        if (s.label) { g.fillStyle = s.colour || COLOURS[k % COLOURS.length]; g.fillText(s.label, w - 150, 34 + 14 * k); }
      });
      g.restore();
    };
    const idx = (p) => o.points.indexOf(p);
    let best = Infinity;
    const bestLine = [];
    o.points.forEach((p, i) => { if (p.feasible && p.objective < best) best = p.objective; if (Number.isFinite(best)) bestLine.push([i, best]); });
    panel(0, half, [
      { pts: [], dots: pts.map((p) => [idx(p), p.objective, p.feasible]) },
      { pts: bestLine, colour: '#d9480f', label: 'best feasible' },
    ], `${o.start.minimize.label} (${o.start.minimize.units})`, `${o.start.minimize.label} at each evaluation (filled: feasible)`);
    panel(half, W - half, o.start.over.map((name, k) => ({
      pts: o.points.map((p, i) => [i, p.x[k]]), label: name, colour: COLOURS[k % COLOURS.length],
    })), 'setting', 'the pots along the path', [0, 1]);
  }

  // ---------------------------------------------------------------- controls

  function wire() {
    for (const b of document.querySelectorAll('.mode-btn')) {
      b.addEventListener('click', () => request({ type: 'mode', mode: b.dataset.mode }));
    }
    $('btn-single').addEventListener('click', () => request({ type: 'single_run' }));
    $('btn-reset-lamps').addEventListener('click', () => request({ type: 'reset_lamps' }));
    $('dvm-select').addEventListener('change', () => { view.dvm = $('dvm-select').value; drawReadout(); drawLamps(); });
    $('btn-scope').addEventListener('click', () => {
      const signals = $('scope-signals').value.split(/[\s,]+/).filter(Boolean);
      request({ type: 'scope', signals });
    });
    $('btn-xy').addEventListener('click', () => request({ type: 'xy', x: $('xy-x').value, y: $('xy-y').value }));
    $('btn-xy-clear').addEventListener('click', () => request({ type: 'xy' }));
    $('btn-stats').addEventListener('click', () => {
      const outputs = $('stats-outputs').value.split(/[\s,]+/).filter(Boolean);
      request({ type: 'stats', input: $('stats-input').value, outputs, intensity: Number($('stats-q').value) });
    });
    $('variant').addEventListener('change', () => {
      const v = $('variant').value;
      request({ type: 'variant', name: v === '' ? null : v });
    });
    $('btn-strip').addEventListener('click', () => showRecorder(view.rep ? view.rep.rep : 0));
    const save = (into) => {
      const name = $('save-name').value.trim();
      const description = $('save-description').value;
      let confirm = false;
      if (into === 'original') {
        confirm = window.confirm(`Write these settings into ${view.panel.patch} itself? Every other line and comment of the file is kept.`);
        if (!confirm) return;
      }
      request({ type: 'save', name, description, into, confirm });
    };
    $('btn-optimise').addEventListener('click', () => {
      const msg = { type: 'optimize', allow_unstable: $('opt-unstable').checked };
      const mz = $('opt-minimize').value.trim();
      if (mz) msg.minimize = mz;
      const sub = $('opt-subject').value.split(/[\s,]+/).filter(Boolean);
      if (sub.length) msg.subject_to = sub;
      const over = $('opt-over').value.split(/[\s,]+/).filter(Boolean);
      if (over.length) msg.over = over;
      request(msg);
    });
    $('btn-opt-cancel').addEventListener('click', () => request({ type: 'optimize_cancel' }));
    $('btn-opt-apply').addEventListener('click', () => request({ type: 'optimize_apply' }));
    $('btn-save-new').addEventListener('click', () => save('new'));
    $('btn-save-original').addEventListener('click', () => save('original'));
  }

  wire();
  drawScope();
  drawOptimise();
  connect();
})();
