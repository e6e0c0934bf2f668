openapi: 3.1.0
info:
  title: grainflowd
  version: 0.1.0
  description: >
    The grainflow job service. JSON over HTTP; errors are {"error": message, "errors": [{field, message}]}.
    With a token configured, every route needs "Authorization: Bearer <token>" (/metrics included) but
    /healthz and the dashboard's files (/ and /assets/...).
    Query strings are application/x-www-form-urlencoded ("+" is a space, %XX a byte, in names and values);
    a malformed escape ("%" not followed by two hex digits) or %00 is a 400 naming the parameter.
    Any route can also answer, before it runs: 400 for a path that is not in canonical form (an empty
    segment as in "//" or a trailing "/", a "." or ".." segment, a byte outside printable ASCII; path
    segments are never %-decoded), for malformed HTTP, or for JSON nested deeper than 64 levels or holding
    a number outside the double range; 413 for a body over --body-limit or a message whose framing (chunks,
    trailers) exceeds body + header + 64 KiB; 415 for a Content-Encoding other than identity or a
    Content-Type other than application/json (any case, with parameters) where JSON is read; 431 for a
    request line and headers over 16 KiB or a header or trailer field of 64 KiB; 501 for a
    Transfer-Encoding other than chunked; 503 with Retry-After when --max-connections connections are open.
    A 5xx other than 503 and 507 is a fault of the server.
