// New sweep: a form generated from the job schema (GET /api/v1/schema): every parameter with its name,
// unit, preset value, range or choices and doc, grouped as in the schema. The server's dry run
// (POST /api/v1/sweeps?dry_run=1) gives the estimate before submitting and the field errors, shown next to
// the field they name.
import { api, ApiError, idempotencyKey, live } from './api.js';

const GROUPS = ['column', 'grains', 'fluid', 'gate', 'tank', 'numerics', 'output'];
let fastestRate = 0;  // particle-steps/s seen on this daemon (live feed), for the expected time
live.subscribe((job) => {
  const r = job.progress && job.progress.particle_steps_per_s;
  if (r > fastestRate) fastestRate = r;
});

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v === true ? '' : v);
  }
  e.append(...children);
  return e;
}

function rangeText(p) {
  const unit = p['x-unit'] && p['x-unit'] !== '1' ? ` ${p['x-unit']}` : '';
  if (p.enum) return `one of ${p.enum.join(', ')}`;
  const lo = p.exclusiveMinimum !== undefined ? `(${p.exclusiveMinimum}` : p.minimum !== undefined ? `[${p.minimum}` : '(-inf';
  const hi = p.exclusiveMaximum !== undefined ? `${p.exclusiveMaximum})` : p.maximum !== undefined ? `${p.maximum}]` : 'inf)';
  if (p.type === 'boolean') return 'true or false';
  if (p.type === 'string') return 'text';
  return `range ${lo}, ${hi}${unit}`;
}

function types(p) {
  return Array.isArray(p.type) ? p.type : [p.type];
}

function fieldId(name) {
  return `f-${name.replace(/[^A-Za-z0-9_-]/g, '-')}`;
}

// One parameter: label (name and unit), an input left empty for the preset's value, doc and range.
function parameterField(name, p) {
  const id = fieldId(name);
  const unit = p['x-unit'] && p['x-unit'] !== '1' ? ` [${p['x-unit']}]` : '';
  const field = el('div', { class: 'field', 'data-field': name });
  field.append(el('label', { for: id, text: `${name.split('.')[1]}${unit}` }));
  let input;
  const t = types(p);
  if (p.enum || t.includes('boolean')) {
    input = el('select', { id, name });
    input.append(el('option', { value: '', text: '(preset)' }));
    for (const v of p.enum || [true, false]) input.append(el('option', { value: String(v), text: String(v) }));
  } else {
    input = el('input', {
      id, name, type: 'text', inputmode: t.includes('integer') || t.includes('number') ? 'decimal' : undefined,
      autocomplete: 'off', spellcheck: 'false',
    });
  }
  input.dataset.kind = p.enum ? 'enum' : t.includes('boolean') ? 'boolean' : t.includes('integer') ? 'integer'
    : t.includes('number') ? 'number' : 'string';
  input.dataset.nullable = t.includes('null') ? '1' : '';
  input.setAttribute('aria-describedby', `${id}-doc ${id}-err`);
  field.append(input);
  field.append(el('p', { class: 'doc', id: `${id}-doc`, text: `${p.description}. ${rangeText(p)}` }));
  field.append(el('p', { class: 'field-error', id: `${id}-err`, role: 'alert' }));
  return field;
}

// The value a field adds to `set`, undefined when left to the preset; throws a message when unreadable.
function fieldValue(input) {
  const text = input.value.trim();
  if (text === '') return undefined;
  switch (input.dataset.kind) {
    case 'boolean': return text === 'true';
    case 'enum': case 'string': return text;
    default: {
      if (input.dataset.nullable && text === 'null') return null;
      const v = Number(text);
      if (!Number.isFinite(v)) throw new Error(`"${text}" is not a number`);
      if (input.dataset.kind === 'integer' && !Number.isInteger(v)) throw new Error(`"${text}" is not an integer`);
      return v;
    }
  }
}

