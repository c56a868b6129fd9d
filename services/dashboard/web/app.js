// iwm dashboard: one page, routes in the hash (#/, #/container/ID, #/plan, #/water, #/health),
// data from /api/*, live changes from /api/events (server-sent events). Text from the graph is
// only ever set as textContent (never parsed as HTML).
'use strict';

const BAND_COLOURS = { '0-25': '#c0392b', '25-50': '#e67e22', '50-75': '#27ae60', '75-100': '#2471a3' };
const MODALITY_COLOURS = { probe: '#8e44ad', feel: '#d35400', appearance: '#16a085' };
const state = { route: '', charts: [], overview: null, container: null, liveSeq: 0, health: null };

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}
const day = (s) => (s === undefined || s === null || s < 0 ? '–' : 'day ' + (s / 86400).toFixed(2));
const pct = (v) => (v === undefined || v === null ? '–' : v.toFixed(1) + ' %');
function message(text, error) {
  const m = document.getElementById('message');
  m.textContent = text || '';
  m.className = error ? 'error' : '';
}
// A static snapshot (iwm_dashboard export: the run report) carries its documents instead of
// the API: no live stream, no actions.
const STATIC = window.IWM_STATIC || null;
async function getJson(url) {
  if (STATIC) {
    if (url.startsWith('/api/containers/')) {
      const c = STATIC.containers[decodeURIComponent(url.slice(16))];
      if (!c) throw new Error('not in this report: ' + url);
      return c;
    }
    return STATIC[url.slice(5)];
  }
  const r = await fetch(url, { cache: 'no-store' });
  if (!r.ok) throw new Error(url + ': ' + r.status + ' ' + (await r.text()));
  return r.json();
}
function destroyCharts() {
  for (const c of state.charts) c.destroy();
  state.charts = [];
}
function setRendered(route, t0) {
  window.iwmRenderedAt = performance.now();  // since the navigation started
  window.iwmRenderMs = window.iwmRenderedAt - t0;
  document.body.dataset.rendered = route;
}

// ---- operator actions ----
function token() { return sessionStorage.getItem('iwm_token') || ''; }
async function act(path, body) {
  if (STATIC) return message('This is a report of a finished run: actions need the live dashboard.', true);
  const headers = { 'Content-Type': 'application/json' };
  if (token()) headers.Authorization = 'Bearer ' + token();
  try {
    const r = await fetch(path, { method: 'POST', headers, body: body ? JSON.stringify(body) : '' });
    const j = await r.json().catch(() => ({ error: r.statusText }));
    if (r.status === 401) return message('Refused: ' + j.error + ' (paste the token at the top right)', true);
    if (!r.ok && r.status !== 202) return message((j.status || 'error') + ': ' + (j.reason || j.error), true);
    message(j.action + (j.container_id ? ' ' + j.container_id : '') + ': ' + j.status + ' — ' + j.reason);
  } catch (e) {
    message('The dashboard did not answer: ' + e, true);
  }
}

