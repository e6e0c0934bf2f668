"""Exceptions raised by grainflow.Client. Each carries the HTTP status and the daemon's JSON answer."""


class GrainflowError(Exception):
    """An error answer of grainflowd (or no answer at all).

    status:  the HTTP status (None when the daemon was not reached)
    message: the daemon's "error" text
    errors:  the daemon's field errors, a list of {"field": ..., "message": ...} (empty when it gave none)
    body:    the whole JSON answer (a dict), or None
    """

    def __init__(self, message, status=None, errors=None, body=None):
        self.message = message
        self.status = status
        self.errors = list(errors or [])
        self.body = body
        text = message
        if self.errors:
            text += "".join(f"\n  {e.get('field', '')}: {e.get('message', '')}" for e in self.errors)
        super().__init__(text if status is None else f"HTTP {status}: {text}")

    @property
    def fields(self):
        """The fields named by the field errors, in order."""
        return [e.get("field") for e in self.errors]


class InvalidRequest(GrainflowError):
    """400 or 422: an invalid spec, sweep or query (field errors in .errors), or one this build cannot run."""


class AuthError(GrainflowError):
    """401: a wrong or missing token."""


class NotFound(GrainflowError):
    """404: no such job or sweep."""


class Conflict(GrainflowError):
    """409: the job has no result yet, or has already finished (cancel)."""


class ServerError(GrainflowError):
    """5xx, 413, 415, 429 and other answers: the request was not done (429, 503, 507 say "not now")."""


class Unreachable(GrainflowError):
    """The daemon could not be reached (connection refused, timeout)."""


class JobFailed(GrainflowError):
    """wait(): the job failed (or, with cancelled_ok=False, was cancelled). .job holds its last state."""

    def __init__(self, message, job):
        super().__init__(message, body=job)
        self.job = job


class WaitTimeout(GrainflowError):
    """wait(): the job did not finish in time. .job holds its last state."""

    def __init__(self, message, job):
        super().__init__(message, body=job)
        self.job = job


def error_for(status, body, fallback):
    """The exception for an HTTP error answer."""
    message = fallback
    errors = []
    if isinstance(body, dict):
        message = str(body.get("error", fallback))
        errors = body.get("errors") or []
    if status in (400, 422):
        cls = InvalidRequest
    elif status == 401:
        cls = AuthError
    elif status == 404:
        cls = NotFound
    elif status == 409:
        cls = Conflict
    else:
        cls = ServerError
    return cls(message, status=status, errors=errors, body=body if isinstance(body, dict) else None)
