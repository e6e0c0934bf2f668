// grainflow dashboard: hash routes #/jobs, #/new, #/sweep/<id>, #/job/<id>.
import { api, apiOptional, live, TERMINAL, token } from './api.js';
import { renderNewSweep } from './form.js';
import { ci, drawLines, fitLines, lawLines, num, PALETTE, plotCard, resizeAll, showEmpty } from './plots.js';
import { mountViewer } from './viewer.js';

const main = document.getElementById('main');
let cleanup = [];  // unsubscribe functions of the current page
let plots = [];

function esc(s) {
  return String(s ?? '').replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}
const fmt = (v, digits = 3) => (typeof v === 'number' && Number.isFinite(v) ? v.toFixed(digits) : '–');
const when = (t) => (t ? new Date(t * 1000).toLocaleString() : '–');

function progressCell(job) {
  const p = job.progress || {};
  if (job.status === 'running') {
    const f = typeof p.fraction === 'number' ? p.fraction : 0;
    const k = p.packing;  // the packing phase: its settling energy against the threshold that ends it
    const detail = k && typeof k.kinetic_ratio === 'number'
      ? ` ${esc(k.stage || '')}, ${esc(k.grains)} grains, KE ${k.kinetic_ratio.toExponential(1)} / ${Number(k.kinetic_tolerance).toExponential(0)}` +
        (Number.isInteger(k.fast_grains) && Number.isInteger(k.fast_grains_allowed)
          ? `, fast grains ${k.fast_grains} / ${k.fast_grains_allowed}` : '') +
        (p.eta_s > 0 ? `, ETA ${Math.round(p.eta_s)} s` : '')
      : (typeof p.T === 'number' ? ` T=${p.T.toFixed(2)}` : '');
    const r = p.ranks;  // a run on MPI ranks: the grains' work imbalance (max / mean) at the last migration
    const ranks = !r ? '' : typeof r.imbalance === 'number'
      ? `, ${esc(r.ranks)} ranks, imbalance ${r.imbalance.toFixed(2)}` : `, ${esc(r.ranks)} ranks`;
    return `<progress max="1" value="${f}" aria-label="progress"></progress> ${Math.round(f * 100)}%` +
      ` <span class="muted">${esc(p.phase || '')}${detail}${ranks}</span>`;
  }
  if (job.status === 'succeeded') return '<progress max="1" value="1" aria-label="progress"></progress> 100%';
  return '';
}
const statusCell = (s) => `<span class="status status-${esc(s)}">${esc(s)}</span>`;