// ---- overview ----
function tile(c) {
  const alerts = (c.alerts || []).length;
  const a = el('a', { class: 'tile band-' + c.band, href: '#/container/' + encodeURIComponent(c.id),
                      id: 'tile-' + c.id, dataset: { aw: c.available_water_pct.toFixed(1), band: c.band },
                      title: (c.alerts || []).join('\n') },
    el('div', { class: 'id', text: c.id + ' · ' + c.slot }),
    el('div', { class: 'aw', text: pct(c.available_water_pct) }),
    el('div', { text: 'band ' + c.band + (c.confidence >= 0 ? ' · conf ' + c.confidence.toFixed(2) : '') }),
    el('div', { text: 'last ' + day(c.last_visit_s) + ' · ' + c.location }),
    el('div', { text: 'due ' + day(c.next_due_s) }),
    c.operator_hold ? el('div', { class: 'hold', text: c.operator_hold }) : null,
    alerts ? el('span', { class: 'alert', text: '!' + alerts }) : null);
  return a;
}
async function renderOverview(view, t0) {
  const o = await getJson('/api/overview');
  state.overview = o;
  const filter = el('input', { class: 'filter', id: 'filter', placeholder: 'filter: id, slot, band, alert' });
  const grid = el('div', { class: 'tiles', id: 'tiles' });
  const frag = document.createDocumentFragment();
  for (const c of o.containers) frag.append(tile(c));
  grid.append(frag);
  filter.addEventListener('input', () => {
    const q = filter.value.toLowerCase();
    for (const t of grid.children) t.style.display = t.textContent.toLowerCase().includes(q) || t.title.toLowerCase().includes(q) ? '' : 'none';
  });
  const legend = el('div', { class: 'legend' });
  for (const [b, colour] of Object.entries(BAND_COLOURS)) {
    const s = el('span', { text: b + ' % available water (' + (o.bands[b] || 0) + ')' });
    s.style.setProperty('--c', colour);
    legend.append(s);
  }
  const plural = (n, w) => n + ' ' + w + (n === 1 ? '' : 's');
  view.append(el('h2', { text: plural(o.containers.length, 'container') + (o.alerts ? ' · ' + plural(o.alerts, 'alert') : '') }),
              legend, filter, grid);
  updateClock(o.now_s, o.schedule_paused);
  setRendered('overview', t0);
}
function onStatusOverview(c) {
  const old = document.getElementById('tile-' + c.id);
  if (!old || !state.overview) return;
  const i = state.overview.containers.findIndex((x) => x.id === c.id);
  const merged = Object.assign({}, i >= 0 ? state.overview.containers[i] : {}, c);
  merged.band = bandOf(merged.available_water_pct);
  if (i >= 0) state.overview.containers[i] = merged;
  const t = tile(merged);
  t.classList.add('flash');
  old.replaceWith(t);
  setTimeout(() => t.classList.remove('flash'), 1500);
}
function bandOf(aw) { return aw < 25 ? '0-25' : aw < 50 ? '25-50' : aw < 75 ? '50-75' : '75-100'; }

