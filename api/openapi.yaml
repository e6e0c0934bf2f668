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
      summary: Validate a job (with ?dry_run=1) and return its canonical spec, hash and pre-flight estimate
      parameters:
        - {name: dry_run, in: query, schema: {type: string, enum: ["1"]}}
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
        "200": {description: '{valid, spec, spec_hash, estimate, warnings}'}
        "400": {description: Invalid JSON or spec; every field error listed}
        "401": {description: Missing or wrong token}
        "413": {description: Body larger than the limit}
        "415": {description: Not application/json}
        "501": {description: Running jobs is not available in this build (only ?dry_run=1)}