// ---------------------------------------------------------------- Jobs
async function renderJobs(params) {
  main.innerHTML = `<h1>Jobs</h1>
    <form class="filters" id="job-filters">
      <div><label for="flt-status">status</label><select id="flt-status" name="status">
        <option value="">any</option><option>queued</option><option>running</option><option>succeeded</option>
        <option>failed</option><option>cancelled</option></select></div>
      <div><label for="flt-preset">preset</label><select id="flt-preset" name="preset"><option value="">any</option>
        <option>D1</option><option>D2</option><option>S1</option><option>S2</option>
        <option value="S1_loose">S1-loose</option><option value="S1_dense">S1-dense</option>
        <option value="D1_loose">D1-loose</option><option>settling</option>
        <option>dam_break</option></select></div>
      <div><label for="flt-submerged">submerged</label><select id="flt-submerged" name="submerged">
        <option value="">any</option><option value="true">yes</option><option value="false">no</option></select></div>
      <div><label for="flt-sweep">sweep id</label><input id="flt-sweep" name="sweep" type="text" size="18"></div>
    </form>
    <div class="card table-wrap"><table id="jobs-table"><thead><tr><th>job</th><th>status</th><th>progress</th>
      <th>preset</th><th class="hide-narrow">resolution</th><th>a</th><th class="hide-narrow">sweep</th>
      <th class="hide-narrow">created</th><th>(x_f−l0)/l0</th></tr></thead><tbody></tbody></table>
      <p id="jobs-total" class="muted"></p></div>`;
  const filters = main.querySelector('#job-filters');
  for (const [k, v] of params) if (filters.elements[k]) filters.elements[k].value = v;
  const tbody = main.querySelector('#jobs-table tbody');
  const rows = new Map();

  const query = () => {
    const q = new URLSearchParams();
    for (const k of ['status', 'preset', 'submerged', 'sweep']) if (filters.elements[k].value) q.set(k, filters.elements[k].value);
    return q;
  };
  const matches = (job) => {
    const q = query();
    if (q.get('status') && job.status !== q.get('status')) return false;
    if (q.get('preset') && job.preset !== q.get('preset')) return false;
    if (q.get('submerged') && String(job.submerged) !== q.get('submerged')) return false;
    if (q.get('sweep') && job.sweep_id !== q.get('sweep')) return false;
    return true;
  };
  function row(job) {
    let tr = rows.get(job.id);
    if (!tr) {
      tr = document.createElement('tr');
      tr.dataset.job = job.id;
      rows.set(job.id, tr);
    }
    const s = job.summary || {};
    tr.innerHTML = `<td><a href="#/job/${esc(job.id)}">${esc(job.id)}</a></td><td>${statusCell(job.status)}</td>
      <td>${progressCell(job)}</td><td>${esc(job.preset)}</td><td class="hide-narrow">${esc(job.resolution)}</td>
      <td class="num">${fmt(job.aspect_ratio, 2)}</td>
      <td class="hide-narrow">${job.sweep_id ? `<a href="#/sweep/${esc(job.sweep_id)}">${esc(job.sweep_id)}</a>` : ''}</td>
      <td class="hide-narrow">${when(job.created_at)}</td><td class="num">${fmt(s.final_runout_over_l0, 2)}</td>`;
    return tr;
  }
  async function load() {
    const q = query();
    history.replaceState(null, '', `#/jobs${q.toString() ? `?${q}` : ''}`);
    q.set('limit', '100');
    const page = await api(`/api/v1/jobs?${q}`);
    tbody.innerHTML = '';
    rows.clear();
    for (const j of page.jobs) tbody.append(row(j));
    main.querySelector('#jobs-total').textContent = `${page.jobs.length} of ${page.total} jobs`;
  }
  filters.addEventListener('change', load);
  filters.addEventListener('submit', (e) => { e.preventDefault(); load(); });
  cleanup.push(live.subscribe((job) => {
    if (!main.contains(tbody)) return;
    if (rows.has(job.id)) row(job);
    else if (matches(job)) tbody.prepend(row(job));
  }));
  await load();
}

// ---------------------------------------------------------------- series and plots of runs
const seriesCache = new Map();  // job id -> series (only for finished jobs: they do not change)
async function seriesOf(job) {
  if (!TERMINAL.has(job.status)) return null;
  if (!seriesCache.has(job.id)) {
    const s = await apiOptional(`/api/v1/jobs/${encodeURIComponent(job.id)}/series`);
    if (!s) return null;
    seriesCache.set(job.id, s.series);
  }
  return seriesCache.get(job.id);
}
const profilesCache = new Map();
async function profilesOf(job) {
  if (!TERMINAL.has(job.status)) return null;
  if (!profilesCache.has(job.id)) {
    const p = await apiOptional(`/api/v1/jobs/${encodeURIComponent(job.id)}/profiles`);
    if (p) profilesCache.set(job.id, p);
    else return null;
  }
  return profilesCache.get(job.id);
}

function makePlots(parent, list) {
  const box = document.createElement('div');
  box.className = 'plots';
  parent.append(box);
  const out = {};
  for (const [id, title] of list) out[id] = plotCard(box, title, id);
  plots = Object.values(out);
  return out;
}

// The front definitions of /series (api/result_format.md): the connected deposit's by default.
const FRONTS = [
  ['deposit', 'connected deposit', 'runout_deposit_over_l0', 'runout_deposit_over_h0'],
  ['threshold', 'one grain thick (threshold)', 'runout_over_l0', 'runout_over_h0'],
  ['x99', '99 % of the volume', 'runout_x99_over_l0', null],
  ['x999', '99.9 % of the volume', 'runout_x999_over_l0', null],
];
let frontChoice = 'deposit';
// A select of the front definition above the runout plots; `redraw` runs when it changes.
function frontSelect(parent, redraw) {
  const box = document.createElement('div');
  box.className = 'filters';
  box.innerHTML = `<div><label for="front-def">front</label><select id="front-def">${FRONTS.map(([id, label]) =>
    `<option value="${id}"${id === frontChoice ? ' selected' : ''}>${esc(label)}</option>`).join('')}</select></div>`;
  parent.append(box);
  box.querySelector('select').addEventListener('change', (e) => {
    frontChoice = e.target.value;
    redraw();
  });
}