// ---- container ----
async function renderContainer(view, id, t0) {
  const d = await getJson('/api/containers/' + encodeURIComponent(id));
  state.container = d;
  const c = d.container;
  view.append(el('h2', { text: 'Container ' + c.id + ' · slot ' + c.slot + ' · ' + c.texture }));
  view.append(el('div', { class: 'facts' },
    el('div', { id: 'fact-aw' }, el('b', { text: pct(c.available_water_pct) }), 'available water (belief)'),
    el('div', {}, el('b', { text: '± ' + (c.taw_mm > 0 ? (100 * c.sigma_mm / c.taw_mm).toFixed(1) : '–') + ' pp' }), '1σ'),
    el('div', {}, el('b', { text: c.taw_mm.toFixed(1) + ' mm' }), 'TAW'),
    el('div', {}, el('b', { text: c.raw_mm.toFixed(1) + ' mm' }), 'RAW (' + pct(c.raw_pct) + ' line)'),
    el('div', {}, el('b', { text: String(c.visits) }), 'visits'),
    el('div', {}, el('b', { id: 'fact-location', text: c.location }),
       el('span', { id: 'fact-hold', text: c.operator_hold || 'no operator hold' }))));
  const ml = el('input', { id: 'irrigate-ml', type: 'number', min: '1', step: '10', value: '200' });
  const hours = el('input', { id: 'skip-hours', type: 'number', min: '1', step: '1', value: '24' });
  const base = '/api/containers/' + encodeURIComponent(c.id);
  view.append(el('div', { class: 'actions' },
    el('button', { id: 'act-visit', type: 'button', onclick: () => act(base + '/visit') }, 'Visit now'),
    el('button', { id: 'act-irrigate', type: 'button', onclick: () => act(base + '/irrigate', { ml: Number(ml.value) }) }, 'Irrigate'), ml, 'ml',
    el('button', { id: 'act-skip', type: 'button', onclick: () => act(base + '/skip', { hours: Number(hours.value) }) }, 'Skip'), hours, 'h',
    el('button', { id: 'act-pause', type: 'button', onclick: () => act(base + '/pause') }, 'Pause'),
    el('button', { id: 'act-resume', type: 'button', onclick: () => act(base + '/resume') }, 'Resume')));

  const box = el('div', { class: 'chart-box' }, el('canvas', { id: 'water-chart' }));
  view.append(el('div', { class: 'legend', text: 'Available water, % of TAW (0 = wilting point, 100 = field capacity), against the day of the season; irrigations in litres (right axis). History: ' + d.history }), box);
  drawContainerChart(d);

  const visits = el('table', { id: 'visits' }, el('tr', {}, ...['visit', 'started', 'duration', 'status', 'steps'].map((h) => el('th', { text: h }))));
  for (const v of d.visits) {
    const steps = el('details', {}, el('summary', { text: v.steps.length + ' steps' }));
    // The steps' table is built when opened: a page of 50 visits draws 50 rows, not 400.
    steps.addEventListener('toggle', () => {
      if (!steps.open || steps.querySelector('table')) return;
      const st = el('table', {}, el('tr', {}, ...['step', 'status', 'at', 'took'].map((h) => el('th', { text: h }))));
      for (const s of v.steps) {
        st.append(el('tr', {}, el('td', { text: s.step }), el('td', { text: s.status }),
                      el('td', { text: day(s.time_s) }), el('td', { class: 'num', text: s.duration_s.toFixed(0) + ' s' })));
      }
      steps.append(st);
    });
    visits.append(el('tr', {}, el('td', { text: v.visit_id }), el('td', { text: day(v.started_s) }),
                     el('td', { class: 'num', text: v.status === 'running' ? 'running' : (v.duration_s / 60).toFixed(1) + ' min' }),
                     el('td', { text: v.status + (v.reason ? ': ' + v.reason : '') }), el('td', {}, steps)));
  }
  view.append(el('h2', { text: 'Visits' }), visits);
  const ev = el('table', { id: 'events' }, el('tr', {}, ...['kind', 'id', 'status', 'reason'].map((h) => el('th', { text: h }))));
  for (const e of [...d.events].reverse()) ev.append(eventRow(e));
  view.append(el('h2', { text: 'Events since the dashboard started' }), ev);
  setRendered('container', t0);
}
function eventRow(e) {
  return el('tr', {}, el('td', { text: e.kind + (e.action ? ' ' + e.action : '') }), el('td', { text: e.id }),
            el('td', { text: e.status }), el('td', { text: e.reason }));
}
function drawContainerChart(d) {
  const c = d.container;
  const x = (s) => s / 86400;
  const belief = d.water.filter((w) => w.available_water_pct !== undefined)
    .map((w) => ({ x: x(w.time_s), y: w.available_water_pct }));
  const upper = d.water.filter((w) => w.sigma_pct !== undefined).map((w) => ({ x: x(w.time_s), y: Math.min(100, w.available_water_pct + w.sigma_pct) }));
  const lower = d.water.filter((w) => w.sigma_pct !== undefined).map((w) => ({ x: x(w.time_s), y: Math.max(0, w.available_water_pct - w.sigma_pct) }));
  const fused = d.assessments.map((a) => ({ x: x(a.time_s), y: a.available_water_pct }));
  const datasets = [
    { label: 'belief −1σ', data: lower, borderWidth: 0, pointRadius: 0, fill: false, borderColor: 'rgba(36,113,163,0)' },
    { label: 'belief ±1σ', data: upper, borderWidth: 0, pointRadius: 0, fill: '-1', backgroundColor: 'rgba(36,113,163,0.18)', borderColor: 'rgba(36,113,163,0)' },
    { label: 'belief (water balance + visits)', data: belief, borderColor: '#2471a3', borderWidth: 2, pointRadius: 0 },
    { label: 'assessment (fused)', data: fused, showLine: false, pointRadius: 5, pointStyle: 'rectRot', borderColor: '#1c2833', backgroundColor: '#1c2833' },
  ];
  for (const [m, colour] of Object.entries(MODALITY_COLOURS)) {
    const pts = [];
    for (const a of d.assessments) {
      for (const e of a.modalities || []) if (e.modality === m && e.valid) pts.push({ x: x(a.time_s), y: e.available_water_pct });
    }
    if (pts.length) datasets.push({ label: m, data: pts, showLine: false, pointRadius: 3, borderColor: colour, backgroundColor: colour });
  }
  if (d.truth.length) {
    datasets.push({ label: "world's truth (simulation)", data: d.truth.map((t) => ({ x: x(t.time_s), y: t.available_water_pct })),
                    borderColor: '#7f8c8d', borderDash: [6, 4], borderWidth: 1.5, pointRadius: 0 });
  }
  const xs = [...belief, ...fused, ...d.truth.map((t) => ({ x: x(t.time_s) }))].map((p) => p.x);
  const xmin = xs.length ? Math.min(...xs) : 0, xmax = xs.length ? Math.max(...xs) : 1;
  datasets.push({ label: 'RAW: below it the plant is stressed', data: [{ x: xmin, y: c.raw_pct }, { x: xmax, y: c.raw_pct }],
                  borderColor: '#c0392b', borderDash: [2, 3], borderWidth: 1.5, pointRadius: 0 });
  const irr = d.irrigations.filter((i) => i.status === 'applied').map((i) => ({ x: x(i.time_s), y: i.volume_l }));
  if (irr.length) datasets.push({ label: 'irrigation applied (l)', type: 'bar', data: irr, yAxisID: 'litres', backgroundColor: 'rgba(41,128,185,0.55)', barThickness: 4 });
  const chart = new Chart(document.getElementById('water-chart'), {
    type: 'line',
    data: { datasets },
    options: {
      // Data as {x, y} sorted by x: no parsing (the server thins long lines, chart_points).
      animation: false, parsing: false, normalized: true, maintainAspectRatio: false,
      interaction: { mode: 'nearest', intersect: false },
      scales: {
        x: { type: 'linear', title: { display: true, text: 'day of the season' }, ticks: { maxTicksLimit: 12 } },
        y: { min: 0, max: 100, title: { display: true, text: 'available water (%)' }, ticks: { stepSize: 20 } },
        litres: { position: 'right', min: 0, title: { display: true, text: 'irrigation (l)' }, grid: { drawOnChartArea: false }, display: irr.length > 0 },
      },
      plugins: { legend: { position: 'bottom', labels: { filter: (item) => item.text !== 'belief −1σ' } } },
    },
  });
  state.charts.push(chart);
}

