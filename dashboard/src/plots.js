// Plots with uPlot: runout against T, final runout against a with the published quasi-2D laws, surface
// profiles, volume fraction. Every plot records how many data points it drew (data-points) for the tests.
import uPlot from 'uplot';

export const PALETTE = ['#1f5fbf', '#d1495b', '#2e933c', '#edae49', '#7b4fa0', '#00798c', '#8c5e3c',
  '#e36bae', '#4d4d4d', '#9bc53d'];

// Lube et al. 2005 (quasi-2D): (x_f - l0)/l0 = 1.2 a for a <~ 1.8, 1.9 a^(2/3) for a >~ 2.8.
export function lube(a) {
  if (a <= 1.8) return 1.2 * a;
  if (a >= 2.8) return 1.9 * a ** (2 / 3);
  return null;  // transition: no law
}
// Lajeunesse et al. 2005 (quasi-2D channel): 1.8 a, and 2.3 a^(2/3) beyond a ~ 3.
export function lajeunesse(a) {
  return a <= 3 ? 1.8 * a : 2.3 * a ** (2 / 3);
}

function width(container) {
  return Math.max(280, Math.floor(container.clientWidth || 560) - 16);
}

// A plot card: title + uPlot, or a short message when there is nothing to draw yet.
export function plotCard(parent, title, id) {
  const card = document.createElement('section');
  card.className = 'plot';
  card.dataset.plot = id;
  const h = document.createElement('h3');
  h.textContent = title;
  card.append(h);
  const body = document.createElement('div');
  card.append(body);
  parent.append(card);
  return { card, body, chart: null };
}

export function showEmpty(plot, message) {
  if (plot.chart) plot.chart.destroy();
  plot.chart = null;
  plot.body.innerHTML = '';
  const p = document.createElement('p');
  p.className = 'empty';
  p.textContent = message;
  plot.body.append(p);
  plot.card.dataset.points = '0';
}

// Vertical error bars [{x, lo, hi, color}] drawn over the plot (uPlot has none of its own).
function errorBarPlugin(bars) {
  return {
    hooks: {
      draw: [(u) => {
        const ctx = u.ctx;
        ctx.save();
        ctx.lineWidth = 1.5 * devicePixelRatio;
        for (const b of bars) {
          const x = u.valToPos(b.x, 'x', true);
          const y0 = u.valToPos(b.lo, 'y', true);
          const y1 = u.valToPos(b.hi, 'y', true);
          const cap = 4 * devicePixelRatio;
          ctx.strokeStyle = b.color || '#333';
          ctx.beginPath();
          ctx.moveTo(x, y0); ctx.lineTo(x, y1);
          ctx.moveTo(x - cap, y0); ctx.lineTo(x + cap, y0);
          ctx.moveTo(x - cap, y1); ctx.lineTo(x + cap, y1);
          ctx.stroke();
        }
        ctx.restore();
      }],
    },
  };
}

// lines: [{label, x: [], y: [], color, dash, points (markers only), width, reference (a law, not data)}];
// errorBars: [{x, lo, hi, color}] (kept inside the y range).
export function drawLines(plot, { xLabel, yLabel, lines, xRange, errorBars = [] }) {
  const usable = lines.filter((l) => l.x.length > 0);
  const points = usable.filter((l) => !l.reference).reduce(
    (n, l) => n + l.y.filter((v) => v !== null && Number.isFinite(v)).length, 0);
  if (usable.length === 0) {
    showEmpty(plot, 'no data yet');
    return;
  }
  const data = uPlot.join(usable.map((l) => [l.x, l.y.map((v) => (Number.isFinite(v) ? v : null))]));
  const series = [{ label: xLabel }];
  usable.forEach((l, i) => {
    const color = l.color || PALETTE[i % PALETTE.length];
    series.push({
      label: l.label,
      stroke: color,
      width: l.width || 1.6,
      dash: l.dash,
      spanGaps: !l.gaps,
      paths: l.points ? () => null : undefined,
      points: l.points ? { show: true, size: 8, fill: color, stroke: color } : { show: false },
    });
  });
  const opts = {
    width: width(plot.body),
    height: 280,
    series,
    scales: {
      x: { time: false, ...(xRange ? { range: xRange } : {}) },
      ...(errorBars.length ? { y: { range: (u, lo, hi) => {
        const l = Math.min(lo, ...errorBars.map((b) => b.lo));
        const h = Math.max(hi, ...errorBars.map((b) => b.hi));
        const pad = 0.05 * (h - l || 1);
        return [l - pad, h + pad];
      } } } : {}),
    },
    plugins: errorBars.length ? [errorBarPlugin(errorBars)] : [],
    axes: [{ label: xLabel }, { label: yLabel }],
    legend: { show: true },
    cursor: { drag: { x: true, y: false } },
  };
  if (plot.chart) plot.chart.destroy();
  plot.body.innerHTML = '';
  plot.chart = new uPlot(opts, data, plot.body);
  plot.card.dataset.points = String(points);
  plot.card.dataset.errorBars = String(errorBars.length);
}

// The law curves over [lo, hi] for the final-runout plot.
export function lawLines(lo, hi) {
  const x = [];
  for (let i = 0; i <= 80; ++i) x.push(lo + ((hi - lo) * i) / 80);
  return [
    { label: 'Lube et al. 2005', x, y: x.map(lube), color: '#555', dash: [6, 4], gaps: true, reference: true },
    { label: 'Lajeunesse et al. 2005', x, y: x.map(lajeunesse), color: '#999', dash: [2, 3], reference: true },
  ];
}

// The fitted laws lambda a^alpha of an analysis quantity (GET /api/v1/sweeps/{id} "analysis"), each over
// the ratios it was fitted to.
export function fitLines(fit, color = '#2e933c') {
  return ((fit && fit.segments) || []).map((seg, i) => {
    const x = [];
    for (let k = 0; k <= 40; ++k) x.push(seg.a_min * (seg.a_max / seg.a_min) ** (k / 40));
    return { label: `fit ${fitText(seg)}`, x, y: x.map((a) => seg.lambda * a ** seg.alpha), color,
      dash: i ? [8, 3] : undefined, width: 2, reference: true };
  });
}

const num = (v, d = 2) => (typeof v === 'number' && Number.isFinite(v) ? v.toFixed(d) : '–');
const ci = (c, d = 2) => (Array.isArray(c) ? ` [${num(c[0], d)}, ${num(c[1], d)}]` : '');
// "1.23 [1.10, 1.37] a^0.95 [0.80, 1.10]"
export function fitText(seg) {
  return `${num(seg.lambda)}${ci(seg.lambda_ci95)} a^${num(seg.alpha)}${ci(seg.alpha_ci95)}`;
}
export { ci, num };

// Keeps plots as wide as their card when the window changes.
export function resizeAll(plots) {
  for (const p of plots) if (p.chart) p.chart.setSize({ width: width(p.body), height: 280 });
}