// Runs: [{label, job, series, profiles, color}]
function drawRunPlots(p, runs, { profileTimes = false } = {}) {
  const withSeries = runs.filter((r) => r.series && r.series.T);
  // A column of the chosen front, or the threshold front's for results written before the others existed.
  const pick = (r, key, fallback) => r.series[key] || r.series[fallback];
  const line = (key, fallback = key) => withSeries.map((r) => ({ label: r.label, x: r.series.T, y: pick(r, key, fallback) || [], color: r.color }));
  const [, frontLabel, keyL0, keyH0] = FRONTS.find((f) => f[0] === frontChoice);
  if (p.runout_l0) {
    drawLines(p.runout_l0, { xLabel: 'T = t/√(h0/g)', yLabel: `(x_f − l0)/l0, ${frontLabel}`, lines: line(keyL0, 'runout_over_l0') });
    p.runout_l0.card.dataset.front = withSeries.length && withSeries[0].series[keyL0] ? keyL0 : 'runout_over_l0';
  }
  if (p.runout_h0) drawLines(p.runout_h0, { xLabel: 'T = t/√(h0/g)', yLabel: '(x_f − l0)/h0', lines: line(keyH0 || 'runout_deposit_over_h0', 'runout_over_h0') });
  if (p.phi) drawLines(p.phi, { xLabel: 'T = t/√(h0/g)', yLabel: 'φ_mean/φ0', lines: line('phi_mean_over_phi0') });
  if (p.mobilised) drawLines(p.mobilised, { xLabel: 'T = t/√(h0/g)', yLabel: 'moving fraction', lines: line('moving_fraction') });
  if (p.pore) {
    const lines = withSeries.flatMap((r) => [
      { label: `${r.label}, under the column`, x: r.series.T, y: r.series.basal_excess_pore_pressure || [], color: r.color },
      { label: `${r.label}, at the front`, x: r.series.T, y: r.series.basal_excess_pore_pressure_front || [], color: PALETTE[(PALETTE.indexOf(r.color) + 1) % PALETTE.length] }]);
    drawLines(p.pore, { xLabel: 'T = t/√(h0/g)', yLabel: "basal excess pore pressure p' [Pa]", lines });
  }
  if (p.profiles) {
    const withProfiles = runs.filter((r) => r.profiles && r.profiles.profiles && r.profiles.profiles.length);
    if (withProfiles.length === 0) {
      showEmpty(p.profiles, runs.some((r) => r.profilesMissing) ? 'profiles not available from this daemon (yet)' : 'no data yet');
    } else if (profileTimes) {
      const r = withProfiles[0];
      const all = r.profiles.profiles;
      const pick = [...new Set([0, Math.floor(all.length / 3), Math.floor((2 * all.length) / 3), all.length - 1])];
      drawLines(p.profiles, { xLabel: 'x [m]', yLabel: 'h [m]', lines: pick.map((k, i) => ({
        label: `T = ${all[k].T.toFixed(2)}`, x: r.profiles.x, y: all[k].h, color: PALETTE[i] })) });
    } else {
      drawLines(p.profiles, { xLabel: 'x [m]', yLabel: 'h [m] (final)', lines: withProfiles.map((r) => {
        const last = r.profiles.profiles[r.profiles.profiles.length - 1];
        return { label: r.label, x: r.profiles.x, y: last.h, color: r.color };
      }) });
    }
  }
}

async function loadRuns(jobs, label) {
  return Promise.all(jobs.map(async (job, i) => {
    const series = await seriesOf(job);
    const profiles = await profilesOf(job);
    return { job, label: label(job), color: PALETTE[i % PALETTE.length], series, profiles,
      profilesMissing: TERMINAL.has(job.status) && !profiles };
  }));
}

