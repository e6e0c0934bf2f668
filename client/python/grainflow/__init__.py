"""grainflow: a Python client of grainflowd and a reader of grainflow result files.

    import grainflow
    c = grainflow.Client("http://127.0.0.1:8080", token=None)
    job = c.submit(preset="D1", resolution="tiny", set={"numerics.end_T": 2})
    c.wait(job["id"])
    s = c.series(job["id"])            # numpy arrays, s.units
    c.fetch(job["id"], "d1.h5")
    r = grainflow.open_result("d1.h5")  # series, profiles, snapshots as numpy arrays with units

The HTTP side uses the standard library only; numpy is needed for series, h5py for open_result.
"""
from .errors import (AuthError, Conflict, GrainflowError, InvalidRequest, JobFailed, NotFound, ServerError,
                     Unreachable, WaitTimeout)
from .client import Client, Series
from .result import Result, Snapshot, open_result

__version__ = "0.1.0"

__all__ = ["Client", "Series", "open_result", "Result", "Snapshot", "GrainflowError", "InvalidRequest",
           "AuthError", "NotFound", "Conflict", "ServerError", "Unreachable", "JobFailed", "WaitTimeout"]
