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
        "200":
          description: '{"status": "ok"}'
          content:
            application/json:
              schema: {type: object, additionalProperties: false, required: [status], properties: {status: {const: ok}}}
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
        "200": {description: 'the file, with Content-Type, Cache-Control and ETag'}
        "304": {description: If-None-Match matched the ETag}
        "404":
          description: 'no such file in the dashboard'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  /metrics:
    get:
      summary: Prometheus metrics (jobs by status, busy workers, particle-steps/s, HTTP counts and latencies)
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200": {description: text/plain; version=0.0.4}
  /api/v1/schema:
    get:
      summary: The JSON Schema of a job spec (api/job.schema.json)
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: The JSON Schema (api/job.schema.json)
          content:
            application/json:
              schema: {type: object, required: [$schema, properties], properties: {$schema: {type: string}, properties: {type: object}}}
  /api/v1/presets:
    get:
      summary: The presets (paper Table 1, settling, dam_break) with their specs and pre-flight estimates
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: '{"presets": [{name, description, spec, estimate}]}'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [presets]
                properties:
                  presets:
                    type: array
                    items:
                      type: object
                      required: [name, description, spec, estimate]
                      properties:
                        name: {type: string}
                        description: {type: string}
                        spec: {$ref: "job.schema.json"}
                        estimate: {$ref: "#/components/schemas/Estimate"}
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
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: 'dry run: {valid, spec, spec_hash, estimate, warnings}; or an existing job, flagged "reused", "attached" or "replayed"'
          content:
            application/json:
              schema:
                oneOf:
                  - type: object
                    additionalProperties: false
                    required: [valid, spec, spec_hash, estimate, warnings]
                    properties:
                      valid: {const: true}
                      spec: {$ref: "job.schema.json"}
                      spec_hash: {$ref: "#/components/schemas/SpecHash"}
                      estimate: {$ref: "#/components/schemas/Preflight"}
                      warnings: {$ref: "#/components/schemas/FieldIssues"}
                  - type: object
                    allOf: [{$ref: "#/components/schemas/JobFields"}]
                    properties:
                      reused: {const: true}
                      attached: {const: true}
                      replayed: {const: true}
                    oneOf: [{required: [reused]}, {required: [attached]}, {required: [replayed]}]
                    unevaluatedProperties: false
        "201":
          description: '{id, status, spec_hash, warnings}; Location: /api/v1/jobs/{id}'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [id, status, spec_hash, warnings]
                properties:
                  id: {$ref: "#/components/schemas/JobId"}
                  status: {const: queued}
                  spec_hash: {$ref: "#/components/schemas/SpecHash"}
                  warnings: {$ref: "#/components/schemas/FieldIssues"}
        "400":
          description: 'Invalid JSON or spec (every field error listed), or a malformed Idempotency-Key'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "401":
          description: 'Missing or wrong token'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "413":
          description: 'Body larger than the limit'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "415":
          description: 'Not application/json'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "422":
          description: 'A valid spec this build cannot run yet (named in the message), or an Idempotency-Key already used with another request'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "429":
          description: 'The queue is full'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "507":
          description: 'The disk quota (--disk-quota-gb) is used up, or the data directory''s filesystem has less free space than --min-free-mb (the message gives the free bytes)'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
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
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: '{jobs: [...], total, limit, offset}: the jobs in their list form (no spec)'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [jobs, total, limit, offset]
                properties:
                  jobs: {type: array, items: {$ref: "#/components/schemas/JobSummary"}}
                  total: {type: integer, minimum: 0}
                  limit: {type: integer, minimum: 1, maximum: 500}
                  offset: {type: integer, minimum: 0}
        "400":
          description: 'A filter value out of range (named)'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  /api/v1/jobs/{id}:
    get:
      summary: One job with its spec, status, progress, pre-flight diagnostics, summary and error
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: The job, with its spec and its pre-flight estimate (preflight)
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
        "400":
          description: 'Not a job id'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "404":
          description: 'No such job'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  /api/v1/jobs/{id}/cancel:
    post:
      summary: Cancel a queued job at once, or a running one within a second (its partial result is kept)
      responses:
        default: {$ref: "#/components/responses/Error"}
        "202":
          description: The job after the request (with its spec)
          content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}
        "404":
          description: 'No such job'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "409":
          description: 'Already finished'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  /api/v1/jobs/{id}/series:
    get:
      summary: The time series of a finished job (HDF5 /series) as JSON, with units
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: '{id, series: {name: [values]}, units: {name: unit}}'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [id, series, units]
                properties:
                  id: {$ref: "#/components/schemas/JobId"}
                  series:
                    type: object
                    required: [t, T]
                    additionalProperties: {type: array, items: {type: [number, "null"]}}
                  units: {type: object, additionalProperties: {type: string}}
        "409":
          description: 'No result yet'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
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
        default: {$ref: "#/components/responses/Error"}
        "200": {description: text/event-stream}
        "204": {description: Resumed after the job's terminal event; nothing more will come}
        "400":
          description: 'Not a job id, or Last-Event-ID / last_event_id is not an event id'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "404":
          description: 'No such job'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "503":
          description: '--max-streams streams are open'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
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
        default: {$ref: "#/components/responses/Error"}
        "200": {description: text/event-stream}
        "400":
          description: 'Not a sweep id, or Last-Event-ID / last_event_id is not an event id'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "503":
          description: '--max-streams streams are open'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  /api/v1/jobs/{id}/snapshots:
    get:
      summary: The snapshots of a finished job's result file
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: '{id, snapshots: [{index, t, T, grains}]}'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [id, snapshots]
                properties:
                  id: {$ref: "#/components/schemas/JobId"}
                  snapshots:
                    type: array
                    items:
                      type: object
                      additionalProperties: false
                      required: [index, t, T, grains]
                      properties:
                        index: {type: integer, minimum: 0}
                        t: {type: number}
                        T: {type: number}
                        grains: {type: integer, minimum: 0}
        "404":
          description: 'No such job'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "409":
          description: 'No result yet (running jobs are not served)'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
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
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: '{index, t, T, x: [m], z: [m], radius: [m], color: [strip], speed: [m/s], tank: {length, height}, water_level: null or m}, or the compact form'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [index, t, T, x, z, radius, color, speed, tank, water_level]
                properties:
                  index: {type: integer, minimum: 0}
                  t: {type: number}
                  T: {type: number}
                  x: {type: array, items: {type: number}}
                  z: {type: array, items: {type: number}}
                  radius: {type: array, items: {type: number}}
                  color: {type: array, items: {type: integer}}
                  speed: {type: array, items: {type: number}}
                  tank:
                    type: object
                    required: [length, height]
                    properties: {length: {type: number}, height: {type: number}}
                  water_level: {type: [number, "null"]}
            application/octet-stream: {}
        "400":
          description: 'k is not an integer from 0, or format is not json or binary'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "404":
          description: 'No such job, or k out of range (the message gives the range)'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "409":
          description: 'No result yet'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "413":
          description: 'More grains than --max-snapshot-grains (download result.h5)'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  /api/v1/jobs/{id}/profiles:
    get:
      summary: Surface profiles h(x, t) of a finished job (eta, the water surface, for submerged runs)
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: '{id, x: [m], profiles: [{t, T, h: [m], eta: [m]}]}'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [id, x, profiles]
                properties:
                  id: {$ref: "#/components/schemas/JobId"}
                  x: {type: array, items: {type: number}}
                  profiles:
                    type: array
                    items:
                      type: object
                      additionalProperties: false
                      required: [t, T, h]
                      properties:
                        t: {type: number}
                        T: {type: number}
                        h: {type: array, items: {type: number}}
                        eta: {type: array, items: {type: number}}
        "404":
          description: 'No such job'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "409":
          description: 'No result yet'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  /api/v1/jobs/{id}/result.h5:
    get:
      summary: Download the HDF5 result file (api/result_format.md); HEAD and a single byte range work
      parameters:
        - {name: Range, in: header, schema: {type: string, example: bytes=0-1023}}
        - {name: If-None-Match, in: header, schema: {type: string}}
      responses:
        default: {$ref: "#/components/responses/Error"}
        "200": {description: 'application/x-hdf5, with Accept-Ranges: bytes, ETag and Last-Modified'}
        "206": {description: 'The requested range, with Content-Range: bytes first-last/size'}
        "304": {description: If-None-Match matched the ETag}
        "404":
          description: 'No such job'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "409":
          description: 'No result yet'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "416":
          description: 'Unsatisfiable or malformed range (several ranges are refused); Content-Range: bytes */size'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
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
                preset: {type: string, description: 'base collapse preset (D1, D2, S1, S2, S1-loose, S1-dense, D1-loose)'}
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
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: 'dry run: {valid, request, jobs: [{aspect_ratio, seed, l0, h0, spec_hash, estimate}], warnings}; or, for a replayed Idempotency-Key, {id, jobs: [ids], replayed: true}'
          content:
            application/json:
              schema:
                oneOf:
                  - type: object
                    additionalProperties: false
                    required: [valid, request, jobs]
                    properties:
                      valid: {const: true}
                      request: {$ref: "#/components/schemas/SweepRequest"}
                      warnings: {$ref: "#/components/schemas/FieldIssues"}
                      jobs:
                        type: array
                        items:
                          type: object
                          additionalProperties: false
                          required: [aspect_ratio, seed, l0, h0, spec_hash, estimate]
                          properties:
                            aspect_ratio: {type: number}
                            seed: {type: integer}
                            l0: {type: number}
                            h0: {type: number}
                            spec_hash: {$ref: "#/components/schemas/SpecHash"}
                            estimate: {$ref: "#/components/schemas/Preflight"}
                  - type: object
                    additionalProperties: false
                    required: [id, jobs, replayed]
                    properties:
                      id: {$ref: "#/components/schemas/SweepId"}
                      jobs: {type: array, items: {$ref: "#/components/schemas/JobId"}}
                      replayed: {const: true}
        "201":
          description: '{id, jobs: [ids]}'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [id, jobs]
                properties:
                  id: {$ref: "#/components/schemas/SweepId"}
                  jobs: {type: array, minItems: 1, items: {$ref: "#/components/schemas/JobId"}}
        "400":
          description: 'Invalid sweep (every error names the ratio and field), or a malformed Idempotency-Key'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "422":
          description: 'A job this build cannot run, or an Idempotency-Key already used with another request'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "429":
          description: 'The queue cannot take the sweep'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "507":
          description: 'The disk quota (--disk-quota-gb) is used up, or the data directory''s filesystem has less free space than --min-free-mb'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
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
        default: {$ref: "#/components/responses/Error"}
        "200":
          description: '{id, created_at, request, finished, total, table, analysis, jobs}: jobs in their list form'
          content:
            application/json:
              schema:
                type: object
                additionalProperties: false
                required: [id, created_at, request, finished, total, table, analysis, jobs]
                properties:
                  id: {$ref: "#/components/schemas/SweepId"}
                  created_at: {type: number}
                  request: {$ref: "#/components/schemas/SweepRequest"}
                  finished: {type: integer, minimum: 0}
                  total: {type: integer, minimum: 0}
                  jobs: {type: array, items: {$ref: "#/components/schemas/JobSummary"}}
                  analysis: {$ref: "#/components/schemas/SweepAnalysis"}
                  table:
                    type: array
                    items:
                      type: object
                      additionalProperties: false
                      required: [job, aspect_ratio, seed, status, final_runout_over_l0, final_runout_over_h0, final_max_height, T_at_rest,
                                 final_runout_deposit_over_l0, final_runout_x99_over_l0, T_stop, height_over_l0]
                      properties:
                        job: {$ref: "#/components/schemas/JobId"}
                        aspect_ratio: {type: number}
                        seed: {type: integer}
                        status: {$ref: "#/components/schemas/JobStatus"}
                        final_runout_over_l0: {type: [number, "null"]}
                        final_runout_over_h0: {type: [number, "null"]}
                        final_max_height: {type: [number, "null"], description: m}
                        T_at_rest: {type: [number, "null"]}
                        final_runout_deposit_over_l0: {type: [number, "null"], description: connected-deposit front}
                        final_runout_x99_over_l0: {type: [number, "null"], description: 99 % volume front}
                        T_stop: {type: [number, "null"], description: rest criterion met (T)}
                        height_over_l0: {type: [number, "null"], description: H_inf / L0}
        "400":
          description: 'Not a sweep id, or a break outside (0, 50] (errors name the field)'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
        "404":
          description: 'No such sweep'
          content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
components:
  responses:
    Error:
      description: 'Any other error named at the top: 401 for a missing or wrong token, and the answers any route can give (400, 413, 415, 431, 501, 503, 507)'
      content: {application/json: {schema: {$ref: "#/components/schemas/Error"}}}
  schemas:
    SweepAnalysis:
      description: 'Power-law fits y = lambda a^alpha of a sweep (api/include/grainflow/api/sweep_fit.hpp)'
      type: object
      required: [law, runs, runs_with_T_stop, quantities, references]
      properties:
        law: {type: string}
        runs: {type: integer, minimum: 0}
        runs_with_T_stop: {type: integer, minimum: 0}
        quantities:
          type: object
          required: [runout_over_l0, height_over_l0, T_stop]
          additionalProperties: {$ref: "#/components/schemas/SweepQuantityFit"}
        references: {type: array, items: {type: object}}
    SweepQuantityFit:
      type: object
      required: [points, fit]
      properties:
        points:
          type: array
          items:
            type: object
            required: [aspect_ratio, runs, mean]
            properties:
              aspect_ratio: {type: number}
              runs: {type: integer, minimum: 1}
              mean: {type: number}
              sd: {type: number}
              ci95: {type: number}
        fit:
          type: object
          required: [break_rule, break, segments]
          properties:
            break_rule: {type: string}
            break: {type: [number, "null"]}
            left_out: {type: integer, minimum: 0}
            segments: {type: array, items: {type: object}}
    Error:
      description: 'An error answer: the message, and for an invalid spec or sweep every field error'
      type: object
      required: [error]
      additionalProperties: false
      properties:
        error: {type: string, minLength: 1}
        errors: {$ref: "#/components/schemas/FieldIssues"}
        warnings: {$ref: "#/components/schemas/FieldIssues"}
    FieldIssues:
      type: array
      items:
        type: object
        additionalProperties: false
        required: [field, message]
        properties:
          field: {type: string, description: 'the parameter path, e.g. column.l0'}
          message: {type: string, minLength: 1}
    JobId: {type: string, pattern: "^j[0-9]{6,}-[0-9a-f]{8}$"}
    SweepId: {type: string, pattern: "^s[0-9]{6,}-[0-9a-f]{8}$"}
    SpecHash: {type: string, pattern: "^[0-9a-f]{64}$"}
    JobStatus: {type: string, enum: [queued, running, succeeded, failed, cancelled]}
    Preflight:
      description: 'The estimate of a spec, and whether this build can run it (run::preflight)'
      type: object
      allOf: [{$ref: "#/components/schemas/Estimate"}]
      required: [runnable, unsupported]
    Estimate:
      description: 'The cost of a spec (api::estimate): counts, steps, bytes'
      type: object
      required: [grains, dem_steps, cfd_steps, end_time_s, memory_bytes, output_bytes, series_rows, snapshots,
                 solves_fluid, aspect_ratio]
      properties:
        grains: {type: integer, minimum: 0}
        dem_steps: {type: integer, minimum: 0}
        cfd_steps: {type: integer, minimum: 0}
        cells: {type: array, items: {type: integer, minimum: 0}, minItems: 3, maxItems: 3}
        cell_count: {type: integer, minimum: 0}
        end_time_s: {type: number, description: s}
        memory_bytes: {type: number, minimum: 0}
        output_bytes: {type: number, minimum: 0}
        series_rows: {type: integer, minimum: 0}
        snapshots: {type: integer, minimum: 0}
        runnable: {type: boolean}
        unsupported: {type: array, items: {type: string}}
        solves_fluid: {type: boolean}
        aspect_ratio: {type: number}
        ranks: {type: integer, minimum: 1, description: numerics.ranks}
        ghost_width_m: {type: number, minimum: 0, description: 'd_max + skin: the DEM ghost layer of a box on ranks'}
        memory_per_rank_bytes:
          type: number
          minimum: 0
          description: 'memory of rank 0 of a run on ranks, the most of any rank (its share of the grains at 3 KiB each, every grain once more for the gathers, the whole fluid grid of a dam break); memory_bytes when ranks = 1'
        particle_steps: {type: number, minimum: 0, description: 'grains x dem_steps'}
        projected_cores: {type: integer, minimum: 1, description: 'numerics.ranks x numerics.threads (threads 0 counts as 1)'}
        projected_imbalance:
          type: number
          minimum: 1
          description: 'the work imbalance of the ranks (max / mean over their boxes) that projected_wall_s takes, fitted to measured collapses (docs/scaling.md): a dry run, its boxes cut per slab, 1 + 0.033 ranks / sqrt(grains); a run with water or air, on the fluid grid''s brick of boxes, 1 + 0.0196 (ranks / 16)^0.62; 1 on one rank'
        projected_wall_s:
          type: [number, "null"]
          minimum: 0
          description: 'the collapse to end_time on projected_cores, from the measured rates of docs/scaling.md (an upper bound when the run stops at rest); null for the settling grain and the dam break'
    Progress:
      type: [object, "null"]
      properties:
        phase: {type: string, description: 'packing, collapse, writing'}
        fraction: {type: number, minimum: 0, maximum: 1, description: 'of the phase (packing: of its estimated steps)'}
        t: {type: number, description: s}
        T: {type: number}
        wall_s: {type: number}
        eta_s: {type: number, description: 's left in the phase; 0 when unknown'}
        particle_steps_per_s: {type: number, description: 'the DEM rate of the phase so far (packing: placed grains x steps / the packing''s wall time)'}
        packing:
          type: [object, "null"]
          description: the packing phase only
          properties:
            stage: {type: string, enum: [fill, restore, quench], description: 'the quench: each grain moving against its force stopped every 10 steps, for a column of 100 000 grains or more that the restore does not settle within 4000 steps'}
            grains: {type: integer, description: grains placed}
            steps: {type: integer}
            kinetic_ratio: {type: number, description: 'settling kinetic energy KE / (N m g d)'}
            kinetic_tolerance: {type: number, description: 'the stage ends below this'}
            fast_grains: {type: [integer, "null"], minimum: 0, description: 'the restore and the quench: grains at the speed threshold (5e-4 m/s) or faster now; null in the fill'}
            fast_grains_allowed: {type: [integer, "null"], minimum: 0, description: 'the restore ends with at most this many fast grains (floor(1e-5 grains)); null in the fill'}
            steps_left: {type: [integer, "null"], description: 'extrapolated from the decay of ln KE; null when unknown'}
        ranks:
          type: [object, "null"]
          description: 'a run on MPI ranks only (numerics.ranks > 1); migrations, imbalance and worst_imbalance for grains on ranks (a collapse), not for the fluid boxes of a dam break'
          properties:
            ranks: {type: integer, minimum: 2}
            rank_grid: {type: array, items: {type: integer, minimum: 1}, minItems: 2, maxItems: 2, description: '[boxes along x, boxes along y]'}
            migrations: {type: integer, minimum: 0}
            imbalance: {type: number, minimum: 1, description: 'max / mean work of the ranks over the period ending at the last migration'}
            worst_imbalance: {type: number, minimum: 1, description: 'the largest imbalance so far'}
    JobFields:
      description: The fields of a job in every form
      type: object
      required: [id, status, spec_hash, preset, resolution, aspect_ratio, submerged, sweep_id, created_at,
                 started_at, finished_at, progress, summary, error, cancel_requested, attempts]
      properties:
        id: {$ref: "#/components/schemas/JobId"}
        status: {$ref: "#/components/schemas/JobStatus"}
        spec_hash: {$ref: "#/components/schemas/SpecHash"}
        preset: {type: string}
        resolution: {type: string}
        aspect_ratio: {type: number}
        submerged: {type: boolean}
        sweep_id: {oneOf: [{$ref: "#/components/schemas/SweepId"}, {type: "null"}]}
        created_at: {type: number, description: Unix seconds}
        started_at: {type: [number, "null"], description: Unix seconds}
        finished_at: {type: [number, "null"], description: Unix seconds}
        progress: {$ref: "#/components/schemas/Progress"}
        summary:
          description: The run's outcome when it has finished (final runout, height, T at rest, wall times)
          type: [object, "null"]
          properties:
            status: {type: string}
            grains: {type: integer}
            final_T: {type: number}
            final_runout_over_l0: {type: [number, "null"]}
            final_runout_over_h0: {type: [number, "null"]}
            T_at_rest: {type: [number, "null"]}
            wall_time_s: {type: number}
            warnings: {type: array}
        error: {type: [string, "null"]}
        cancel_requested: {type: boolean}
        attempts: {type: integer, minimum: 0}
    JobSummary:
      description: A job in its list form (no spec), as in lists, sweeps and events
      type: object
      allOf: [{$ref: "#/components/schemas/JobFields"}]
      unevaluatedProperties: false
    Job:
      description: 'One job with its spec (and, from GET /api/v1/jobs/{id}, its pre-flight estimate)'
      type: object
      allOf: [{$ref: "#/components/schemas/JobFields"}]
      required: [spec]
      properties:
        spec: {$ref: "job.schema.json"}
        preflight: {$ref: "#/components/schemas/Preflight"}
      unevaluatedProperties: false
    SweepRequest:
      description: The sweep request as the daemon stored it, defaults filled in
      type: object
      required: [preset, aspect_ratios, keep, seeds]
      properties:
        preset: {type: string}
        resolution: {type: string}
        set: {type: [object, "null"]}
        aspect_ratios: {type: array, items: {type: number}}
        keep: {type: string, enum: [volume, l0]}
        seeds: {type: integer, minimum: 1}