// ---------------------------------------------------------------- Sweep
async function renderSweep(id) {
  main.innerHTML = `<h1>Sweep ${esc(id)}</h1><p id="sweep-state" class="muted">Loading…</p>
    <div class="card table-wrap"><table id="sweep-table"><thead><tr><th>a</th><th>seed</th><th>job</th><th>status</th>
    <th>progress</th><th>(x_f−l0)/l0</th><th class="hide-narrow">threshold front</th><th>H∞/L0</th><th>T_stop</th>
    <th class="hide-narrow">T at rest</th></tr></thead>
    <tbody></tbody></table></div>
    <div class="card table-wrap"><h2>Fits y = λ a^α (95 % intervals from the runs' scatter)</h2>
    <table id="fit-table"><thead><tr><th>quantity</th><th>a</th><th>runs</th><th>λ</th><th>α</th>
    <th class="hide-narrow">λ at published α</th><th class="hide-narrow">published</th></tr></thead><tbody></tbody></table>
    <p id="fit-note" class="muted"></p></div>`;
  const tbody = main.querySelector('#sweep-table tbody');
  const state = main.querySelector('#sweep-state');
  frontSelect(main, () => drawAll().catch((e) => console.warn(e)));
  const p = makePlots(main, [['runout_l0', 'Runout (x_f − l0)/l0 against T'], ['runout_h0', 'Runout (x_f − l0)/h0 against T'],
    ['final', 'Final runout (L∞ − L0)/L0 against a: runs, seed means ± 95 %, fit and the quasi-2D laws'],
    ['height', 'Final height H∞/L0 against a, with the fit'], ['stop', 'Stop time T_stop against a, with the fit'],
    ['profiles', 'Final surface profiles'], ['phi', 'Mean volume fraction φ_mean/φ0 against T']]);
  const fitBody = main.querySelector('#fit-table tbody');
  let sweep = null;
  const jobs = new Map();

  function renderTable() {
    tbody.innerHTML = '';
    for (const r of sweep.table) {
      const job = jobs.get(r.job) || { status: r.status };
      const s = job.summary || {};
      const tr = document.createElement('tr');
      tr.dataset.job = r.job;
      tr.innerHTML = `<td class="num">${fmt(r.aspect_ratio, 3)}</td><td class="num">${esc(r.seed)}</td>
        <td><a href="#/job/${esc(r.job)}">${esc(r.job)}</a></td><td>${statusCell(job.status)}</td><td>${progressCell(job)}</td>
        <td class="num">${fmt(s.final_runout_deposit_over_l0 ?? r.final_runout_deposit_over_l0)}</td>
        <td class="num hide-narrow">${fmt(s.final_runout_over_l0 ?? r.final_runout_over_l0)}</td>
        <td class="num">${fmt(r.height_over_l0)}</td>
        <td class="num">${fmt(s.T_stop ?? r.T_stop, 2)}</td>
        <td class="num hide-narrow">${fmt(s.T_at_rest ?? r.T_at_rest, 2)}</td>`;
      tbody.append(tr);
    }
    const finished = [...jobs.values()].filter((j) => TERMINAL.has(j.status)).length;
    state.textContent = `${finished} of ${sweep.total} runs finished · ${sweep.request.preset}, ${sweep.request.resolution}, keep ${sweep.request.keep}`;
    state.dataset.finished = String(finished);
    state.dataset.total = String(sweep.total);
  }

  async function drawAll() {
    const ordered = sweep.table.map((r) => jobs.get(r.job)).filter(Boolean);
    const seeds = new Map(sweep.table.map((r) => [r.job, r.seed]));
    const multi = sweep.request.seeds > 1;
    const runs = await loadRuns(ordered, (j) => `a = ${fmt(j.aspect_ratio, 2)}${multi ? ` seed ${seeds.get(j.id)}` : ''}`);
    if (!main.contains(tbody)) return;
    drawRunPlots(p, runs);
    const as = sweep.table.map((r) => r.aspect_ratio);
    const lo = Math.max(0.05, Math.min(...as) * 0.8);
    const hi = Math.max(...as) * 1.2;
    const q = (sweep.analysis && sweep.analysis.quantities) || {};
    const rows = sweep.table.filter((r) => r.status === 'succeeded');
    // Each quantity: the runs as points, the seed means with their 95 % interval (several seeds), the fit.
    const quantityPlot = (plot, key, rowKey, yLabel, extra = []) => {
      const runsOf = rows.filter((r) => typeof r[rowKey] === 'number');
      const points = (q[key] && q[key].points) || [];
      const bars = points.filter((m) => m.runs > 1).map((m) => ({ x: m.aspect_ratio, lo: m.mean - m.ci95, hi: m.mean + m.ci95, color: '#1f5fbf' }));
      drawLines(plot, { xLabel: 'a = h0/l0', yLabel, errorBars: bars, lines: [
        { label: 'grainflow runs', x: runsOf.map((r) => r.aspect_ratio), y: runsOf.map((r) => r[rowKey]), color: '#d1495b', points: true },
        ...(bars.length ? [{ label: 'seed mean', x: points.map((m) => m.aspect_ratio), y: points.map((m) => m.mean), color: '#1f5fbf', points: true, reference: true }] : []),
        ...fitLines(q[key] && q[key].fit), ...extra] });
      plot.card.dataset.fit = String(((q[key] && q[key].fit && q[key].fit.segments) || []).length);
      if (runsOf.length === 0) plot.card.dataset.points = '0';
    };
    quantityPlot(p.final, 'runout_over_l0', 'final_runout_deposit_over_l0', '(L∞ − L0)/L0', lawLines(lo, hi));
    quantityPlot(p.height, 'height_over_l0', 'height_over_l0', 'H∞/L0');
    quantityPlot(p.stop, 'T_stop', 'T_stop', 'T_stop');
    renderFits(q);
  }

  // The fit table: one row per quantity and segment, beside the published laws of that quantity.
  function renderFits(q) {
    const refs = (sweep.analysis && sweep.analysis.references) || [];
    const labels = { runout_over_l0: '(L∞ − L0)/L0', height_over_l0: 'H∞/L0', T_stop: 'T_stop' };
    fitBody.innerHTML = '';
    for (const key of Object.keys(labels)) {
      const fit = q[key] && q[key].fit;
      const published = refs.filter((r) => r.quantity === key).map((r) => `${r.name}: ${r.laws.map((l) =>
        `${l.a_max !== undefined ? `a ≤ ${l.a_max} ` : ''}${l.a_min !== undefined ? `a ≥ ${l.a_min} ` : ''}${typeof l.lambda === 'number' ? num(l.lambda) : '∝'} a^${num(l.alpha)}${l.alpha_uncertainty ? ` ± ${l.alpha_uncertainty}` : ''}`).join('; ')}`).join(' · ');
      const segments = (fit && fit.segments) || [];
      if (segments.length === 0) {
        const tr = document.createElement('tr');
        tr.dataset.quantity = key;
        tr.innerHTML = `<td>${labels[key]}</td><td colspan="5" class="muted">no fit yet (needs finished runs at two ratios)</td><td class="hide-narrow">${esc(published)}</td>`;
        fitBody.append(tr);
        continue;
      }
      segments.forEach((seg, i) => {
        const tr = document.createElement('tr');
        tr.dataset.quantity = key;
        tr.dataset.segment = String(i);
        const fixed = seg.fixed_alpha ? `${num(seg.fixed_alpha.lambda)}${ci(seg.fixed_alpha.lambda_ci95)} at α = ${num(seg.fixed_alpha.alpha)}` : '–';
        tr.innerHTML = `<td>${labels[key]}${i === 0 && fit.break_rule !== 'none' ? ` <span class="muted">break a = ${num(fit.break)} (${fit.break_rule === 'data' ? 'chosen by the data' : 'given'})</span>` : ''}</td>
          <td class="num">${num(seg.a_min)}–${num(seg.a_max)}</td><td class="num">${seg.runs}</td>
          <td class="num">${num(seg.lambda, 3)}${ci(seg.lambda_ci95, 3)}</td><td class="num">${num(seg.alpha, 3)}${ci(seg.alpha_ci95, 3)}</td>
          <td class="num hide-narrow">${fixed}</td><td class="hide-narrow">${i === 0 ? esc(published) : ''}</td>`;
        fitBody.append(tr);
      });
    }
    const an = sweep.analysis || {};
    main.querySelector('#fit-note').textContent = `${an.runs_with_T_stop ?? 0} of ${an.runs ?? 0} finished runs have a T_stop. ` +
      'Runout from the connected-deposit front; seeds per ratio give the error bars (mean ± 95 %).';
  }

  async function load() {
    sweep = await api(`/api/v1/sweeps/${encodeURIComponent(id)}`);
    for (const j of sweep.jobs) jobs.set(j.id, j);
    live.watch(sweep.jobs.map((j) => j.id));
    renderTable();
    await drawAll();
  }
  let redraw = null;
  cleanup.push(live.subscribe((job) => {
    if (job.sweep_id !== id || !sweep || !main.contains(tbody)) return;
    const before = jobs.get(job.id);
    jobs.set(job.id, job);
    renderTable();
    if (TERMINAL.has(job.status) && !(before && TERMINAL.has(before.status))) {
      clearTimeout(redraw);
      redraw = setTimeout(() => load().catch((e) => console.warn(e)), 300);
    }
  }));
  await load();
}

