"""Reader of grainflow HDF5 result files (api/result_format.md) with h5py and numpy."""
import json

from .client import Series


class Snapshot:
    """One /snapshots/<k>/ group, read on first access of its arrays.

    index, t [s], T; particles: {"id", "position" (N x 3, m), "velocity" (N x 3, m/s), "radius" (m),
    "strip"}; fields: {"solid_fraction", "solid_fraction_over_phi0", and for submerged runs "alpha_water",
    "velocity" ([nz][ny][nx][3]), "pressure_dynamic"}: arrays [nz][ny][nx] on the CFD grid, x fastest;
    units: {name: unit} for both."""

    def __init__(self, group, index):
        self._group = group
        self.index = index
        self.t = float(group.attrs["t"])
        self.T = float(group.attrs["T"])
        self._particles = None
        self._fields = None
        self.units = {}

    def _read(self, name):
        out = {}
        if name not in self._group:
            return out
        for key, ds in self._group[name].items():
            out[key] = ds[()]
            if "units" in ds.attrs:
                self.units[key if name == "particles" else f"fields/{key}"] = _text(ds.attrs["units"])
        return out

    @property
    def particles(self):
        if self._particles is None:
            self._particles = self._read("particles")
        return self._particles

    @property
    def fields(self):
        if self._fields is None:
            self._fields = self._read("fields")
        return self._fields

    def __repr__(self):
        return f"Snapshot(index={self.index}, t={self.t:g} s, T={self.T:g})"


class Result:
    """An open result file. Use as a context manager or call close().

    attrs:     the root attributes (spec as a dict, spec_hash, status, threads, wall_time_s, ...)
    spec:      the canonical job spec (dict)
    series:    a Series (dict of 1-D numpy arrays with .units)
    profiles:  {"x", "T", "h", "eta" (None for dry runs)} numpy arrays, units in profiles_units
    snapshots: list of Snapshot, in time order (arrays read on access while the file is open)
    """

    def __init__(self, path):
        import h5py
        self.path = str(path)
        self._file = h5py.File(self.path, "r")
        f = self._file
        self.attrs = {k: _value(v) for k, v in f.attrs.items()}
        self.spec = json.loads(self.attrs["spec"]) if "spec" in self.attrs else None
        arrays, units = {}, {}
        if "series" in f:
            for name, ds in f["series"].items():
                arrays[name] = ds[()]
                units[name] = _text(ds.attrs.get("units", ""))
        self.series = Series(arrays, units)
        self.profiles, self.profiles_units = {}, {}
        if "profiles" in f:
            for name, ds in f["profiles"].items():
                self.profiles[name] = ds[()]
                self.profiles_units[name] = _text(ds.attrs.get("units", ""))
        self.profiles.setdefault("eta", None)
        self.snapshots = []
        if "snapshots" in f:
            keys = sorted(f["snapshots"].keys(), key=int)
            self.snapshots = [Snapshot(f["snapshots"][k], int(k)) for k in keys]

    @property
    def status(self):
        return self.attrs.get("status")

    def close(self):
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return (f"Result({self.path!r}, status={self.status!r}, {len(self.series.get('T', []))} series rows, "
                f"{len(self.snapshots)} snapshots)")


def open_result(path):
    """Opens a grainflow result file (HDF5): series, profiles and snapshots as numpy arrays with units."""
    return Result(path)


def _text(v):
    if isinstance(v, bytes):
        return v.decode("utf-8")
    return str(v)


def _value(v):
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if hasattr(v, "item") and getattr(v, "shape", None) == ():
        return v.item()
    return v