// ---- plan ----
async function renderPlan(view, t0) {
  const p = await getJson('/api/plan');
  view.append(el('h2', { text: 'Coming visits' + (p.paused ? ' (the schedule is paused)' : '') }));
  const t = el('table', { id: 'plan' }, el('tr', {}, ...['#', 'container', 'slot', 'starts', 'in', 'why'].map((h) => el('th', { text: h }))));
  p.visits.forEach((v, i) => {
    t.append(el('tr', {}, el('td', { class: 'num', text: String(i + 1) }),
                el('td', {}, el('a', { href: '#/container/' + encodeURIComponent(v.container_id), text: v.container_id })),
                el('td', { text: v.slot || '' }), el('td', { text: day(v.due_s) }),
                el('td', { class: 'num', text: v.due_s - p.now_s < 180 ? 'now' : ((v.due_s - p.now_s) / 3600).toFixed(1) + ' h' }),
                el('td', { text: v.reason })));
  });
  view.append(t);
  const box = el('div', { class: 'chart-box small' }, el('canvas', { id: 'plan-chart' }));
  view.append(el('div', { class: 'legend', text: "The UGV's timeline: hours from now until each visit starts" }), box);
  state.charts.push(new Chart(document.getElementById('plan-chart'), {
    type: 'bar',
    data: { labels: p.visits.map((v) => v.container_id), datasets: [{ label: 'starts in (h)', data: p.visits.map((v) => Math.max(0, (v.due_s - p.now_s) / 3600)), backgroundColor: '#2471a3' }] },
    options: { indexAxis: 'y', animation: false, maintainAspectRatio: false,
               scales: { x: { title: { display: true, text: 'hours from now' } } }, plugins: { legend: { display: false } } },
  }));
  const u = el('table', { id: 'ugvs' }, el('tr', {}, ...['UGV', 'mission', 'state', 'location', 'carrying', 'progress', 'odometry'].map((h) => el('th', { text: h }))));
  for (const g of p.ugvs) {
    u.append(el('tr', {}, el('td', { text: g.ugv_id }), el('td', { text: g.mission_id }), el('td', { text: g.mission_state }),
                el('td', { text: g.location }), el('td', { text: g.carrying }), el('td', { class: 'num', text: (100 * g.progress).toFixed(0) + ' %' }),
                el('td', { class: 'num', text: g.odometry_m.toFixed(0) + ' m' })));
  }
  view.append(el('h2', { text: 'UGVs' }), u);
  updateClock(p.now_s, p.paused);
  setRendered('plan', t0);
}

