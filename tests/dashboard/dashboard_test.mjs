// Browser test of the dashboard: a real grainflowd on a free port with a temporary data dir,
// Debian's chromium driven headless by playwright-core. Submits a tiny three-ratio D1 sweep through the
// form, watches it finish, checks that every plot has data, that the snapshot viewer draws grains (when the
// daemon serves snapshots) and that the page logs no console errors. Screenshots go to --artifacts.
//
// node dashboard_test.mjs --grainflowd <exe> --dashboard-dir <dir> --npm-dir <dir with node_modules>
//                         --packing-cache <dir> --artifacts <dir> [--chromium /usr/bin/chromium]
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';

function arg(name, fallback) {
  const i = process.argv.indexOf(`--${name}`);
  if (i >= 0 && i + 1 < process.argv.length) return process.argv[i + 1];
  if (fallback !== undefined) return fallback;
  console.error(`dashboard_test: --${name} is required`);
  process.exit(2);
}
const grainflowd = arg('grainflowd');
const dashboardDir = arg('dashboard-dir');
const npmDir = arg('npm-dir');
const packingCache = arg('packing-cache');
const artifacts = arg('artifacts');
const chromiumPath = arg('chromium', '/usr/bin/chromium');
const RATIOS = [0.5, 1, 2];
const END_T = '1.5';  // tiny D1 runs to T = 4; 1.5 covers the fast part of the collapse and keeps it cheap

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
}

for (const [what, p] of [['grainflowd', grainflowd], ['chromium', chromiumPath],
  ['dashboard index.html (build the dashboard target)', path.join(dashboardDir, 'index.html')]]) {
  if (!fs.existsSync(p)) {
    console.error(`dashboard_test: ${what} not found at ${p} (deploy/install-deps.sh installs chromium, nodejs, npm)`);
    process.exit(1);
  }
}
const { chromium } = createRequire(path.resolve(npmDir, 'package.json'))('playwright-core');
fs.mkdirSync(artifacts, { recursive: true });
fs.mkdirSync(packingCache, { recursive: true });
const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'grainflow-dashboard-test-'));

// ---- the daemon
const daemon = spawn(grainflowd, ['--port', '0', '--data-dir', dataDir, '--dashboard-dir', dashboardDir,
  '--packing-cache', packingCache, '--workers', '1', '--threads-per-job', '1', '--max-ranks', '2'], { stdio: ['ignore', 'pipe', 'pipe'] });
let daemonOutput = '';
const port = await new Promise((resolve, reject) => {
  const timer = setTimeout(() => reject(new Error(`grainflowd did not start:\n${daemonOutput}`)), 20000);
  const onData = (chunk) => {
    daemonOutput += chunk;
    const m = daemonOutput.match(/listening on http:\/\/[0-9.]+:(\d+)/);
    if (m) {
      clearTimeout(timer);
      resolve(Number(m[1]));
    }
  };
  daemon.stdout.on('data', onData);
  daemon.stderr.on('data', onData);
  daemon.on('exit', (code) => reject(new Error(`grainflowd exited (${code}):\n${daemonOutput}`)));
});
// Never leave the daemon behind, also when ctest's timeout stops this script.
process.on('exit', () => daemon.exitCode === null && daemon.kill('SIGKILL'));
for (const signal of ['SIGTERM', 'SIGINT']) process.on(signal, () => process.exit(1));
const base = `http://127.0.0.1:${port}`;
console.log(`grainflowd on ${base}, data dir ${dataDir}`);

