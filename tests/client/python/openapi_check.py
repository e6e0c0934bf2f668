"""Checks grainflowd's answers against the response schemas of api/openapi.yaml (JSON Schema 2020-12, the
dialect of OpenAPI 3.1) with python3-jsonschema. A JSON answer whose route and status have no schema in the
file is an error too, so that the file cannot fall behind what the daemon sends."""
import json
import os
import re
import urllib.parse

import jsonschema
import yaml


class OpenApiMismatch(AssertionError):
    pass


class OpenApiChecker:
    def __init__(self, path):
        self.path = os.path.abspath(path)
        with open(self.path, encoding="utf-8") as f:
            self.doc = yaml.safe_load(f)
        with open(os.path.join(os.path.dirname(self.path), "job.schema.json"), encoding="utf-8") as f:
            job_schema = json.load(f)
        base = "file://" + self.path
        # "job.schema.json" in the OpenAPI file resolves next to it; the job schema's own $id is an alias.
        store = {urllib.parse.urljoin(base, "job.schema.json"): job_schema, job_schema.get("$id", ""): job_schema}
        self.resolver = jsonschema.RefResolver(base, self.doc, store=store)
        self.routes = []  # (regex, template)
        for template in self.doc["paths"]:
            pattern = "^" + re.sub(r"\\\{[^}]+\\\}", "[^/]+", re.escape(template)) + "$"
            self.routes.append((re.compile(pattern), template))
        self.checked = []  # (method, template, status) of every answer checked

    def template_of(self, path):
        path = path.split("?", 1)[0]
        matches = [t for rx, t in self.routes if rx.match(path)]
        # a literal segment wins over a parameter (/api/v1/jobs/{id}/cancel before /api/v1/jobs/{id})
        matches.sort(key=lambda t: t.count("{"))
        return matches[0] if matches else None

    def schema_for(self, method, template, status):
        op = self.doc["paths"][template].get(method.lower())
        if op is None:
            raise OpenApiMismatch(f"{method} {template} is not in {self.path}")
        responses = op.get("responses", {})
        response = responses.get(str(status)) or responses.get(f"{str(status)[0]}XX") or responses.get("default")
        if response is None:
            raise OpenApiMismatch(f"{method} {template} answered {status}, which {self.path} does not list")
        if "$ref" in response:
            _, response = self.resolver.resolve(response["$ref"])
        content = response.get("content", {}).get("application/json")
        if content is None or "schema" not in content:
            raise OpenApiMismatch(f"{method} {template} {status} answered JSON without a schema in {self.path}")
        return content["schema"]

    def validate(self, method, template, status, body):
        schema = self.schema_for(method, template, status)
        validator = jsonschema.Draft202012Validator(schema, resolver=self.resolver)
        errors = sorted(validator.iter_errors(body), key=lambda e: list(e.path))
        if errors:
            lines = [f"  at /{'/'.join(str(p) for p in e.path)}: {e.message[:300]}" for e in errors[:10]]
            raise OpenApiMismatch(f"{method} {template} {status}: the answer does not match {self.path}:\n"
                                  + "\n".join(lines))
        self.checked.append((method, template, status))

    def check_response(self, method, path, status, content_type, payload):
        """grainflow.Client.on_response: every JSON answer must match its schema."""
        if "application/json" not in content_type:
            return
        template = self.template_of(path)
        if template is None:
            raise OpenApiMismatch(f"{method} {path}: no such path in {self.path}")
        self.validate(method, template, status, json.loads(payload.decode("utf-8")))
