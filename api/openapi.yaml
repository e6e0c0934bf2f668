openapi: 3.1.0
info:
  title: grainflowd
  version: 0.1.0
  description: >
    The grainflow job service. JSON over HTTP; errors are {"error": message, "errors": [{field, message}]}.
    With a token configured, every route but /healthz needs "Authorization: Bearer <token>".
paths:
  /healthz:
    get:
      summary: Liveness probe (no authentication)
      responses:
        "200": {description: '{"status": "ok"}'}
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
        A spec whose hash already has a succeeded result returns that job (200, "reused": true) unless ?force=1.
      parameters:
        - {name: dry_run, in: query, schema: {type: string, enum: ["1"]}}
        - {name: force, in: query, schema: {type: string, enum: ["1"]}}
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
        "200": {description: 'dry run: {valid, spec, spec_hash, estimate, warnings}; or the reused job'}
        "201": {description: '{id, status, spec_hash, warnings}; Location: /api/v1/jobs/{id}'}
        "400": {description: Invalid JSON or spec; every field error listed}
        "401": {description: Missing or wrong token}
        "413": {description: Body larger than the limit}
        "415": {description: Not application/json}
        "422": {description: A valid spec this build cannot run yet (named in the message)}
        "429": {description: The queue is full}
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
  /api/v1/jobs/{id}/result.h5:
    get:
      summary: Download the HDF5 result file (api/result_format.md)
      responses:
        "200": {description: application/x-hdf5}
        "409": {description: No result yet}
  /api/v1/sweeps:
    post:
      summary: An aspect-ratio sweep, one job per ratio and seed (?dry_run=1 validates and costs it)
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
                      properties: {from: {type: number}, to: {type: number}, count: {type: integer}}
                keep: {type: string, enum: [volume, l0], default: volume}
                seeds: {type: integer, minimum: 1, maximum: 20, default: 1}
      responses:
        "200": {description: 'dry run: {valid, request, jobs: [{aspect_ratio, seed, l0, h0, spec_hash, estimate}]}'}
        "201": {description: '{id, jobs: [ids]}'}
        "400": {description: Invalid sweep; every error names the ratio and field}
        "422": {description: A job this build cannot run}
        "429": {description: The queue cannot take the sweep}
  /api/v1/sweeps/{id}:
    get:
      summary: A sweep's jobs and its summary table (a, seed, final runout over l0 and h0, height, T at rest)
      responses:
        "200": {description: '{id, request, finished, total, table, jobs}'}
        "400": {description: Not a sweep id}
        "404": {description: No such sweep}