// ---------------------------------------------------------------- Job
// A run on MPI ranks: the rank grid, and for grains on ranks the migrations and the work imbalance (max /
// mean), live from the progress while it runs, the worst one and its T from the summary once it has ended.
// The dam break's fluid boxes (equal cell counts) have no migrations and no imbalance to show.
function ranksRow(job) {
  const s = job.summary || {};
  const p = (job.status === 'running' && job.progress && job.progress.ranks) || null;
  const grid = (q) => Array.isArray(q.rank_grid) ? ` (${esc(q.rank_grid[0])} × ${esc(q.rank_grid[1])})` : '';
  if (p && typeof p.imbalance === 'number') {
    return `<dt>ranks</dt><dd id="job-ranks">${esc(p.ranks)}${grid(p)}, ${esc(p.migrations)} migrations, imbalance ${fmt(p.imbalance, 3)}
      <span class="muted">(worst so far ${fmt(p.worst_imbalance, 3)})</span></dd>`;
  }
  if (p) return `<dt>ranks</dt><dd id="job-ranks">${esc(p.ranks)}${grid(p)}</dd>`;
  if (typeof s.ranks === 'number' && s.ranks > 1) {
    if (!(s.migrations > 0)) return `<dt>ranks</dt><dd id="job-ranks">${esc(s.ranks)}${grid(s)}</dd>`;
    return `<dt>ranks</dt><dd id="job-ranks">${esc(s.ranks)}${grid(s)}, ${esc(s.migrations)} migrations, worst imbalance
      ${fmt(s.worst_imbalance, 3)} <span class="muted">at T = ${fmt(s.worst_imbalance_T, 2)}</span></dd>`;
  }
  return '';
}

