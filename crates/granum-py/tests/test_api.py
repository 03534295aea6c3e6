"""Scenarios, presets, the study's plan, argument checks and the example script."""

import runpy
from pathlib import Path

import numpy as np
import pytest

import granum

ROOT = Path(__file__).resolve().parents[3]


def test_module_surface():
    for name in ["load", "coarse_grain", "TimeAverage", "Fields", "run", "study", "preset", "scenario"]:
        assert getattr(granum, name).__doc__, name
    assert granum.I_TO_P == 0 and granum.CONTACT_TO_P == 1
    assert "density" in granum.FIELD_NAMES and "skew_stress" in granum.FIELD_NAMES
    assert granum.__version__


def test_preset_and_scenario_dicts():
    smoke = granum.preset("smoke")
    assert smoke["box"]["width"] == 10.0 and smoke["cg"]["nx"] == 17
    s = granum.scenario({"preset": "smoke", "stages": {"shear_time": 50.0}, "seed": 7})
    assert s["stages"]["shear_time"] == 50.0 and s["seed"] == 7
    assert s["box"] == smoke["box"]
    assert granum.scenario("smoke") == smoke
    # a full dict (no preset) round-trips
    assert granum.scenario(smoke) == smoke


def test_scenario_errors_carry_the_parsers_diagnostics(tmp_path):
    with pytest.raises(ValueError, match="shear_time"):
        granum.scenario({"preset": "smoke", "stages": {"shear_time": -1.0}})
    with pytest.raises(ValueError, match="unknown preset|preset"):
        granum.scenario({"preset": "huge"})
    with pytest.raises(ValueError, match="None has no TOML form"):
        granum.scenario({"preset": "smoke", "seed": None})
    with pytest.raises(FileNotFoundError, match="not a preset name"):
        granum.scenario("no-such-file.toml")
    f = tmp_path / "s.toml"
    f.write_text("name = 'x'\n")
    with pytest.raises(ValueError):
        granum.scenario(f)


def test_run_argument_checks(tmp_path):
    with pytest.raises(ValueError, match="give a scenario"):
        granum.run()
    with pytest.raises(ValueError, match="holds no run to continue"):
        granum.run(out=tmp_path)
    with pytest.raises(ValueError, match="until="):
        granum.run("smoke", out=tmp_path, until="shear")
    with pytest.raises(ValueError, match="mu: expected an array of shape"):
        granum.run("smoke", out=tmp_path, mu=(0.5, 0.1))


def test_study_plan_and_selection():
    r = granum.study("smoke", dry_run=True)
    assert "A_0" in r["plan"] and len(r["selected"]) >= 3
    r = granum.study("smoke", points=["B_1"], dry_run=True)
    assert r["selected"] == ["ms0.5_mr1_mt0"] or len(r["selected"]) == 1
    with pytest.raises(ValueError, match="points"):
        granum.study("smoke", points=["Z_9"], dry_run=True)
    with pytest.raises(ValueError, match="campaigns"):
        granum.study("smoke", campaigns=["BC"], dry_run=True)
    with pytest.raises(ValueError):
        granum.study("huge", dry_run=True)


def test_study_collect_on_an_empty_study(tmp_path):
    r = granum.study("smoke", out=tmp_path / "s", collect=True, quiet=True)
    assert Path(r["csv"]).is_file() and r["ran"] == [] and r["failed"] == {}
    assert Path(r["report"]).name == "report.html" and Path(r["report"]).is_file()
    assert {row["name"] for row in r["rows"]} >= {"A_0", "B_1"}
    assert all(row["s_over_d"] is None for row in r["rows"])


def test_example_script_runs(tmp_path, capsys):
    mod = runpy.run_path(str(ROOT / "docs" / "examples" / "python_cg.py"))
    mod["main"](str(tmp_path / "f.npz"))
    out = capsys.readouterr().out
    assert "frames in 5 blocks" in out
    data = np.load(tmp_path / "f.npz")
    assert data["pressure"].shape == (20, 16)


def test_study_runs_a_point_in_process_and_resumes_it(tmp_path):
    """One smoke point (about a minute): stopped from the callback in its
    shear stage, then the study run again finishes it and fills its row."""
    out = tmp_path / "study"

    def stop_in_shear(p):
        assert p["label"] == "ms0_mr0_mt0"
        if p["stage"] == "shear" and p["time"] > 20.0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        granum.study("smoke", out=out, points=["A_0"], jobs=1, threads=1, progress=stop_in_shear)
    point = out / "ms0_mr0_mt0"
    assert (point / "params.json").is_file() and (point / "checkpoint.bin").is_file()
    assert not (point / "done").exists() and not (out / ".granum-study.lock").exists()

    r = granum.study("smoke", out=out, points=["A_0"], jobs=1, threads=1, quiet=True)
    assert r["ran"] == [str(point)] and r["failed"] == {}
    rows = {row["name"]: row for row in r["rows"]}
    assert rows["A_0"]["s_over_d"] > 0.0 and rows["B_1"]["s_over_d"] is None
    assert (point / "done").is_file() and Path(r["csv"]).is_file()
    # the figures and report, as the command line's --collect draws them
    html = Path(r["report"]).read_text()
    assert "Findings" in html and "A_0" in html
    figs = {Path(f).name for f in r["figures"]}
    assert {"fig3.png", "fig4.png", "fig5.png"} <= figs, figs
    assert all(Path(f).stat().st_size > 1000 for f in r["figures"])
    assert granum.load(point).summary["resumed"] >= 1
    # nothing left to run
    again = granum.study("smoke", out=out, points=["A_0"], quiet=True)
    assert again["ran"] == []