paths:
  /healthz:
    get:
      summary: Liveness probe (no authentication)
      responses:
        "200": {description: '{"status": "ok"}'}
  /:
    get:
      summary: The dashboard (index.html; no authentication, no-cache). A how-to-build page when it is not built
      responses:
        "200": {description: text/html}
  /assets/{file}:
    get:
      summary: A dashboard file from the start-up allow-list (content-hashed names are cached as immutable)
      parameters:
        - {name: file, in: path, required: true, schema: {type: string}}
      responses:
        "200": {description: the file, with Content-Type, Cache-Control and ETag}
        "304": {description: If-None-Match matched the ETag}
        "404": {description: no such file in the dashboard}
  /metrics:
    get:
      summary: Prometheus metrics (jobs by status, busy workers, particle-steps/s, HTTP counts and latencies)
      responses:
        "200": {description: text/plain; version=0.0.4}
  /api/v1/schema:
    get:
      summary: The JSON Schema of a job spec (api/job.schema.json)
      responses:
        "200": {description: JSON Schema}
  /api/v1/presets:
    get:
      summary: The presets (paper Table 1, settling, dam_break) with their specs and pre-flight estimates
      responses:
        "200": {description: '{"presets": [{name, description, spec, estimate}]}'}
  /api/v1/jobs:
    post:
      summary: Submit a job (201), or validate and cost it with ?dry_run=1 (200)
      description: >
        A spec whose hash already has a succeeded result returns that job (200, "reused": true), and one
        whose identical twin is queued or running returns that job (200, "attached": true), unless ?force=1.
        With an Idempotency-Key, a retry of the same request (same key, same JSON body, same ?force) returns
        the job the first one created (200, "replayed": true, header Idempotent-Replayed: true). Keys are kept
        24 h. Dry runs ignore the key.
      parameters:
        - {name: dry_run, in: query, schema: {type: string, enum: ["1"]}}
        - {name: force, in: query, schema: {type: string, enum: ["1"]}}
        - name: Idempotency-Key
          in: header
          description: 1 to 128 printable ASCII characters chosen by the client, one per logical request
          schema: {type: string, minLength: 1, maxLength: 128, pattern: "^[\\x20-\\x7e]+$"}
      requestBody:
        required: true
        content:
          application/json:
            schema:
              oneOf:
                - {$ref: "job.schema.json"}
                - type: object
                  additionalProperties: false
                  properties:
                    preset: {type: string}
                    resolution: {type: string, enum: [paper, coarse, tiny]}
                    set: {type: object, description: '{"group.name": value} overrides'}
                    spec: {$ref: "job.schema.json"}
      responses:
        "200": {description: 'dry run: {valid, spec, spec_hash, estimate, warnings}; or an existing job, flagged "reused", "attached" or "replayed"'}
        "201": {description: '{id, status, spec_hash, warnings}; Location: /api/v1/jobs/{id}'}
        "400": {description: Invalid JSON or spec (every field error listed), or a malformed Idempotency-Key}
        "401": {description: Missing or wrong token}
        "413": {description: Body larger than the limit}
        "415": {description: Not application/json}
        "422": {description: 'A valid spec this build cannot run yet (named in the message), or an Idempotency-Key already used with another request'}
        "429": {description: The queue is full}
        "507": {description: 'The disk quota (--disk-quota-gb) is used up, or the data directory''s filesystem has less free space than --min-free-mb (the message gives the free bytes)'}
    get:
      summary: List jobs, newest first, from the SQLite index
      parameters:
        - {name: status, in: query, schema: {type: string, enum: [queued, running, succeeded, failed, cancelled]}}
        - {name: preset, in: query, schema: {type: string}}
        - {name: sweep, in: query, schema: {type: string}}
        - {name: min_aspect_ratio, in: query, schema: {type: number}}
        - {name: max_aspect_ratio, in: query, schema: {type: number}}
        - {name: submerged, in: query, schema: {type: boolean}}
        - {name: created_after, in: query, schema: {type: number, description: Unix seconds}}
        - {name: created_before, in: query, schema: {type: number, description: Unix seconds}}
        - {name: limit, in: query, schema: {type: integer, minimum: 1, maximum: 500, default: 50}}
        - {name: offset, in: query, schema: {type: integer, minimum: 0, default: 0}}
      responses:
        "200": {description: '{jobs: [...], total, limit, offset}'}
        "400": {description: A filter value out of range (named)}
  /api/v1/jobs/{id}:
    get:
      summary: One job with its spec, status, progress, pre-flight diagnostics, summary and error
      responses:
        "200": {description: The job}
        "400": {description: Not a job id}
        "404": {description: No such job}
  /api/v1/jobs/{id}/cancel:
    post:
      summary: Cancel a queued job at once, or a running one within a second (its partial result is kept)
      responses:
        "202": {description: The job after the request}
        "404": {description: No such job}
        "409": {description: Already finished}
  /api/v1/jobs/{id}/series:
    get:
      summary: The time series of a finished job (HDF5 /series) as JSON, with units
      responses:
        "200": {description: '{id, series: {name: [values]}, units: {name: unit}}'}
        "409": {description: No result yet}
  /api/v1/jobs/{id}/events:
    get:
      summary: Server-Sent Events of one job; the server closes the stream after the terminal event
      description: >
        text/event-stream. On connect the job's current state, then one event per change (status transition,
        progress at most twice a second). Each event is "id: <sequence>", "event: job", "data: <the job in its
        list form, one line of JSON>". A ": keepalive" comment every 15 s (--sse-keepalive). A reader that falls
        behind by more than --stream-queue-bytes is disconnected.
        Resuming (Last-Event-ID, as EventSource sends on reconnection, or ?last_event_id=): the job's events
        after that id instead of its current state, and 204 when the job has finished and its terminal event
        is not after the id (204 stops EventSource reconnecting). When the daemon no longer holds every event
        after the id (it keeps the last --event-replay events) or the id is not from this daemon run, the
        stream starts with a reset event (see /api/v1/events), then the job's current state.
      parameters:
        - {name: Last-Event-ID, in: header, schema: {type: integer, minimum: 0, maximum: 9007199254740991},
           description: the id of the last event received; resume after it}
        - {name: last_event_id, in: query, schema: {type: integer, minimum: 0, maximum: 9007199254740991},
           description: the same where the header cannot be set (the header wins)}
      responses:
        "200": {description: text/event-stream}
        "204": {description: Resumed after the job's terminal event; nothing more will come}
        "400": {description: Not a job id, or Last-Event-ID / last_event_id is not an event id}
        "404": {description: No such job}
        "503": {description: --max-streams streams are open}
  /api/v1/events:
    get:
      summary: Server-Sent Events of every job (or one sweep's); the stream stays open
      description: >
        On connect one event per queued or running job (current state), then one event each time any job
        changes. Same event format as /api/v1/jobs/{id}/events. Event ids increase, also across daemon restarts
        (the daemon starts them at its start time in microseconds). Resuming (Last-Event-ID or
        ?last_event_id=): the events after that id (of this sweep, with ?sweep=), oldest first, instead of the
        current state, then live events. When they are no longer all held (the daemon keeps the last
        --event-replay events) or the id is not from this daemon run, the stream starts with
        "id: <sequence>", "event: reset", "data: {reason, last_event_id, oldest_replayable_id}" and then the
        current state as for a new stream: the client should refetch the jobs it holds (GET /api/v1/jobs),
        as finished jobs are not part of the current state.
      parameters:
        - {name: sweep, in: query, schema: {type: string}, description: only this sweep's jobs}
        - {name: Last-Event-ID, in: header, schema: {type: integer, minimum: 0, maximum: 9007199254740991},
           description: the id of the last event received; resume after it}
        - {name: last_event_id, in: query, schema: {type: integer, minimum: 0, maximum: 9007199254740991},
           description: the same where the header cannot be set (the header wins)}
      responses:
        "200": {description: text/event-stream}
        "400": {description: Not a sweep id, or Last-Event-ID / last_event_id is not an event id}
        "503": {description: --max-streams streams are open}
  /api/v1/jobs/{id}/snapshots:
    get:
      summary: The snapshots of a finished job's result file
      responses:
        "200": {description: '{id, snapshots: [{index, t, T, grains}]}'}
        "404": {description: No such job}
        "409": {description: No result yet (running jobs are not served)}
  /api/v1/jobs/{id}/snapshots/{k}:
    get:
      summary: One snapshot for the x-z viewer (y dropped; x, z, speed rounded to 1e-6, radius to 1e-8)
      description: >
        JSON by default. With ?format=binary, or "Accept: application/octet-stream" (without application/json),
        a compact form (application/octet-stream, 64 + 20 n bytes, every number little-endian, not rounded):
        a 64-byte header of char[4] "GFXZ", uint32 version (1), uint64 index k, uint64 n (grains), float64 t [s],
        float64 T, float64 tank length [m], float64 tank height [m], float64 water level [m] (NaN: dry),
        then five float32[n] arrays: x [m], z [m], radius [m], color (the strip, an integer), speed [m/s].
      parameters:
        - {name: k, in: path, required: true, schema: {type: integer, minimum: 0}}
        - {name: format, in: query, schema: {type: string, enum: [json, binary]},
           description: json (default) or binary (the compact form); wins over Accept}
      responses:
        "200":
          description: '{index, t, T, x: [m], z: [m], radius: [m], color: [strip], speed: [m/s], tank: {length, height}, water_level: null or m}, or the compact form'
          content:
            application/json: {}
            application/octet-stream: {}
        "400": {description: k is not an integer from 0, or format is not json or binary}
        "404": {description: No such job, or k out of range (the message gives the range)}
        "409": {description: No result yet}
        "413": {description: More grains than --max-snapshot-grains (download result.h5)}
  /api/v1/jobs/{id}/profiles:
    get:
      summary: Surface profiles h(x, t) of a finished job (eta, the water surface, for submerged runs)
      responses:
        "200": {description: '{id, x: [m], profiles: [{t, T, h: [m], eta: [m]}]}'}
        "404": {description: No such job}
        "409": {description: No result yet}
  /api/v1/jobs/{id}/result.h5:
    get:
      summary: Download the HDF5 result file (api/result_format.md); HEAD and a single byte range work
      parameters:
        - {name: Range, in: header, schema: {type: string, example: bytes=0-1023}}
        - {name: If-None-Match, in: header, schema: {type: string}}
      responses:
        "200": {description: 'application/x-hdf5, with Accept-Ranges: bytes, ETag and Last-Modified'}
        "206": {description: 'The requested range, with Content-Range: bytes first-last/size'}
        "304": {description: If-None-Match matched the ETag}
        "404": {description: No such job}
        "409": {description: No result yet}
        "416": {description: 'Unsatisfiable or malformed range (several ranges are refused); Content-Range: bytes */size'}
  /api/v1/sweeps:
    post:
      summary: An aspect-ratio sweep, one job per ratio and seed (?dry_run=1 validates and costs it)
      description: >
        Every field is type-checked (400 naming the field and the expected type). With an Idempotency-Key, a
        retry of the same request returns the sweep the first one created (200, "replayed": true, header
        Idempotent-Replayed: true); keys are kept 24 h.
      parameters:
        - {name: dry_run, in: query, schema: {type: string, enum: ["1"]}}
        - name: Idempotency-Key
          in: header
          description: 1 to 128 printable ASCII characters chosen by the client, one per logical request
          schema: {type: string, minLength: 1, maxLength: 128, pattern: "^[\\x20-\\x7e]+$"}
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [preset, aspect_ratios]
              properties:
                preset: {type: string, description: base collapse preset (D1, D2, S1, S2)}
                resolution: {type: string, enum: [paper, coarse, tiny]}
                set: {type: object}
                aspect_ratios:
                  oneOf:
                    - {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 50}}
                    - type: object
                      additionalProperties: false
                      properties: {from: {type: number}, to: {type: number}, count: {type: integer}}
                keep: {type: string, enum: [volume, l0], default: volume}
                seeds: {type: integer, minimum: 1, maximum: 20, default: 1}
      responses:
        "200": {description: 'dry run: {valid, request, jobs: [{aspect_ratio, seed, l0, h0, spec_hash, estimate}]}; or, for a replayed Idempotency-Key, {id, jobs: [ids], replayed: true}'}
        "201": {description: '{id, jobs: [ids]}'}
        "400": {description: Invalid sweep (every error names the ratio and field), or a malformed Idempotency-Key}
        "422": {description: 'A job this build cannot run, or an Idempotency-Key already used with another request'}
        "429": {description: The queue cannot take the sweep}
        "507": {description: 'The disk quota (--disk-quota-gb) is used up, or the data directory''s filesystem has less free space than --min-free-mb'}
  /api/v1/sweeps/{id}:
    get:
      summary: >-
        A sweep's jobs, its summary table (a, seed, final runout over l0 of the connected-deposit and the
        threshold front, over h0, height and H/L0, T_stop, T at rest) and its analysis: least-squares fits
        y = lambda a^alpha of (L_inf - L0)/L0, H_inf/L0 and T_stop below and above a break point (chosen by the
        data unless given), with 95 % intervals from the runs' scatter, the seed mean and 95 % interval per
        ratio, and the published quasi-2-D laws (api/include/grainflow/api/sweep_fit.hpp)
      parameters:
        - {name: break_runout, in: query, description: given break of the runout fit, schema: {type: number, exclusiveMinimum: 0, maximum: 50}}
        - {name: break_height, in: query, description: given break of the height fit, schema: {type: number, exclusiveMinimum: 0, maximum: 50}}
        - {name: break_T_stop, in: query, description: given break of the stop-time fit, schema: {type: number, exclusiveMinimum: 0, maximum: 50}}
      responses:
        "200": {description: '{id, request, finished, total, table, analysis, jobs}'}
        "400": {description: Not a sweep id, or a break outside (0, 50] (errors name the field)}
        "404": {description: No such sweep}