async function renderJob(id) {
  let job = await api(`/api/v1/jobs/${encodeURIComponent(id)}`);
  main.innerHTML = `<h1>Job ${esc(id)}</h1><div class="card" id="job-info"></div>`;
  const info = main.querySelector('#job-info');
  function renderInfo() {
    const s = job.summary || {};
    const sc = job.spec ? job.spec.column : null;
    info.innerHTML = `<dl class="kv">
      <dt>status</dt><dd id="job-status">${statusCell(job.status)} ${progressCell(job)}</dd>
      <dt>preset</dt><dd>${esc(job.preset)} (${esc(job.resolution)})${job.submerged ? ', submerged' : ''}</dd>
      <dt>a = h0/l0</dt><dd>${fmt(job.aspect_ratio, 3)}${sc ? ` (l0 = ${fmt(sc.l0, 4)} m, h0 = ${fmt(sc.h0, 4)} m)` : ''}</dd>
      ${job.sweep_id ? `<dt>sweep</dt><dd><a href="#/sweep/${esc(job.sweep_id)}">${esc(job.sweep_id)}</a></dd>` : ''}
      <dt>created</dt><dd>${when(job.created_at)}</dd><dt>finished</dt><dd>${when(job.finished_at)}</dd>
      ${s.grains ? `<dt>grains</dt><dd>${esc(s.grains)}</dd>` : ''}
      ${typeof s.phi0_achieved === 'number' && s.phi0_achieved > 0 ? `<dt>packing φ0</dt><dd id="job-phi0">${fmt(s.phi0_achieved, 4)}
        <span class="muted">(target ${fmt(sc ? sc.phi0 : NaN, 3)}; spread ${fmt(s.phi0_spread, 4)} over 4 d boxes)</span></dd>` : ''}
      ${typeof s.final_runout_over_l0 === 'number' ? `<dt>final runout</dt><dd>(x_f−l0)/l0 = ${fmt(s.final_runout_deposit_over_l0)}
        (connected deposit; threshold front ${fmt(s.final_runout_over_l0)}, 99 % of the volume ${fmt(s.final_runout_x99_over_l0)}),
        (x_f−l0)/h0 = ${fmt(s.final_runout_deposit_over_h0)}</dd>` : ''}
      ${s.rest_criterion ? `<dt>T_stop</dt><dd id="job-t-stop">${s.T_stop === null || s.T_stop === undefined ? 'not at rest' : fmt(s.T_stop, 2)}
        <span class="muted">(${esc(s.rest_criterion)})</span></dd>` : ''}
      ${ranksRow(job)}
      ${typeof s.wall_time_s === 'number' ? `<dt>wall time</dt><dd>${fmt(s.wall_time_s, 1)} s</dd>` : ''}
      ${job.error ? `<dt>error</dt><dd class="error">${esc(job.error)}</dd>` : ''}
      </dl>
      ${TERMINAL.has(job.status) && job.status !== 'failed' ? `<p><a id="download" href="/api/v1/jobs/${esc(id)}/result.h5" download="${esc(id)}.h5">Download the HDF5 result</a></p>` : ''}`;
    const link = info.querySelector('#download');
    if (link && token()) {
      link.addEventListener('click', async (e) => {
        e.preventDefault();
        const r = await fetch(link.href, { headers: { Authorization: `Bearer ${token()}` } });
        const url = URL.createObjectURL(await r.blob());
        const a = document.createElement('a');
        a.href = url;
        a.download = `${id}.h5`;
        a.click();
        URL.revokeObjectURL(url);
      });
    }
  }
  renderInfo();
  frontSelect(main, () => drawAll().catch((e) => console.warn(e)));
  const p = makePlots(main, [['runout_l0', 'Runout (x_f − l0)/l0 against T'], ['runout_h0', 'Runout (x_f − l0)/h0 against T'],
    ['profiles', 'Surface profiles'], ['phi', 'Mean volume fraction φ_mean/φ0 against T'],
    ['mobilised', 'Mobilised fraction (grains faster than 0.01 √(g d)) against T'],
    ...(job.submerged ? [['pore', "Basal excess pore pressure p' against T"]] : [])]);
  const viewerBox = document.createElement('div');
  main.append(viewerBox);
  async function drawAll() {
    const runs = await loadRuns([job], (j) => `a = ${fmt(j.aspect_ratio, 2)}`);
    if (!main.contains(info)) return;
    drawRunPlots(p, runs, { profileTimes: true });
    viewerBox.innerHTML = '';
    if (TERMINAL.has(job.status)) await mountViewer(viewerBox, id);
  }
  live.watch([id]);
  cleanup.push(live.subscribe(async (update) => {
    if (update.id !== id || !main.contains(info)) return;
    const wasDone = TERMINAL.has(job.status);
    job = { ...job, ...update };
    renderInfo();
    if (TERMINAL.has(job.status) && !wasDone) {
      job = await api(`/api/v1/jobs/${encodeURIComponent(id)}`);
      renderInfo();
      await drawAll();
    }
  }));
  await drawAll();
}