let browser;
const consoleErrors = [];
let provokingFieldError = false;
try {
  // ---- static serving, as a browser sees it
  const index = await fetch(`${base}/`);
  check(index.status === 200 && (index.headers.get('content-type') || '').startsWith('text/html'), 'GET / is the dashboard');
  check(index.headers.get('cache-control') === 'no-cache', 'index.html is no-cache');
  const html = await index.text();
  const asset = html.match(/\/assets\/(app\.[0-9a-f]{10}\.js)/);
  check(asset !== null, 'index.html loads a content-hashed app module');
  if (asset) {
    const r = await fetch(`${base}/assets/${asset[1]}`);
    check(r.status === 200 && r.headers.get('content-type') === 'text/javascript; charset=utf-8', 'module served as JavaScript');
    check(r.headers.get('cache-control').includes('immutable'), 'hashed asset cached as immutable');
    const again = await fetch(`${base}/assets/${asset[1]}`, { headers: { 'If-None-Match': r.headers.get('etag') } });
    check(again.status === 304, 'If-None-Match gives 304');
  }
  check((await fetch(`${base}/assets/..%2f..%2fetc%2fpasswd`)).status === 404, 'no path traversal');
  const events = await fetch(`${base}/api/v1/events`, { method: 'HEAD' });
  console.log(`daemon has the event stream: ${events.ok} (otherwise the page polls)`);

  // ---- the browser
  browser = await chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-dev-shm-usage'],
  });
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page = await context.newPage();
  page.on('console', (msg) => {
    if (msg.type() !== 'error') return;
    // The daemon's 404 for a route it does not have yet (the page falls back) is not an error of the page.
    const url = msg.location().url || '';
    if (/Failed to load resource.*404/.test(msg.text()) && /\/api\/v1\/(events|jobs\/[^/]+\/(snapshots|profiles))/.test(url)) return;
    // The 400 of the dry run the test provokes on purpose (its field error is checked below).
    if (provokingFieldError && /status of 400/.test(msg.text()) && /\/api\/v1\/sweeps\?dry_run=1/.test(url)) return;
    consoleErrors.push(`${msg.text()} (${url})`);
  });
  page.on('pageerror', (e) => consoleErrors.push(`page error: ${e.message}`));

  await page.goto(`${base}/#/new`);
  await page.waitForSelector('#estimate-table tbody tr', { timeout: 20000 });
  await page.selectOption('#f-preset', 'D1');
  await page.selectOption('#f-resolution', 'tiny');
  await page.fill('#f-aspect_ratios', RATIOS.join(', '));
  await page.click('details[data-group="numerics"] > summary');
  await page.fill('#f-numerics-end_T', END_T);

  // A bad value: the server's error is shown next to its field, then fixed.
  await page.click('details[data-group="grains"] > summary');
  provokingFieldError = true;
  await page.fill('#f-grains-friction', '20');
  await page.waitForSelector('.field.invalid[data-field="grains.friction"]', { timeout: 10000 });
  const fieldError = await page.textContent('.field[data-field="grains.friction"] .field-error');
  check(/grains\.friction/.test(fieldError) && /10/.test(fieldError), `field error next to the field: "${fieldError}"`);
  await page.fill('#f-grains-friction', '');
  await page.waitForFunction(() => !document.querySelector('.field.invalid'), null, { timeout: 10000 });
  provokingFieldError = false;
  await page.waitForFunction((n) => document.querySelectorAll('#estimate-table tbody tr').length === n,
    RATIOS.length, { timeout: 10000 });
  const grains = await page.$$eval('#estimate-table tbody tr td:nth-child(5)', (tds) => tds.map((t) => Number(t.textContent)));
  check(grains.length === 3 && grains.every((g) => g > 0 && g <= 2000), `estimate shows grains per run: ${grains}`);
  await page.screenshot({ path: path.join(artifacts, 'new-sweep-1280.png'), fullPage: true });

  // On 2 MPI ranks the estimate shows rank 0's memory and the imbalance it projects; then back to one process.
  await page.fill('#f-numerics-ranks', '2');
  await page.waitForSelector('#estimate-ranks', { timeout: 10000 });
  const perRank = await page.textContent('#estimate-table tbody tr td:nth-child(8)');
  const ranksNote = await page.textContent('#estimate-ranks');
  check(/per rank × 2/.test(perRank) && /imbalance of 1\.\d{3}/.test(ranksNote),
    `estimate on ranks: "${perRank}", "${ranksNote}"`);
  await page.fill('#f-numerics-ranks', '');
  await page.waitForFunction(() => !document.querySelector('#estimate-ranks'), null, { timeout: 10000 });

  // Submit with the keyboard: Enter in a field submits the form.
  await page.focus('#f-aspect_ratios');
  await page.keyboard.press('Enter');
  await page.waitForURL(/#\/sweep\/s\d+-[0-9a-f]+/, { timeout: 15000 });
  const sweepId = page.url().split('/').pop();
  console.log(`sweep ${sweepId} submitted`);
  const started = Date.now();
  await page.waitForFunction(() => {
    const s = document.querySelector('#sweep-state');
    return s && s.dataset.total === '3' && s.dataset.finished === '3';
  }, null, { timeout: Number(process.env.GRAINFLOW_DASHBOARD_TEST_WAIT_S || 780) * 1000, polling: 1000 });
  console.log(`sweep finished after ${((Date.now() - started) / 1000).toFixed(1)} s`);
  const statuses = await page.$$eval('#sweep-table tbody tr .status', (s) => s.map((x) => x.textContent));
  check(statuses.length === 3 && statuses.every((s) => s === 'succeeded'), `every run succeeded: ${statuses}`);
  // The plots are redrawn once the last run is finished.
  await page.waitForFunction(() => Number(document.querySelector('[data-plot="final"]')?.dataset.points) === 3,
    null, { timeout: 20000 });
  const sweepPlots = await page.$$eval('.plot', (ps) => ps.map((p) => [p.dataset.plot, Number(p.dataset.points),
    p.textContent.includes('not available from this daemon')]));
  // The stop-time plot draws one point per run with a T_stop (runs this short may end before rest).
  const sweepJson = await (await fetch(`${base}/api/v1/sweeps/${sweepId}`)).json();
  const withStop = sweepJson.table.filter((r) => typeof r.T_stop === 'number').length;
  for (const [name, points, unavailable] of sweepPlots) {
    if (name === 'profiles' && unavailable) console.log('note: /profiles not served by this daemon yet');
    else if (name === 'stop') check(points === withStop, `sweep plot stop has one point per run with a T_stop (${points} of ${withStop})`);
    else check(points > 0, `sweep plot ${name} has data (${points} points)`);
  }
  // The fit of the final runout (three ratios: one law) is drawn and tabulated with its interval, beside the
  // published laws; the API's analysis says the same.
  const fit = sweepJson.analysis.quantities.runout_over_l0.fit;
  check(fit.segments.length === 1 && Array.isArray(fit.segments[0].alpha_ci95),
    `the analysis fits the runout with a 95 % interval: alpha ${fit.segments[0]?.alpha} ${JSON.stringify(fit.segments[0]?.alpha_ci95)}`);
  check(await page.$eval('[data-plot="final"]', (c) => Number(c.dataset.fit)) === 1, 'the final-runout plot draws the fit');
  const fitRow = await page.$eval('#fit-table tr[data-quantity="runout_over_l0"][data-segment="0"]', (tr) => tr.textContent);
  check(/\[/.test(fitRow) && /Lube/.test(fitRow), `the fit table gives the interval beside Lube et al.: "${fitRow.replace(/\s+/g, ' ').trim()}"`);
  // The front definition: the connected deposit by default, the threshold front on request.
  const front = () => page.$eval('[data-plot="runout_l0"]', (c) => c.dataset.front);
  check(await page.$eval('#front-def', (s) => s.value) === 'deposit' && await front() === 'runout_deposit_over_l0',
    'the runout plots show the connected-deposit front by default');
  await page.selectOption('#front-def', 'threshold');
  await page.waitForFunction(() => document.querySelector('[data-plot="runout_l0"]').dataset.front === 'runout_over_l0', null, { timeout: 10000 });
  check(Number(await page.$eval('[data-plot="runout_l0"]', (c) => c.dataset.points)) > 0, 'the runout plot switches to the threshold front');
  await page.selectOption('#front-def', 'deposit');
  await page.waitForFunction(() => document.querySelector('[data-plot="runout_l0"]').dataset.front === 'runout_deposit_over_l0', null, { timeout: 10000 });
  check(await page.$$eval('.plot canvas', (c) => c.length) >= 4, 'the sweep page draws its plots');
  await page.screenshot({ path: path.join(artifacts, 'sweep-1280.png'), fullPage: true });
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  check(await page.evaluate(() => document.documentElement.scrollWidth <= window.innerWidth + 1),
    'sweep page fits 390 px without horizontal scrolling');
  await page.screenshot({ path: path.join(artifacts, 'sweep-390.png'), fullPage: true });
  await page.setViewportSize({ width: 1280, height: 800 });

  // ---- one job
  const jobId = await page.$eval('#sweep-table tbody tr:nth-child(2) a', (a) => a.textContent);
  await page.click(`#sweep-table a[href="#/job/${jobId}"]`);
  await page.waitForFunction(() => document.querySelector('#main').dataset.ready?.startsWith('/job/'), null, { timeout: 15000 });
  const jobPlots = await page.$$eval('.plot', (ps) => ps.map((p) => [p.dataset.plot, Number(p.dataset.points),
    p.textContent.includes('not available from this daemon')]));
  for (const [name, points, unavailable] of jobPlots) {
    if (unavailable) console.log(`note: ${name} not served by this daemon yet`);
    else check(points > 0, `job plot ${name} has data (${points} points)`);
  }
  const hasViewer = await page.$('.viewer canvas');
  if (hasViewer) {
    const coloured = await page.$eval('.viewer canvas', (c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) if (d[i] < 230 || d[i + 1] < 230 || d[i + 2] < 230) n += 1;
      return n;
    });
    check(coloured > 500, `snapshot viewer draws grains (${coloured} non-white pixels)`);
    await page.check('#snap-speed');
    await page.fill('#snap-slider', '0');
    await page.dispatchEvent('#snap-slider', 'input');
    await page.waitForFunction(() => /T = 0\.00/.test(document.querySelector('#snap-label').textContent), null, { timeout: 10000 });
  } else {
    console.log('note: the daemon serves no snapshots yet; the viewer says so');
  }
  check(await page.$('#download') !== null, 'HDF5 download link');
  const dl = await fetch(`${base}/api/v1/jobs/${jobId}/result.h5`);
  check(dl.status === 200 && (await dl.arrayBuffer()).byteLength > 1000, 'the HDF5 link serves the result');
  await page.screenshot({ path: path.join(artifacts, 'job-1280.png'), fullPage: true });

  // ---- the jobs index
  await page.goto(`${base}/#/jobs`);
  await page.waitForSelector('#jobs-table tbody tr', { timeout: 10000 });
  const rows = await page.$$eval('#jobs-table tbody tr', (r) => r.length);
  check(rows === 3, `jobs index lists the 3 runs (${rows})`);
  await page.selectOption('#flt-status', 'failed');
  await page.waitForFunction(() => document.querySelectorAll('#jobs-table tbody tr').length === 0, null, { timeout: 10000 });
  check(true, 'status filter applies');
  await page.selectOption('#flt-status', '');
  await page.screenshot({ path: path.join(artifacts, 'jobs-1280.png'), fullPage: true });

  // ---- a job on 2 MPI ranks (the daemon's local executor through mpirun): while it runs, its page shows the
  // ranks, their boxes, the migrations and the work imbalance at the last migration with the worst so far,
  // live from the progress; once it has ended, the worst imbalance with its T from the summary
  const submitted = await fetch(`${base}/api/v1/jobs`, {
    method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ preset: 'D1', resolution: 'tiny', set: { 'numerics.end_T': 10, 'numerics.stop_at_rest': false, 'numerics.ranks': 2 } }),
  });
  check(submitted.status === 201, `a job on 2 ranks is accepted (${submitted.status})`);
  const rankedId = (await submitted.json()).id;
  // To T = 10 without the rest stop: about 10 s of running here (1.1 s a unit of T), against progress events
  // every 0.5 s.
  await page.goto(`${base}/#/job/${rankedId}`);
  await page.waitForFunction(() => {
    const e = document.querySelector('#job-ranks');
    return e !== null && /worst so far/.test(e.textContent);
  }, null, { timeout: 120000 });
  const liveText = (await page.textContent('#job-ranks')).replace(/\s+/g, ' ').trim();
  check(/^2 \(2 × 1\), [1-9]\d* migrations, imbalance 1\.\d{3} \(worst so far 1\.\d{3}\)$/.test(liveText),
    `while it runs the job page shows the live imbalance: "${liveText}"`);
  let ranked = {};
  for (const until = Date.now() + 180000; Date.now() < until;) {
    ranked = await (await fetch(`${base}/api/v1/jobs/${rankedId}`)).json();
    if (['succeeded', 'failed', 'cancelled'].includes(ranked.status)) break;
    await new Promise((r) => setTimeout(r, 1000));
  }
  check(ranked.status === 'succeeded', `the job on 2 ranks succeeded (${ranked.status})`);
  await page.reload();
  await page.waitForSelector('#job-ranks', { timeout: 15000 });
  const ranksText = (await page.textContent('#job-ranks')).replace(/\s+/g, ' ').trim();
  check(/^2 \(2 × 1\), [1-9]\d* migrations, worst imbalance 1\.\d+ at T = \d/.test(ranksText),
    `the job page shows the ranks, their boxes and the worst imbalance: "${ranksText}"`);
  check(consoleErrors.length === 0, `no console errors${consoleErrors.length ? `:\n  ${consoleErrors.join('\n  ')}` : ''}`);
} catch (e) {
  failures += 1;
  console.log(`FAIL ${e.stack || e}`);
  console.log(`console errors so far: ${consoleErrors.join('\n')}`);
  try {
    const pages = browser ? browser.contexts().flatMap((c) => c.pages()) : [];
    if (pages[0]) await pages[0].screenshot({ path: path.join(artifacts, 'failure.png'), fullPage: true });
  } catch { /* the screenshot is a bonus */ }
} finally {
  if (browser) await browser.close();
  if (daemon.exitCode === null) {
    const exited = new Promise((r) => daemon.once('exit', r));
    daemon.kill('SIGTERM');
    const timer = setTimeout(() => daemon.kill('SIGKILL'), 10000);  // a run in its packing phase may not stop at once
    await exited;
    clearTimeout(timer);
  }
  fs.rmSync(dataDir, { recursive: true, force: true });
}
console.log(`screenshots in ${artifacts}`);
if (failures) {
  console.log(`grainflowd output:\n${daemonOutput.slice(-4000)}`);
  console.log(`${failures} check(s) failed`);
  process.exit(1);
}
console.log('all checks passed');