// ---- water ----
async function renderWater(view, t0) {
  const w = await getJson('/api/water');
  view.append(el('h2', { text: 'Water used: ' + w.season_l.toFixed(2) + ' l this season (' + w.source + ')' }));
  const box = el('div', { class: 'chart-box small' }, el('canvas', { id: 'water-day-chart' }));
  view.append(el('div', { class: 'legend', text: 'Litres applied per day of the season, all containers' }), box);
  state.charts.push(new Chart(document.getElementById('water-day-chart'), {
    type: 'bar',
    data: { labels: w.per_day.map((d) => 'day ' + d.day), datasets: [{ label: 'applied (l)', data: w.per_day.map((d) => d.litres), backgroundColor: '#2471a3' }] },
    options: { animation: false, maintainAspectRatio: false, scales: { y: { title: { display: true, text: 'litres' }, beginAtZero: true } }, plugins: { legend: { display: false } } },
  }));
  const t = el('table', { id: 'water-table' }, el('tr', {}, ...['container', 'irrigations', 'season (l)', 'per day (l)'].map((h) => el('th', { text: h }))));
  for (const c of w.per_container) {
    const days = Object.entries(c.days).map(([d, l]) => 'day ' + d + ': ' + l.toFixed(2)).join(', ');
    t.append(el('tr', {}, el('td', {}, el('a', { href: '#/container/' + encodeURIComponent(c.container_id), text: c.container_id })),
                el('td', { class: 'num', text: String(c.irrigations || '') }), el('td', { class: 'num', text: c.total_l.toFixed(3) }), el('td', { text: days })));
  }
  view.append(t);
  setRendered('water', t0);
}

// ---- health ----
async function renderHealth(view, t0) {
  const h = await getJson('/api/health');
  state.health = h;
  view.append(el('h2', { text: h.services.length + ' services · ' + h.problems + ' with a problem' }));
  const t = el('table', { id: 'health' }, el('tr', {}, ...['service', 'state', 'detail', 'host / pid', 'last heartbeat', 'uptime', 'rejects', 'memory', 'unmatched peers'].map((x) => el('th', { text: x }))));
  for (const s of h.services) {
    t.append(el('tr', { id: 'svc-' + s.service }, el('td', { text: s.service }), el('td', { class: 'state-' + s.state, text: s.state }),
                el('td', { text: s.detail }), el('td', { text: s.host + ' / ' + s.pid }),
                el('td', { class: 'num', text: s.last_heartbeat_age_s.toFixed(1) + ' s ago' }),
                el('td', { class: 'num', text: (s.uptime_s / 60).toFixed(1) + ' min' }), el('td', { class: 'num', text: String(s.rejects) }),
                el('td', { class: 'num', text: s.resident_memory_mb.toFixed(0) + ' MB' }), el('td', { text: s.unmatched_peers.join(', ') })));
  }
  view.append(t);
  const e = el('table', { id: 'errors' }, el('tr', {}, ...['kind', 'id', 'container', 'status', 'reason'].map((x) => el('th', { text: x }))));
  for (const x of h.errors) e.append(el('tr', {}, el('td', { text: x.kind }), el('td', { text: x.id }), el('td', { text: x.container_id }), el('td', { text: x.status }), el('td', { text: x.reason })));
  view.append(el('h2', { text: 'Errors since the dashboard started' }), e);
  setRendered('health', t0);
}

