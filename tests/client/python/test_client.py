"""grainflow (client/python) against a live grainflowd: a tiny D1 sweep end to end, the list filters, the
errors with the daemon's field errors, cancel, fetch and open_result. Every JSON answer the client receives
is checked against api/openapi.yaml (conftest.py, openapi_check.py)."""
import os
import socket
import subprocess
import sys

import numpy as np
import pytest

import grainflow
from conftest import END_T, RATIOS


def test_healthz_needs_no_token_and_the_api_needs_it(daemon, client, openapi_checker):
    anonymous = grainflow.Client(daemon.url, token=None)
    anonymous.on_response = openapi_checker.check_response
    assert anonymous.healthz() == {"status": "ok"}
    with pytest.raises(grainflow.AuthError) as e:
        anonymous.list()
    assert e.value.status == 401
    wrong = grainflow.Client(daemon.url, token="x" * 32)
    with pytest.raises(grainflow.AuthError):
        wrong.status("j000001-00000000")


def test_unreachable_daemon_is_an_exception():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # a port nothing listens on
    c = grainflow.Client(f"http://127.0.0.1:{port}", timeout=2)
    with pytest.raises(grainflow.Unreachable):
        c.healthz()


def test_invalid_spec_raises_with_the_daemons_field_errors(client):
    with pytest.raises(grainflow.InvalidRequest) as e:
        client.submit(preset="D1", resolution="tiny", set={"column.l0": -1.0, "grains.friction": "much"})
    err = e.value
    assert err.status == 400
    assert "column.l0" in err.fields and "grains.friction" in err.fields, err.errors
    assert all(x["message"] for x in err.errors)
    assert "column.l0" in str(err)


def test_invalid_sweep_names_the_field(client):
    with pytest.raises(grainflow.InvalidRequest) as e:
        client.sweep("D1", [0.5, -1.0], resolution="tiny")
    assert e.value.status == 400
    assert e.value.message


def test_schema_and_presets_come_from_the_daemon(client):
    schema = client.schema()
    assert "column" in schema["properties"]
    names = {p["name"] for p in client.presets()}
    assert {"D1", "D2", "S1", "S2"} <= names


def test_dry_run_validates_and_costs_without_queueing(client):
    before = client.list()["total"]
    answer = client.submit(preset="D1", resolution="tiny", set={"numerics.end_T": 0.5}, dry_run=True)
    assert answer["valid"] is True
    assert answer["spec"]["numerics"]["end_T"] == 0.5
    assert len(answer["spec_hash"]) == 64
    assert client.list()["total"] == before


def test_unknown_job_is_not_found(client):
    with pytest.raises(grainflow.NotFound):
        client.status("j999999-0123abcd")
    with pytest.raises(grainflow.InvalidRequest):
        client.status("not-a-job")


def test_tiny_sweep_end_to_end(client, tiny_sweep):
    created, final, seconds = tiny_sweep
    print(f"tiny sweep of {len(RATIOS)} jobs finished in {seconds:.1f} s")
    assert len(created["jobs"]) == len(RATIOS)
    assert final["id"] == created["id"]
    assert final["finished"] == final["total"] == len(RATIOS)
    assert sorted(j["status"] for j in final["jobs"]) == ["succeeded"] * len(RATIOS)
    assert sorted(j["aspect_ratio"] for j in final["jobs"]) == pytest.approx(RATIOS, rel=1e-6)
    assert len(final["table"]) == len(RATIOS)
    for job_id in created["jobs"]:
        job = client.status(job_id)
        assert job["status"] == "succeeded"
        assert job["sweep_id"] == created["id"]
        assert job["spec"]["numerics"]["end_T"] == END_T
        s = client.series(job_id)
        assert isinstance(s["T"], np.ndarray) and s["T"].ndim == 1 and len(s["T"]) >= 2
        assert s.units["t"] == "s" and s.units["front_x"] == "m" and s.units["runout_over_l0"] == "1"
        assert s["T"][0] == pytest.approx(0.0, abs=1e-9) and s["T"][-1] == pytest.approx(END_T, abs=0.11)
        assert all(len(v) == len(s["T"]) for v in s.values())
        assert np.all(np.diff(s["t"]) > 0)
        assert s["runout_over_l0"][-1] > s["runout_over_l0"][0]  # the column has started to collapse
        p = client.profiles(job_id)
        assert p["h"].shape == (len(p["T"]), len(p["x"])) and p["eta"] is None