function formatBytes(b) {
  return b >= 1 << 30 ? `${(b / (1 << 30)).toFixed(2)} GiB` : `${(b / (1 << 20)).toFixed(1)} MiB`;
}

function formatSeconds(s) {
  if (s < 90) return `${Math.round(s)} s`;
  if (s < 5400) return `${(s / 60).toFixed(1)} min`;
  return `${(s / 3600).toFixed(1)} h`;
}

export async function renderNewSweep(main) {
  main.innerHTML = '<h1>New sweep</h1><p class="muted">Loading the job schema…</p>';
  const [schema, presets] = await Promise.all([api('/api/v1/schema'), api('/api/v1/presets')]);
  const collapse = presets.presets.filter((p) => p.spec.scenario.kind === 'collapse');
  const resolutions = schema.properties.scenario.properties.resolution;

  const form = el('form', { id: 'sweep-form', novalidate: true });
  const general = el('div', { class: 'card' });
  const grid = el('div', { class: 'form-grid' });

  const presetField = el('div', { class: 'field', 'data-field': 'preset' });
  const presetSelect = el('select', { id: 'f-preset', name: 'preset', 'aria-describedby': 'f-preset-doc f-preset-err' });
  for (const p of collapse) presetSelect.append(el('option', { value: p.name, text: p.name }));
  const presetDoc = el('p', { class: 'doc', id: 'f-preset-doc' });
  presetField.append(el('label', { for: 'f-preset', text: 'preset' }), presetSelect, presetDoc,
    el('p', { class: 'field-error', id: 'f-preset-err', role: 'alert' }));

  const resField = el('div', { class: 'field', 'data-field': 'resolution' });
  const resSelect = el('select', { id: 'f-resolution', name: 'resolution', 'aria-describedby': 'f-resolution-doc f-resolution-err' });
  for (const r of resolutions.enum) resSelect.append(el('option', { value: r, text: r }));
  resField.append(el('label', { for: 'f-resolution', text: 'resolution' }), resSelect,
    el('p', { class: 'doc', id: 'f-resolution-doc', text: resolutions.description }),
    el('p', { class: 'field-error', id: 'f-resolution-err', role: 'alert' }));

  const ratioField = el('div', { class: 'field', 'data-field': 'aspect_ratios' });
  const modeRow = el('div', { class: 'radio-row', role: 'radiogroup', 'aria-label': 'aspect ratios as' });
  const modeList = el('input', { type: 'radio', name: 'ratio-mode', id: 'f-mode-list', value: 'list', checked: true });
  const modeRange = el('input', { type: 'radio', name: 'ratio-mode', id: 'f-mode-range', value: 'range' });
  modeRow.append(el('label', {}, modeList, ' list'), el('label', {}, modeRange, ' range'));
  const ratioList = el('input', { id: 'f-aspect_ratios', name: 'aspect_ratios', type: 'text', value: '0.5, 1, 2',
    autocomplete: 'off', 'aria-describedby': 'f-aspect_ratios-doc f-aspect_ratios-err' });
  const rangeBox = el('div', { class: 'radio-row', hidden: true });
  const rFrom = el('input', { id: 'f-from', type: 'text', value: '0.5', size: '5', inputmode: 'decimal' });
  const rTo = el('input', { id: 'f-to', type: 'text', value: '3', size: '5', inputmode: 'decimal' });
  const rCount = el('input', { id: 'f-count', type: 'text', value: '6', size: '4', inputmode: 'numeric' });
  rangeBox.append(el('label', { for: 'f-from', text: 'from ' }), rFrom, el('label', { for: 'f-to', text: 'to ' }), rTo,
    el('label', { for: 'f-count', text: 'count ' }), rCount);
  ratioField.append(el('label', { for: 'f-aspect_ratios', text: 'aspect ratios a = h0/l0' }), modeRow, ratioList,
    rangeBox, el('p', { class: 'doc', id: 'f-aspect_ratios-doc', text: 'A list "0.5, 1, 2" or a range; each in (0, 50], at most 200 jobs' }),
    el('p', { class: 'field-error', id: 'f-aspect_ratios-err', role: 'alert' }));

  const keepField = el('div', { class: 'field', 'data-field': 'keep' });
  const keepSelect = el('select', { id: 'f-keep', name: 'keep', 'aria-describedby': 'f-keep-doc f-keep-err' });
  keepSelect.append(el('option', { value: 'volume', text: 'volume (l0 h0 fixed)' }), el('option', { value: 'l0', text: 'l0 (h0 = a l0)' }));
  keepField.append(el('label', { for: 'f-keep', text: 'keep' }), keepSelect,
    el('p', { class: 'doc', id: 'f-keep-doc', text: 'What stays fixed while a varies' }),
    el('p', { class: 'field-error', id: 'f-keep-err', role: 'alert' }));

  const seedsField = el('div', { class: 'field', 'data-field': 'seeds' });
  const seedsInput = el('input', { id: 'f-seeds', name: 'seeds', type: 'text', value: '1', inputmode: 'numeric',
    'aria-describedby': 'f-seeds-doc f-seeds-err' });
  seedsField.append(el('label', { for: 'f-seeds', text: 'seeds per ratio' }), seedsInput,
    el('p', { class: 'doc', id: 'f-seeds-doc', text: 'Packings per ratio (different random seeds); range [1, 20]' }),
    el('p', { class: 'field-error', id: 'f-seeds-err', role: 'alert' }));

  grid.append(presetField, resField, ratioField, keepField, seedsField);
  general.append(grid);
  form.append(general);

  const paramInputs = [];
  for (const g of GROUPS) {
    const group = schema.properties[g];
    if (!group) continue;
    const details = el('details', { class: 'card', 'data-group': g });
    details.append(el('summary', { text: `${g} — ${group.description}` }));
    const gg = el('div', { class: 'form-grid' });
    for (const [key, p] of Object.entries(group.properties)) {
      const f = parameterField(`${g}.${key}`, p);
      paramInputs.push(f.querySelector('input, select'));
      gg.append(f);
    }
    details.append(gg);
    form.append(details);
  }

  const estimate = el('section', { class: 'card', id: 'estimate', 'aria-live': 'polite' });
  estimate.append(el('h2', { text: 'Estimate (dry run)' }), el('p', { class: 'muted', text: '…' }));
  const generalError = el('p', { class: 'error', id: 'form-error', role: 'alert' });
  const submit = el('button', { type: 'submit', id: 'submit-sweep', text: 'Submit sweep' });
  form.append(estimate, el('div', { class: 'actions' }, submit, generalError));
  main.innerHTML = '';
  main.append(el('h1', { text: 'New sweep' }), form);

  function clearErrors() {
    for (const f of form.querySelectorAll('.field.invalid')) f.classList.remove('invalid');
    for (const e of form.querySelectorAll('.field-error')) e.textContent = '';
    generalError.textContent = '';
  }

  function showError(field, message) {
    const f = form.querySelector(`.field[data-field="${CSS.escape(field)}"]`);
    if (!f) {
      generalError.textContent += (generalError.textContent ? ' · ' : '') + message;
      return null;
    }
    f.classList.add('invalid');
    const details = f.closest('details');
    if (details) details.open = true;
    const e = f.querySelector('.field-error');
    e.textContent += (e.textContent ? ' · ' : '') + message;
    return f;
  }

  // The request body; local errors (unreadable numbers) are shown and stop the request.
  function body() {
    const set = {};
    let ok = true;
    for (const input of paramInputs) {
      try {
        const v = fieldValue(input);
        if (v !== undefined) set[input.name] = v;
      } catch (e) {
        showError(input.name, `${input.name}: ${e.message}`);
        ok = false;
      }
    }
    let ratios;
    if (modeList.checked) {
      ratios = ratioList.value.split(/[\s,;]+/).filter((s) => s !== '').map(Number);
      if (ratios.some((v) => !Number.isFinite(v))) {
        showError('aspect_ratios', 'aspect_ratios: give numbers separated by commas, e.g. 0.5, 1, 2');
        ok = false;
      }
    } else {
      ratios = { from: Number(rFrom.value), to: Number(rTo.value), count: Number(rCount.value) };
    }
    const seeds = Number(seedsInput.value);
    if (!Number.isInteger(seeds)) {
      showError('seeds', `seeds: "${seedsInput.value}" is not an integer`);
      ok = false;
    }
    if (!ok) return null;
    return { preset: presetSelect.value, resolution: resSelect.value, aspect_ratios: ratios,
      keep: keepSelect.value, seeds, set };
  }

  function showServerErrors(e) {
    const errors = (e instanceof ApiError && Array.isArray(e.body.errors)) ? e.body.errors : [];
    if (errors.length === 0) {
      generalError.textContent = e.message;
      return null;
    }
    let first = null;
    for (const x of errors) {
      const f = showError(x.field, x.message);
      first = first || f;
    }
    return first;
  }

  function renderEstimate(plan) {
    estimate.innerHTML = '';
    estimate.append(el('h2', { text: `Estimate (dry run): ${plan.jobs.length} job${plan.jobs.length === 1 ? '' : 's'}` }));
    const table = el('table', { id: 'estimate-table' });
    table.innerHTML = '<thead><tr><th>a</th><th>seed</th><th>l0 [m]</th><th>h0 [m]</th><th>grains</th>' +
      '<th class="hide-narrow">DEM steps</th><th class="hide-narrow">cells</th><th>memory</th><th>expected time</th></tr></thead>';
    const tb = el('tbody');
    // The fastest rate seen on this daemon when there is one; else the server's projection from the project's
    // measured rates on the cores the spec names (estimate.projected_wall_s).
    const rate = fastestRate;
    let total = 0;
    let projected = 0;
    let onRanks = null;  // a job on MPI ranks: its estimate, for the note under the table
    for (const j of plan.jobs) {
      const e = j.estimate;
      const useProjection = !(rate > 0) && typeof e.projected_wall_s === 'number';
      if (useProjection) projected += 1;
      const seconds = useProjection ? e.projected_wall_s : (e.grains * e.dem_steps) / (rate > 0 ? rate : 1.5e6);
      total += seconds;
      // On ranks: rank 0's memory, the most of any rank (estimate.memory_per_rank_bytes).
      const ranks = typeof e.ranks === 'number' && e.ranks > 1 ? e.ranks : 1;
      if (ranks > 1) onRanks = e;
      const memory = ranks > 1 ? `${formatBytes(e.memory_per_rank_bytes)} per rank × ${ranks}` : formatBytes(e.memory_bytes);
      const tr = el('tr');
      for (const [v, cls] of [[j.aspect_ratio.toFixed(3), 'num'], [j.seed, 'num'], [j.l0.toFixed(4), 'num'],
        [j.h0.toFixed(4), 'num'], [e.grains, 'num'], [e.dem_steps, 'num hide-narrow'], [e.cell_count, 'num hide-narrow'],
        [memory, 'num'], [formatSeconds(seconds), 'num']])
        tr.append(el('td', { class: cls, text: String(v) }));
      if (!e.runnable) tr.append(el('td', { class: 'error', text: e.unsupported.join('; ') }));
      tb.append(tr);
    }
    table.append(tb);
    estimate.append(el('div', { class: 'table-wrap' }, table));
    estimate.append(el('p', { class: 'muted', text: rate > 0
      ? `Total ≈ ${formatSeconds(total)} of compute at ${(rate / 1e6).toFixed(2)} M particle-steps/s (the fastest job seen on this daemon).`
      : `Total ≈ ${formatSeconds(total)} of compute, projected from the measured rates of docs/scaling.md on ` +
        `numerics.ranks × numerics.threads cores${projected < plan.jobs.length ? ' (1.5 M particle-steps/s assumed where no projection is given)' : ''}.` }));
    if (onRanks) {
      const imbalance = typeof onRanks.projected_imbalance === 'number' ? onRanks.projected_imbalance : 1;
      estimate.append(el('p', { id: 'estimate-ranks', class: 'muted', text:
        `On ${onRanks.ranks} MPI ranks: the memory is rank 0's, the most of any rank (it also gathers every grain for the outputs); ` +
        `the projection takes the ranks' ghosts, migrations and a work imbalance of ${imbalance.toFixed(3)} (max / mean over their boxes).` }));
    }
    for (const w of plan.warnings || []) estimate.append(el('p', { class: 'warning', text: w.message }));
  }

  async function presetValues() {
    // The preset's value at the chosen resolution, shown as each field's placeholder.
    try {
      const r = await api('/api/v1/jobs?dry_run=1', { method: 'POST',
        body: { preset: presetSelect.value, resolution: resSelect.value } });
      for (const input of paramInputs) {
        const [g, k] = input.name.split('.');
        const v = r.spec[g] ? r.spec[g][k] : undefined;
        if (input.tagName === 'SELECT') input.options[0].textContent = `(preset: ${v})`;
        else input.placeholder = `preset: ${v}`;
      }
      const p = collapse.find((x) => x.name === presetSelect.value);
      presetDoc.textContent = p ? p.description : '';
    } catch (e) {
      generalError.textContent = e.message;
    }
  }

  let timer = null;
  let sequence = 0;
  async function dryRun() {
    clearErrors();
    const b = body();
    if (!b) return;
    const mine = ++sequence;
    try {
      const plan = await api('/api/v1/sweeps?dry_run=1', { method: 'POST', body: b });
      if (mine === sequence) renderEstimate(plan);
    } catch (e) {
      if (mine !== sequence) return;
      estimate.innerHTML = '<h2>Estimate (dry run)</h2><p class="muted">Fix the fields marked in red.</p>';
      showServerErrors(e);
    }
  }
  function schedule() {
    clearTimeout(timer);
    timer = setTimeout(dryRun, 350);
  }
  form.addEventListener('input', schedule);
  form.addEventListener('change', (e) => {
    if (e.target === modeList || e.target === modeRange) {
      ratioList.hidden = !modeList.checked;
      rangeBox.hidden = modeList.checked;
    }
    if (e.target === presetSelect || e.target === resSelect) presetValues();
    schedule();
  });
  let pendingKey = null; // { body, key } of a sweep submitted without a confirmed answer
  form.addEventListener('submit', async (e) => {
    e.preventDefault();
    clearTimeout(timer);
    clearErrors();
    const b = body();
    if (!b) {
      const f = form.querySelector('.field.invalid input, .field.invalid select');
      if (f) f.focus();
      return;
    }
    submit.disabled = true;
    // One key per sweep: submitting the same sweep again after a failed attempt (a lost response)
    // sends the same key, so the daemon returns the sweep it may have created instead of a second one.
    const text = JSON.stringify(b);
    if (!pendingKey || pendingKey.body !== text) pendingKey = { body: text, key: idempotencyKey() };
    try {
      const created = await api('/api/v1/sweeps', {
        method: 'POST',
        body: b,
        headers: { 'Idempotency-Key': pendingKey.key },
      });
      pendingKey = null;
      location.hash = `#/sweep/${created.id}`;
    } catch (err) {
      const f = showServerErrors(err);
      const input = f && f.querySelector('input, select');
      if (input) input.focus();
    } finally {
      submit.disabled = false;
    }
  });
  await presetValues();
  await dryRun();
  presetSelect.focus();
}
