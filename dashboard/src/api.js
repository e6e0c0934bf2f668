// Talking to grainflowd: JSON requests with the bearer token, and one live feed of job updates
// (Server-Sent Events on /api/v1/events, or polling every 2 s where the daemon has no event stream or a
// token is set: EventSource cannot send an Authorization header).
const TOKEN_KEY = 'grainflow.token';

export function token() {
  return sessionStorage.getItem(TOKEN_KEY) || '';
}

let tokenPrompt = null;
// Shows the token dialog once for all the requests that got 401 at the same time.
function askForToken(message) {
  if (tokenPrompt) return tokenPrompt;
  tokenPrompt = new Promise((resolve) => {
    const dialog = document.getElementById('token-dialog');
    const form = document.getElementById('token-form');
    const input = document.getElementById('token-input');
    document.getElementById('token-error').textContent = message || '';
    form.onsubmit = () => {
      sessionStorage.setItem(TOKEN_KEY, input.value.trim());
      tokenPrompt = null;
      resolve();
    };
    dialog.showModal();
    input.focus();
  });
  return tokenPrompt;
}

export class ApiError extends Error {
  constructor(status, body) {
    super(body && body.error ? body.error : `HTTP ${status}`);
    this.status = status;
    this.body = body || {};
  }
}

// fetch + JSON; throws ApiError (with the server's {"error", "errors": [{field, message}]}) unless 2xx.
export async function api(path, { method = 'GET', body, headers: extra = {} } = {}) {
  for (let attempt = 0; ; ++attempt) {
    const headers = { Accept: 'application/json', ...extra };
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    if (token()) headers.Authorization = `Bearer ${token()}`;
    const response = await fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    let data = null;
    const type = response.headers.get('Content-Type') || '';
    if (type.startsWith('application/json')) data = await response.json();
    if (response.status === 401 && attempt < 3) {
      await askForToken(attempt > 0 ? 'That token was refused.' : '');
      continue;
    }
    if (!response.ok) throw new ApiError(response.status, data);
    return data;
  }
}

// A random Idempotency-Key (128 bits, hex): a POST sent again with the same key and body gets the
// resource the first one created instead of a second one.
export function idempotencyKey() {
  const bytes = crypto.getRandomValues(new Uint8Array(16));
  return 'gfdash-' + Array.from(bytes, (b) => b.toString(16).padStart(2, '0')).join('');
}

// Like api(), but null for a 404 (a route this daemon does not have yet, or no such resource).
export async function apiOptional(path) {
  try {
    return await api(path);
  } catch (e) {
    if (e instanceof ApiError && (e.status === 404 || e.status === 409)) return null;
    throw e;
  }
}

export const TERMINAL = new Set(['succeeded', 'failed', 'cancelled']);

// The one live feed of the page. Listeners get job summaries (the list form of GET /api/v1/jobs/{id}).
class LiveJobs {
  constructor() {
    this.listeners = new Set();
    this.mode = 'starting';
    this.source = null;
    this.timer = null;
    this.seen = new Map();  // id -> JSON of the last summary handed out (polling: only changes go out)
    this.watched = new Set();  // ids polled individually (jobs beyond the first page of the index)
  }

  subscribe(listener) {
    this.listeners.add(listener);
    if (this.mode === 'starting') this.start();
    return () => this.listeners.delete(listener);
  }

  // Polling mode asks for these jobs too (a sweep page watches its own jobs).
  watch(ids) {
    for (const id of ids) this.watched.add(id);
  }

  emit(job) {
    const text = JSON.stringify(job);
    if (this.seen.get(job.id) === text) return;
    this.seen.set(job.id, text);
    for (const l of this.listeners) l(job);
  }

  setMode(mode) {
    this.mode = mode;
    const badge = document.getElementById('live');
    if (badge) {
      badge.textContent = mode === 'events' ? 'live: event stream' : 'live: polling every 2 s';
      badge.dataset.mode = mode;
    }
  }

  start() {
    if (token() || typeof EventSource === 'undefined') {
      this.startPolling();
      return;
    }
    this.setMode('connecting');
    // Probe first: a daemon without the stream answers 404, and the page polls without a failed
    // EventSource (which would log an error on every reconnect attempt).
    fetch('/api/v1/events', { method: 'HEAD' })
      .then((r) => (r.ok && (r.headers.get('Content-Type') || '').startsWith('text/event-stream')
        ? this.openStream() : this.startPolling()))
      .catch(() => this.startPolling());
  }

  openStream() {
    const source = new EventSource('/api/v1/events');
    this.source = source;
    let opened = false;
    source.onopen = () => {
      opened = true;
      this.setMode('events');
    };
    source.addEventListener('job', (e) => {
      try {
        this.emit(JSON.parse(e.data));
      } catch (error) {
        console.warn('grainflow: unreadable event', error);
      }
    });
    // The browser reconnects with Last-Event-ID and the daemon replays what was missed; when it no longer
    // can (too long away, or the daemon restarted) it sends "reset" first: refetch once, then go on.
    source.addEventListener('reset', () => {
      this.refreshOnce().catch((e) => console.warn('grainflow: refetch after reset failed', e));
    });
    source.onerror = () => {
      // CLOSED: the daemon answered without an event stream (404: no SSE yet, 401: token) -> poll.
      // CONNECTING after a successful open: the browser reconnects by itself.
      if (source.readyState === EventSource.CLOSED || !opened) {
        source.close();
        this.source = null;
        this.startPolling();
      }
    };
  }

  // One pass over the index (and the watched jobs beyond its first page): every change goes out.
  async refreshOnce() {
    const page = await api('/api/v1/jobs?limit=200');
    const listed = new Set();
    for (const job of page.jobs) {
      listed.add(job.id);
      this.emit(job);
    }
    for (const id of this.watched) {
      if (listed.has(id)) continue;
      const job = await apiOptional(`/api/v1/jobs/${encodeURIComponent(id)}`);
      if (job) {
        delete job.spec;
        delete job.preflight;
        this.emit(job);
      }
    }
  }

  startPolling() {
    this.setMode('polling');
    const poll = async () => {
      try {
        await this.refreshOnce();
      } catch (e) {
        console.warn('grainflow: polling failed', e);
      }
      this.timer = setTimeout(poll, 2000);
    };
    poll();
  }
}

export const live = new LiveJobs();
