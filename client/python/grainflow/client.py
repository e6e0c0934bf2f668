"""HTTP client of grainflowd (api/openapi.yaml), standard library only (numpy for series)."""
import json
import os
import sys
import time
import urllib.error
import urllib.parse
import urllib.request

from .errors import JobFailed, Unreachable, WaitTimeout, error_for

DEFAULT_SERVER = "http://127.0.0.1:8080"
FINISHED = ("succeeded", "failed", "cancelled")


class Series(dict):
    """Named 1-D numpy arrays (one row per output interval) with their units: series["runout_over_l0"],
    series.units["front_x"] == "m"."""

    def __init__(self, arrays, units):
        super().__init__(arrays)
        self.units = dict(units)


def _query(params):
    pairs = []
    for name, value in params.items():
        if value is None:
            continue
        if isinstance(value, bool):
            value = "true" if value else "false"
        pairs.append((name, str(value)))
    return "?" + urllib.parse.urlencode(pairs) if pairs else ""


class Client:
    """A grainflowd client.

    server: base URL (default $GRAINFLOW_SERVER, else http://127.0.0.1:8080)
    token:  bearer token (default $GRAINFLOW_TOKEN); token_file: read the token from a file instead
    timeout: seconds for one HTTP request
    """

    def __init__(self, server=None, token=None, token_file=None, timeout=30.0):
        self.server = (server or os.environ.get("GRAINFLOW_SERVER") or DEFAULT_SERVER).rstrip("/")
        if token is None and token_file is not None:
            with open(token_file, encoding="utf-8") as f:
                token = f.read().strip()
        if token is None:
            token = os.environ.get("GRAINFLOW_TOKEN") or None
        self.token = token
        self.timeout = timeout
        # Called with (method, path, status, content_type, body bytes) after every answer; tests use it to
        # check answers against api/openapi.yaml.
        self.on_response = None

    # ---- HTTP ----
    def _request(self, method, path, body=None, headers=None, stream_to=None):
        """One request; the parsed JSON answer, or with stream_to (a binary file) the body written there in
        chunks. An error answer raises the matching GrainflowError."""
        url = self.server + path
        data = None
        h = {"Accept": "application/json"}
        if body is not None:
            data = json.dumps(body).encode("utf-8")
            h["Content-Type"] = "application/json"
        if self.token:
            h["Authorization"] = "Bearer " + self.token
        h.update(headers or {})
        req = urllib.request.Request(url, data=data, method=method, headers=h)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as r:
                status, content_type = r.status, r.headers.get("Content-Type", "")
                if stream_to is not None:
                    while True:
                        chunk = r.read(1 << 20)
                        if not chunk:
                            break
                        stream_to.write(chunk)
                    payload = b""
                else:
                    payload = r.read()
        except urllib.error.HTTPError as e:
            status, content_type, payload = e.code, e.headers.get("Content-Type", ""), e.read()
        except (urllib.error.URLError, OSError) as e:
            reason = getattr(e, "reason", e)
            raise Unreachable(f"cannot reach grainflowd at {self.server}: {reason}") from e
        if self.on_response:
            self.on_response(method, path, status, content_type, payload)
        parsed = None
        if "json" in content_type:
            try:
                parsed = json.loads(payload.decode("utf-8"))
            except ValueError:
                parsed = None
        if status >= 400:
            raise error_for(status, parsed, payload.decode("utf-8", "replace").strip() or f"HTTP {status}")
        return parsed

    def _get(self, path):
        return self._request("GET", path)

    # ---- service ----
    def healthz(self):
        return self._get("/healthz")

    def schema(self):
        """The JSON Schema of a job spec."""
        return self._get("/api/v1/schema")

    def presets(self):
        return self._get("/api/v1/presets")["presets"]

    # ---- jobs ----
    def submit(self, preset=None, resolution=None, set=None, spec=None, dry_run=False, force=False,
               idempotency_key=None):
        """Submits a job: a preset and resolution with {"group.name": value} overrides, or a full spec (a
        dict as in api/job.schema.json). Returns the daemon's answer: {id, status, spec_hash, warnings}, an
        existing job flagged "reused", "attached" or "replayed", or with dry_run the validated spec and its
        estimate. Raises InvalidRequest with the field errors in .errors."""
        body = {}
        if preset is not None:
            body["preset"] = preset
        if resolution is not None:
            body["resolution"] = resolution
        if set:
            body["set"] = dict(set)
        if spec is not None:
            body["spec"] = spec
        q = _query({"dry_run": "1" if dry_run else None, "force": "1" if force else None})
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else None
        return self._request("POST", "/api/v1/jobs" + q, body, headers)

    def sweep(self, preset, aspect_ratios, resolution=None, set=None, keep=None, seeds=None, dry_run=False,
              idempotency_key=None):
        """Submits an aspect-ratio sweep: aspect_ratios a list, or {"from", "to", "count"}. Returns
        {id, jobs: [job ids]} (with dry_run, {valid, request, jobs: [...]})."""
        body = {"preset": preset,
                "aspect_ratios": list(aspect_ratios) if not isinstance(aspect_ratios, dict) else aspect_ratios}
        if resolution is not None:
            body["resolution"] = resolution
        if set:
            body["set"] = dict(set)
        if keep is not None:
            body["keep"] = keep
        if seeds is not None:
            body["seeds"] = seeds
        q = _query({"dry_run": "1" if dry_run else None})
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else None
        return self._request("POST", "/api/v1/sweeps" + q, body, headers)

    def status(self, id):
        """A job (j…: spec, status, progress, summary, error) or a sweep (s…: jobs, table, finished, total)."""
        if str(id).startswith("s"):
            return self._get("/api/v1/sweeps/" + urllib.parse.quote(id))
        return self._get("/api/v1/jobs/" + urllib.parse.quote(id))

    def cancel(self, id):
        """Cancels a job (a queued one at once, a running one within a second); returns the job."""
        return self._request("POST", f"/api/v1/jobs/{urllib.parse.quote(id)}/cancel")

    def list(self, status=None, preset=None, sweep=None, min_aspect_ratio=None, max_aspect_ratio=None,
             submerged=None, created_after=None, created_before=None, limit=None, offset=None):
        """Jobs, newest first, with the CLI's filters: {jobs, total, limit, offset}."""
        q = _query({"status": status, "preset": preset, "sweep": sweep, "min_aspect_ratio": min_aspect_ratio,
                    "max_aspect_ratio": max_aspect_ratio, "submerged": submerged, "created_after": created_after,
                    "created_before": created_before, "limit": limit, "offset": offset})
        return self._get("/api/v1/jobs" + q)

    def wait(self, id, timeout=None, poll_interval=1.0, progress=None, check=True):
        """Waits until a job (or every job of a sweep id) has finished and returns its final state.

        progress: a progress bar on stderr; None = when stderr is a terminal.
        check:    raise JobFailed when the job (or a job of the sweep) failed or was cancelled.
        timeout:  seconds; WaitTimeout when exceeded (None = no limit)."""
        if progress is None:
            progress = sys.stderr.isatty()
        deadline = None if timeout is None else time.monotonic() + timeout
        is_sweep = str(id).startswith("s")
        shown = False
        while True:
            state = self.status(id)
            if is_sweep:
                done = state["finished"] >= state["total"]
                fraction = sum(_job_fraction(j) for j in state["jobs"]) / max(1, state["total"])
                line = f"{state['finished']}/{state['total']} jobs"
            else:
                done = state["status"] in FINISHED
                fraction = _job_fraction(state)
                p = state.get("progress") or {}
                line = f"{state['status']}"
                if p.get("T") is not None and state["status"] == "running":
                    line += f" T={p['T']:.2f}"
                if p.get("eta_s"):
                    line += f" ETA {p['eta_s']:.0f} s"
            if progress:
                width = 30
                filled = int(round(width * min(1.0, max(0.0, fraction))))
                sys.stderr.write(f"\r{id} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}% {line}\033[K")
                sys.stderr.flush()
                shown = True
            if done:
                break
            if deadline is not None and time.monotonic() > deadline:
                if shown:
                    sys.stderr.write("\n")
                raise WaitTimeout(f"{id} has not finished after {timeout} s", state)
            time.sleep(poll_interval)
        if shown:
            sys.stderr.write("\n")
        if check:
            jobs = state["jobs"] if is_sweep else [state]
            bad = [j for j in jobs if j["status"] != "succeeded"]
            if bad:
                raise JobFailed("; ".join(f"{j['id']} {j['status']}" + (f": {j['error']}" if j.get("error") else "")
                                          for j in bad), state)
        return state

    # ---- results ----
    def series(self, id):
        """The time series of a finished job as numpy arrays (a Series: dict of arrays with .units)."""
        import numpy as np
        answer = self._get(f"/api/v1/jobs/{urllib.parse.quote(id)}/series")
        arrays = {name: np.asarray(values, dtype=float) for name, values in answer["series"].items()}
        return Series(arrays, answer.get("units", {}))

    def profiles(self, id):
        """Surface profiles: {"x": array, "T": array, "t": array, "h": 2-D array, "eta": 2-D array or None}."""
        import numpy as np
        answer = self._get(f"/api/v1/jobs/{urllib.parse.quote(id)}/profiles")
        rows = answer["profiles"]
        out = {"x": np.asarray(answer["x"], dtype=float),
               "t": np.asarray([r["t"] for r in rows], dtype=float),
               "T": np.asarray([r["T"] for r in rows], dtype=float),
               "h": np.asarray([r["h"] for r in rows], dtype=float)}
        etas = [r.get("eta") for r in rows]
        out["eta"] = np.asarray(etas, dtype=float) if etas and all(e for e in etas) else None
        return out

    def snapshots(self, id):
        """The snapshots of a finished job: [{index, t, T, grains}]."""
        return self._get(f"/api/v1/jobs/{urllib.parse.quote(id)}/snapshots")["snapshots"]

    def snapshot(self, id, k):
        """Snapshot k as the dashboard's x-z viewer has it: {"index", "t", "T", "x", "z", "radius", "color",
        "speed" (numpy arrays, m, m/s), "tank": {length, height}, "water_level" (m or None)}."""
        import numpy as np
        answer = self._get(f"/api/v1/jobs/{urllib.parse.quote(id)}/snapshots/{int(k)}")
        for name in ("x", "z", "radius", "speed"):
            answer[name] = np.asarray(answer[name], dtype=float)
        answer["color"] = np.asarray(answer["color"], dtype=int)
        return answer

    def fetch(self, id, path, force=False):
        """Downloads result.h5 to `path` (written as path + ".partial", renamed when complete); refuses to
        overwrite an existing file unless force. Returns the path."""
        path = os.fspath(path)
        if os.path.exists(path) and not force:
            raise FileExistsError(f"{path} exists (force=True overwrites it)")
        partial = path + ".partial"
        url = f"/api/v1/jobs/{urllib.parse.quote(id)}/result.h5"
        try:
            with open(partial, "wb") as f:
                self._request("GET", url, headers={"Accept": "application/x-hdf5"}, stream_to=f)
                f.flush()
                os.fsync(f.fileno())
        except BaseException:
            if os.path.exists(partial):
                os.remove(partial)
            raise
        os.replace(partial, path)
        return path


def _job_fraction(job):
    if job["status"] in FINISHED:
        return 1.0
    p = job.get("progress") or {}
    return float(p.get("fraction") or 0.0)
