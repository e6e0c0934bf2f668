"""The response check of conftest.py (openapi_check.py) refuses answers that do not match api/openapi.yaml,
and the answers of the client's tests were all checked (this file runs after test_client.py)."""
import json

import pytest

from openapi_check import OpenApiMismatch

JOB = {"id": "j000001-0123abcd", "status": "queued", "spec_hash": "a" * 64, "preset": "D1", "resolution": "tiny",
       "aspect_ratio": 0.5, "submerged": False, "sweep_id": None, "created_at": 1.0, "started_at": None,
       "finished_at": None, "progress": None, "summary": None, "error": None, "cancel_requested": False,
       "attempts": 0}


def listing(*jobs):
    return {"jobs": list(jobs), "total": len(jobs), "limit": 50, "offset": 0}


def test_a_matching_answer_passes(openapi_checker):
    openapi_checker.validate("GET", "/api/v1/jobs", 200, listing(JOB))


@pytest.mark.parametrize("change", [
    {"status": "exploded"},          # not a job status
    {"id": "job-1"},                 # not a job id
    {"undocumented_field": 1},       # a field the file does not describe
    {"attempts": "one"},             # wrong type
])
def test_a_wrong_job_is_refused(openapi_checker, change):
    with pytest.raises(OpenApiMismatch):
        openapi_checker.validate("GET", "/api/v1/jobs", 200, listing(dict(JOB, **change)))


def test_a_missing_field_is_refused(openapi_checker):
    job = dict(JOB)
    del job["spec_hash"]
    with pytest.raises(OpenApiMismatch):
        openapi_checker.validate("GET", "/api/v1/jobs", 200, listing(job))


def test_an_error_without_message_is_refused(openapi_checker):
    with pytest.raises(OpenApiMismatch):
        openapi_checker.validate("GET", "/api/v1/jobs/{id}", 404, {"errors": []})


def test_an_undocumented_status_or_path_is_refused(openapi_checker):
    body = json.dumps({"status": "ok"}).encode()
    with pytest.raises(OpenApiMismatch):
        openapi_checker.check_response("GET", "/healthz", 418, "application/json", body)
    with pytest.raises(OpenApiMismatch):
        openapi_checker.check_response("GET", "/api/v1/nothing", 200, "application/json", body)


def test_the_live_answers_covered_the_api(openapi_checker):
    checked = {(m, t) for m, t, _ in openapi_checker.checked}
    expected = {("GET", "/healthz"), ("POST", "/api/v1/jobs"), ("GET", "/api/v1/jobs"),
                ("GET", "/api/v1/jobs/{id}"), ("POST", "/api/v1/jobs/{id}/cancel"),
                ("GET", "/api/v1/jobs/{id}/series"), ("GET", "/api/v1/jobs/{id}/profiles"),
                ("GET", "/api/v1/jobs/{id}/snapshots"), ("POST", "/api/v1/sweeps"), ("GET", "/api/v1/sweeps/{id}")}
    if not checked:
        pytest.skip("run with test_client.py (the live answers are collected there)")
    assert expected <= checked, sorted(expected - checked)
    statuses = {s for _, _, s in openapi_checker.checked}
    assert {200, 201, 202, 400, 401, 404, 409} <= statuses, sorted(statuses)