// ---- frame ----
function updateClock(now_s, paused) {
  if (now_s !== undefined) document.getElementById('clock').textContent = day(now_s);
  if (paused !== undefined) {
    document.getElementById('schedule-state').textContent = paused ? 'schedule paused' : '';
    document.getElementById('schedule-toggle').textContent = paused ? 'Resume schedule' : 'Pause schedule';
    document.getElementById('schedule-toggle').dataset.paused = paused ? '1' : '0';
  }
}
async function refreshHealthBadge() {
  try {
    const h = await getJson('/api/health');
    document.getElementById('health-badge').textContent = h.problems ? String(h.problems) : '';
  } catch (e) { /* the next try says it */ }
}
async function route() {
  const hash = location.hash || '#/';
  state.route = hash;
  destroyCharts();
  const view = document.getElementById('view');
  view.replaceChildren();
  document.body.dataset.rendered = '';
  for (const a of document.querySelectorAll('header nav a')) a.classList.toggle('active', a.getAttribute('href') === hash);
  const t0 = performance.now();
  try {
    if (hash.startsWith('#/container/')) await renderContainer(view, decodeURIComponent(hash.slice(12)), t0);
    else if (hash === '#/plan') await renderPlan(view, t0);
    else if (hash === '#/water') await renderWater(view, t0);
    else if (hash === '#/health') await renderHealth(view, t0);
    else await renderOverview(view, t0);
  } catch (e) {
    view.append(el('p', { class: 'error', text: String(e) }));
  }
}
function connectLive() {
  const live = document.getElementById('live');
  const es = new EventSource('/api/events');
  es.addEventListener('hello', () => { live.textContent = 'live'; live.className = 'live on'; });
  es.onerror = () => { live.textContent = 'reconnecting'; live.className = 'live off'; };
  const seen = (e) => { state.liveSeq = Number(e.lastEventId) || state.liveSeq; document.body.dataset.liveSeq = state.liveSeq; };
  es.addEventListener('status', (e) => {
    seen(e);
    const c = JSON.parse(e.data);
    updateClock(c.stamp_s);
    if (state.route === '#/' || state.route === '') onStatusOverview(c);
    if (state.container && state.route === '#/container/' + encodeURIComponent(c.id)) {
      const f = document.querySelector('#fact-aw b');
      if (f) f.textContent = pct(c.available_water_pct);
      document.getElementById('fact-location').textContent = c.location;
      document.getElementById('fact-hold').textContent = c.operator_hold || 'no operator hold';
    }
  });
  es.addEventListener('assessment', (e) => {
    seen(e);
    const a = JSON.parse(e.data);
    if (state.route === '#/' || state.route === '') {
      onStatusOverview({ id: a.container_id, confidence: a.confidence, last_assessment: a });
    }
    // When each assessment was on the page (the browser test measures the delay).
    window.iwmSeen = window.iwmSeen || {};
    window.iwmSeen[a.container_id + '@' + a.visit_id] = Date.now();
    document.body.dataset.lastAssessment = a.container_id + '@' + a.visit_id;
    if (state.container && state.route === '#/container/' + encodeURIComponent(a.container_id) && state.charts.length) {
      const ch = state.charts[0];
      const ds = ch.data.datasets.find((d) => d.label === 'assessment (fused)');
      if (ds) { ds.data.push({ x: a.time_s / 86400, y: a.available_water_pct }); ch.update('none'); }
    }
  });
  es.addEventListener('plan', (e) => { seen(e); const p = JSON.parse(e.data); updateClock(p.now_s, p.paused); });
  es.addEventListener('health', (e) => { seen(e); refreshHealthBadge(); });
  es.addEventListener('event', (e) => {
    seen(e);
    const x = JSON.parse(e.data);
    const table = document.getElementById('events');
    if (table && state.route === '#/container/' + encodeURIComponent(x.container_id)) {
      table.firstChild.after(eventRow(x));  // newest first, under the header
    }
    if (x.kind === 'operator') message('operator ' + x.action + (x.container_id ? ' ' + x.container_id : '') + ': ' + x.status + ' — ' + x.reason, x.status === 'rejected');
  });
  es.addEventListener('resync', (e) => { seen(e); route(); });
}
document.addEventListener('DOMContentLoaded', () => {
  const t = document.getElementById('token');
  t.value = token();
  t.addEventListener('change', () => sessionStorage.setItem('iwm_token', t.value.trim()));
  document.getElementById('schedule-toggle').addEventListener('click', (e) =>
    act(e.target.dataset.paused === '1' ? '/api/schedule/resume' : '/api/schedule/pause'));
  window.addEventListener('hashchange', route);
  if (STATIC) document.body.classList.add('static');  // a report: no actions, no token
  route();
  if (STATIC) {
    document.getElementById('live').textContent = 'report';
    return;
  }
  connectLive();
  refreshHealthBadge();
  setInterval(refreshHealthBadge, 5000);
});