// ---------------------------------------------------------------- router
async function route() {
  for (const f of cleanup) f();
  cleanup = [];
  plots = [];
  const hash = location.hash.replace(/^#/, '') || '/jobs';
  const [path, queryString] = hash.split('?');
  const parts = path.split('/').filter(Boolean);
  for (const a of document.querySelectorAll('[data-nav]')) a.removeAttribute('aria-current');
  const current = document.querySelector(`[data-nav="${parts[0]}"]`);
  if (current) current.setAttribute('aria-current', 'page');
  try {
    if (parts[0] === 'new') await renderNewSweep(main);
    else if (parts[0] === 'sweep' && parts[1]) await renderSweep(decodeURIComponent(parts[1]));
    else if (parts[0] === 'job' && parts[1]) await renderJob(decodeURIComponent(parts[1]));
    else await renderJobs(new URLSearchParams(queryString || ''));
    main.dataset.ready = hash;
  } catch (e) {
    main.innerHTML = `<h1>Error</h1><p class="error" role="alert">${esc(e.message)}</p>`;
    main.dataset.ready = hash;
  }
}

window.addEventListener('hashchange', route);
window.addEventListener('resize', () => resizeAll(plots));
live.subscribe(() => {});  // opens the one feed (event stream or polling) for the whole session
route();
