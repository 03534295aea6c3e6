"""run() on a short smoke cell: interrupted from the progress callback,
resumed to completion, then its products read back with load()."""

import math
import os
from pathlib import Path

import numpy as np
import pytest

import granum

# The smoke cell with short settling stages and a short shear: a few tens of
# seconds on one core. The averaging window is fixed (no steady-state
# detection on so short a shear).
SHORT = {
    "preset": "smoke",
    "name": "short",
    "stages": {"wall_max_time": 20.0, "fill_max_time": 30.0, "shear_time": 60.0},
    "output": {"checkpoint_every": 5.0},
    "cg": {"window_start": 10.0, "sample_every": 1.0, "n_blocks": 8},
}


class Stop(Exception):
    pass


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A finished short run, made by an interrupted run and its resumption."""
    out = tmp_path_factory.mktemp("run") / "short"
    seen = []

    def interrupt_in_shear(p):
        # at the shear's first report (always sent at a stage change): the
        # smoke shear takes about a second, so a later report could come
        # too close to its end for the resumed run to report the shear
        seen.append(p)
        if p["stage"] == "shear":
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        granum.run(SHORT, out=out, progress=interrupt_in_shear)
    assert seen and {"label", "stage", "time", "target", "particles", "eta_s"} <= set(seen[0])
    assert seen[-1]["stage"] == "shear"
    # resumable: the walls and fill are done and checkpointed, the run is not
    assert (out / "checkpoint.bin").is_file() and (out / "stage_fill.bin").is_file()
    assert not (out / "run.json").exists() and not (out / "fields.npz").exists()
    with pytest.raises(FileNotFoundError, match="has not finished"):
        granum.load(out)

    stages = []
    fields = granum.run(out=out, progress=lambda p: stages.append(p["stage"]))
    assert stages and stages[0] == "shear"  # continued, not started again
    assert fields is not None and fields.path == str(out)
    return out, fields


def test_interrupted_run_resumes_to_completion(short_run):
    out, fields = short_run
    summary = fields.summary
    assert summary["resumed"] >= 1
    assert [s["stage"] for s in summary["stages"]] == ["walls", "fill", "shear"]
    assert (out / "metrics.json").is_file() and (out / "done").is_file()
    assert fields.metrics is not None and "s_over_d" in fields.metrics


def test_the_resumed_run_is_bit_identical_to_one_never_stopped(short_run, tmp_path):
    _, resumed = short_run
    straight = granum.run(SHORT, out=tmp_path / "straight", quiet=True)
    assert straight.summary["resumed"] == 0
    assert straight.summary["state_digest"] == resumed.summary["state_digest"]
    for name in ["density", "stress", "velocity_gradient", "skew_stress"]:
        np.testing.assert_array_equal(straight[name], resumed[name], err_msg=name)


def test_load_shapes_errors_and_metadata(short_run):
    out, _ = short_run
    f = granum.load(out)
    nx, nz = f.scenario["cg"]["nx"], f.scenario["cg"]["nz"]
    assert f.shape == (nx, nz) == (17, 17)
    assert f.x.shape == (nx,) and f.z.shape == (nz,) and f.y is None
    assert f.names == granum.FIELD_NAMES
    for name in f.names:
        assert f[name].shape[:2] == (nx, nz)
        assert f[name + "_se"].shape == f[name].shape
    assert f["velocity"].shape == (nx, nz, 3) and f["stress"].shape == (nx, nz, 3, 3)
    for name in ["density", "velocity", "stress", "pressure", "dvy_dx"]:
        assert np.all(np.isfinite(f[name])), name
        assert np.all(np.isfinite(f[name + "_se"])), name
    assert f.meta["coordinates"] == "XZ" and f.meta["n_blocks"] == 8
    assert f.meta["window"] == [10.0, 60.0]
    assert f.scenario["name"] == "short" and f.scenario["stages"]["shear_time"] == 60.0
    assert f.units["stress"]


def test_load_physics(short_run):
    out, _ = short_run
    f = granum.load(out)
    s = f.scenario
    # the density integrates to the mass of the free particles, less what
    # the kernel puts outside the grid's box (beyond the side walls and the floor)
    ly = s["box"]["length"]
    area = (f.x[1] - f.x[0]) * (f.z[1] - f.z[0])
    mass_in_grid = f["density"].sum() * area * ly
    n_free = f.summary["n_free"]  # unit mean mass
    assert 0.7 * n_free < mass_in_grid < 1.02 * n_free
    # a compressed bed: positive pressure and a packing density in its middle
    bed = f.summary["bed_height"]
    ix = np.abs(f.x) < 0.25 * s["box"]["width"]
    iz = (f.z > 0.3 * bed) & (f.z < 0.6 * bed)
    mid = np.ix_(ix, iz)
    assert np.all(f["pressure"][mid] > 0.0)
    phi = f["density"][mid] / s["particles"]["density"]
    assert 0.45 < phi.mean() < 0.7
    # the walls drag the bed: v_y changes sign across the split at x = 0
    vy = f["velocity"][:, :, 1][:, iz].mean(axis=1)
    assert vy[f.x < -2.0].mean() < 0.0 < vy[f.x > 2.0].mean()


def test_full_smoke_preset_run_and_load(tmp_path):
    """The smoke preset as it is (about a minute on one core), or the
    `granum run --preset smoke` directory GRANUM_SMOKE_RUN names."""
    d = os.environ.get("GRANUM_SMOKE_RUN")
    if d:
        f = granum.load(d)
    else:
        f = granum.run("smoke", out=tmp_path / "smoke", quiet=True)
        assert f.path == str(tmp_path / "smoke")
    assert f.scenario["name"] == "smoke" and f.shape == (17, 17)
    for name in f.names:
        assert np.all(np.isfinite(f[name])), name
    assert np.all(np.isfinite(f["pressure_se"])) and np.all(np.isfinite(f["dvy_dx_se"]))
    s_over_d = f.metrics["s_over_d"]
    assert math.isfinite(s_over_d["value"]) and 1.0 < s_over_d["value"] < 10.0
    assert f.metrics["steady"] is not None
    # the window the steady-state detection chose lies in the shear stage
    t0, t1 = f.meta["window"]
    assert 0.0 <= t0 < t1 == f.scenario["stages"]["shear_time"]


def test_load_of_a_directory_without_a_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a finished run"):
        granum.load(tmp_path)
    with pytest.raises(FileNotFoundError, match="no such directory"):
        granum.load(tmp_path / "nothing")


def test_a_raising_callback_stops_the_run_with_its_exception(tmp_path):
    def boom(p):
        raise Stop("from the callback")

    with pytest.raises(Stop, match="from the callback"):
        granum.run(SHORT, out=tmp_path / "r", progress=boom)
    assert (tmp_path / "r" / "scenario.toml").is_file()
    assert not (tmp_path / "r" / "run.json").exists()


def test_ctrl_c_stops_the_run_and_leaves_it_resumable(tmp_path):
    """A real SIGINT to a Python process running granum.run."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "sigint"
    # a shear long enough (several seconds even on a fast machine) to be
    # certainly running when the signal comes
    longer = {**SHORT, "stages": {**SHORT["stages"], "shear_time": 400.0}}
    code = (
        "import granum, signal\n"
        # a child of a background job starts with SIGINT ignored, and Python
        # then installs no KeyboardInterrupt handler: install it
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        f"granum.run({longer!r}, out={str(out)!r})\n"
        "print('finished')\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120.0
        # wait for the fill's end (its stage file), then for the shear's first checkpoint
        while not (out / "stage_fill.bin").is_file() and proc.poll() is None:
            assert time.monotonic() < deadline, "the fill did not end in time"
            time.sleep(0.05)
        time.sleep(0.2)
        assert proc.poll() is None, "the run ended before it could be interrupted"
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
        stopped_in = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0 and "finished" not in stdout
    assert "KeyboardInterrupt" in stderr, stderr
    assert "continues from its last checkpoint" in stderr
    assert stopped_in < 10.0
    assert (out / "checkpoint.bin").is_file() and not (out / "run.json").exists()
    f = granum.run(out=out, quiet=True)
    assert f is not None and f.summary["resumed"] >= 1