def test_list_filters_as_the_cli(client, tiny_sweep):
    created, _, _ = tiny_sweep
    mine = client.list(sweep=created["id"])
    assert mine["total"] == len(RATIOS) and {j["id"] for j in mine["jobs"]} == set(created["jobs"])
    assert "spec" not in mine["jobs"][0]  # the list form
    small = client.list(sweep=created["id"], max_aspect_ratio=0.75)
    assert [j["aspect_ratio"] for j in small["jobs"]] == pytest.approx([0.5])
    big = client.list(sweep=created["id"], min_aspect_ratio=0.75, status="succeeded", preset="D1",
                      submerged=False)
    assert [j["aspect_ratio"] for j in big["jobs"]] == pytest.approx([1.0])
    assert client.list(sweep=created["id"], submerged=True)["total"] == 0
    assert client.list(sweep=created["id"], status="failed")["total"] == 0
    page = client.list(sweep=created["id"], limit=1, offset=1)
    assert page["limit"] == 1 and page["offset"] == 1 and len(page["jobs"]) == 1
    assert page["jobs"][0]["id"] != client.list(sweep=created["id"], limit=1)["jobs"][0]["id"]
    assert client.list(created_after=2e9)["total"] == 0
    with pytest.raises(grainflow.InvalidRequest) as e:
        client.list(limit=0)
    assert "limit" in e.value.message


def test_resubmitting_a_finished_spec_reuses_its_job(client, tiny_sweep):
    created, final, _ = tiny_sweep
    job = client.status(created["jobs"][0])
    again = client.submit(spec=job["spec"])
    assert again["id"] == job["id"] and again.get("reused") is True


def test_fetch_and_open_result_agree_with_the_daemon(client, tiny_sweep, tmp_path):
    created, _, _ = tiny_sweep
    job_id = created["jobs"][0]
    path = client.fetch(job_id, tmp_path / "r.h5")
    assert os.path.exists(path) and not os.path.exists(str(path) + ".partial")
    with pytest.raises(FileExistsError):
        client.fetch(job_id, path)
    client.fetch(job_id, path, force=True)
    served = client.series(job_id)
    with grainflow.open_result(path) as r:
        assert r.status == "succeeded"
        assert r.spec["numerics"]["end_T"] == END_T
        assert len(r.attrs["spec_hash"]) == 64
        assert set(served) <= set(r.series)
        for name, values in served.items():
            np.testing.assert_allclose(r.series[name], values, rtol=1e-9, atol=1e-12, err_msg=name)
            assert r.series.units[name] == served.units[name]
        assert r.profiles["h"].shape == (len(r.profiles["T"]), len(r.profiles["x"]))
        assert r.profiles_units["x"] == "m"
        listed = client.snapshots(job_id)
        assert [s.index for s in r.snapshots] == [s["index"] for s in listed]
        for snap, meta in zip(r.snapshots, listed):
            assert snap.T == pytest.approx(meta["T"]) and snap.t == pytest.approx(meta["t"])
            n = meta["grains"]
            assert snap.particles["position"].shape == (n, 3)
            assert snap.particles["radius"].shape == (n,) and snap.units["radius"] == "m"
            assert snap.fields["solid_fraction"].ndim == 3
            phi = snap.fields["solid_fraction"]
            assert 0.0 <= phi.min() and phi.max() < 1.0 and phi.max() > 0.3
            view = client.snapshot(job_id, snap.index)
            np.testing.assert_allclose(view["x"], snap.particles["position"][:, 0], atol=1e-6)
            np.testing.assert_array_equal(view["color"], snap.particles["strip"])
            assert view["water_level"] is None
        with pytest.raises(grainflow.NotFound):
            client.snapshot(job_id, len(listed))


def test_cancel_a_queued_job_and_wait_reports_it(client, tiny_sweep):
    # after the sweep, so that the workers are free; a long end_T and ?force=1 make a fresh job
    job = client.submit(preset="D1", resolution="tiny", set={"numerics.end_T": 3.9}, force=True)
    cancelled = client.cancel(job["id"])
    assert cancelled["id"] == job["id"]
    with pytest.raises(grainflow.JobFailed) as e:
        client.wait(job["id"], timeout=60, poll_interval=0.2, progress=False)
    assert e.value.job["status"] == "cancelled"
    final = client.wait(job["id"], timeout=5, check=False, progress=False)
    assert final["status"] == "cancelled"
    with pytest.raises(grainflow.Conflict):
        client.cancel(job["id"])


def test_wait_draws_a_progress_bar_when_asked(client, tiny_sweep, capsys):
    created, _, _ = tiny_sweep
    client.wait(created["jobs"][0], progress=True)
    err = capsys.readouterr().err
    assert "[" + "#" * 30 + "]" in err and "100.0%" in err and "succeeded" in err


def test_wait_times_out(client):
    job = client.submit(preset="D1", resolution="tiny", set={"numerics.end_T": 3.8}, force=True)
    try:
        with pytest.raises(grainflow.WaitTimeout):
            client.wait(job["id"], timeout=0.3, poll_interval=0.1, progress=False)
    finally:
        client.cancel(job["id"])


def test_sweep_plot_example_writes_its_figure(daemon, tiny_sweep, tmp_path):
    created, _, _ = tiny_sweep
    example = os.path.join(os.path.dirname(grainflow.__file__), "..", "examples", "sweep_plots.py")
    out = tmp_path / "sweep.png"
    env = dict(os.environ, GRAINFLOW_TOKEN=daemon.token, MPLBACKEND="Agg")
    run = subprocess.run([sys.executable, example, created["id"], "--server", daemon.url, "--out", str(out)],
                         env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    assert out.stat().st_size > 10000
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
