"""The ``bondsim`` command end to end: each subcommand runs as a subprocess in a
temporary folder (``python -m bondsim.cli ...``) and is checked against the
in-process API.  Bad input must give a one-line message and a non-zero exit
code, never a traceback.

Runtime: one drop test (two-stage strut, ideal gas) in a subprocess and one in
process, two LaTeX exports; the quasi-static rig and the full EOS study are not
run here (minutes) — the study is covered by ``--help`` and a check of its
table/figure writer on stub results.
"""

from __future__ import annotations

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bondsim.models import SCHEMA, drop_test, load_strut
from flapper import flapper_design

NO_FP_FRICTION = ["--set", "friction.floating_piston.stiction=0", "--set", "friction.floating_piston.coulomb=0"]
CHANNELS = ["stroke", "stroke_rate", "force", "p_primary", "p_secondary", "T_primary", "T_secondary"]


def bondsim(*args, cwd, timeout=300):
    """Run ``python -m bondsim.cli ARGS`` in ``cwd``; returns the CompletedProcess."""
    return subprocess.run(
        [sys.executable, "-m", "bondsim.cli", *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    # columns by channel name; a header may carry the unit: "stroke [m]"
    return header, {name.split(" [")[0]: data[:, i] for i, name in enumerate(header)}


# --------------------------------------------------------------------------- info


def test_info_lists_every_parameter_with_its_unit_and_the_equation_count(tmp_path):
    run = bondsim("info", "naval_two_stage", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    out = run.stdout
    assert "naval_two_stage" in out and "TwoStageStrut" in out
    lines = {line.split()[0]: line for line in out.splitlines()[1:] if line.strip()}
    for key, (unit, rule, _) in SCHEMA.items():
        assert key in lines, f"{key} missing from bondsim info"
        if rule != "str":
            assert f"[{unit}]" in lines[key], lines[key]
    assert "2.5e+06" in lines["primary.pressure"] or "2500000" in lines["primary.pressure"]
    count = [line for line in out.splitlines() if "flat equations" in line]
    assert len(count) == 1
    n_eq, n_var = (int(w) for w in count[0].replace(",", " ").split() if w.isdigit())
    assert n_eq == n_var > 50


# ------------------------------------------------------------------------ simulate


@pytest.fixture(scope="module")
def drop_run(tmp_path_factory):
    """``bondsim simulate --rig drop`` (ideal gas, floating-piston friction off) once for the module."""
    cwd = tmp_path_factory.mktemp("simulate")
    run = bondsim(
        "simulate", "naval_two_stage", "--rig", "drop", "--eos", "ideal", *NO_FP_FRICTION, "--out", "out", cwd=cwd
    )
    return cwd, run


def test_simulate_drop_writes_csv_with_channels_and_png(drop_run):
    cwd, run = drop_run
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    csv_path, png_path = cwd / "out" / "drop.csv", cwd / "out" / "drop.png"
    assert csv_path.is_file() and png_path.is_file()
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png_path.stat().st_size > 10_000
    header, cols = read_csv(csv_path)
    assert header[0] == "t"
    names = [h.split(" [")[0] for h in header[1:]]  # a column may carry its unit: "force [N]"
    assert names == CHANNELS
    t = cols["t"]
    assert len(t) > 100 and np.all(np.diff(t) >= 0) and t[-1] == pytest.approx(0.6)
    for name in cols:
        assert np.all(np.isfinite(cols[name])), name
    assert header[1:] == [
        "stroke [m]",
        "stroke_rate [m/s]",
        "force [N]",
        "p_primary [Pa]",
        "p_secondary [Pa]",
        "T_primary [K]",
        "T_secondary [K]",
    ]
    assert "max_stroke" in run.stdout


def test_simulate_drop_max_stroke_equals_in_process_drop_test(drop_run):
    cwd, run = drop_run
    assert run.returncode == 0, run.stderr
    header, cols = read_csv(cwd / "out" / "drop.csv")
    ov = {"friction.floating_piston.stiction": 0.0, "friction.floating_piston.coulomb": 0.0}
    res = drop_test(load_strut("naval_two_stage", eos="ideal", overrides=ov))
    assert np.max(cols["stroke"]) == pytest.approx(res.info["max_stroke"], rel=1e-6)
    assert 0.3 < res.info["max_stroke"] < 0.45  # within the 0.45 m stroke
    force = cols["force"]
    assert np.max(force) == pytest.approx(res.info["max_force"], rel=1e-6)


# --------------------------------------------------------------------------- latex


@pytest.mark.parametrize("flat", [False, True], ids=["reduced", "flat"])
def test_latex_writes_a_document_that_compiles(tmp_path, flat):
    args = ["latex", "naval_two_stage", "--eos", "pr", "-o", "strut.tex"] + (["--flat"] if flat else [])
    run = bondsim(*args, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    tex = (tmp_path / "strut.tex").read_text()
    assert tex.lstrip().startswith("\\documentclass") and "\\begin{document}" in tex and "\\end{document}" in tex
    assert "primary" in tex and "secondary" in tex
    if flat:  # the flattened equations, component by component
        assert "flattened equations" in tex and "Component \\texttt{strut.primary}" in tex
    else:  # the reduced system: states, sorted evaluation sequence
        assert "reduced system" in tex and "States" in tex
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex not installed")
    pdf = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "strut.tex"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert pdf.returncode == 0, pdf.stdout[-3000:]
    assert (tmp_path / "strut.pdf").stat().st_size > 1000


def test_latex_pdf_documents_the_strut_alone_as_the_api_does(tmp_path):
    """--pdf compiles; the document is the API's for the strut on its own, titled by the
    parameter set's name, with no hidden rig (no ground, rod or load component)."""
    from bondsim.latex.document import document_of

    run = bondsim("latex", "naval_two_stage", "--eos", "pr", "-o", "strut.tex", "--pdf", cwd=tmp_path)
    if shutil.which("pdflatex") is None:
        assert run.returncode == 2 and "pdflatex not found on PATH" in run.stderr
    else:
        assert run.returncode == 0, run.stderr
        assert (tmp_path / "strut.pdf").stat().st_size > 10000 and "wrote strut.pdf" in run.stdout
    tex = (tmp_path / "strut.tex").read_text()
    assert tex == document_of(load_strut("naval_two_stage", eos="pr"), title="naval_two_stage")
    assert r"\title{Model naval\_two\_stage: reduced system}" in tex
    for hidden in ("ground", "rod", "load"):
        assert rf"\texttt{{{hidden}}}" not in tex


def test_latex_pdf_without_pdflatex_says_so(tmp_path):
    import os

    env_path = os.pathsep.join(p for p in os.environ["PATH"].split(os.pathsep) if not (Path(p) / "pdflatex").exists())
    run = subprocess.run(
        [sys.executable, "-m", "bondsim.cli", "latex", "naval_two_stage", "--flat", "-o", "s.tex", "--pdf"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PATH": env_path},
    )
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "pdflatex not found on PATH; wrote s.tex but no PDF" in run.stderr
    assert (tmp_path / "s.tex").exists() and not (tmp_path / "s.pdf").exists()


# -------------------------------------------------------------------- bad arguments


@pytest.mark.parametrize(
    "args,message",
    [
        (["info", "no_such_strut"], "no strut parameter file 'no_such_strut'"),
        (["simulate", "no_such_strut"], "no strut parameter file"),
        (["simulate", "naval_two_stage", "--set", "geometry.strok=0.4"], "unknown key 'geometry.strok'"),
        (["simulate", "naval_two_stage", "--set", "geometry.stroke"], "--set expects KEY=VALUE"),
        (["simulate", "naval_two_stage", "--set", "=0.4"], "--set expects KEY=VALUE"),
        (["simulate", "naval_two_stage", "--set", "geometry.stroke=long"], "geometry.stroke must be a number"),
        (["simulate", "naval_two_stage", "--set", "geometry.stroke=-1"], "unphysical"),
        (["simulate", "naval_two_stage", "--rig", "wind-tunnel"], "invalid choice: 'wind-tunnel'"),
        (["simulate", "naval_two_stage", "--eos", "steam"], "unknown equation of state 'steam'"),
        (["latex", "naval_two_stage", "--eos", "steam"], "unknown equation of state 'steam'"),
        (["study", "nonsense"], "invalid choice: 'nonsense'"),
        (["sweep", "naval_two_stage", "--vary", "primary.pressure=2e6:3e6"], "expected LO:HI:N"),
        (["sweep", "naval_two_stage", "--vary", "geometry.strok=1:2:2"], "unknown key 'geometry.strok'"),
        (["sweep", "naval_two_stage", "--vary", "rig.speed=1,2"], "the drop rig has no argument 'speed'"),
        (["sweep-plot", "missing.parquet", "--x", "a", "--y", "b"], "no sweep table 'missing.parquet'"),
        (["fit", "naval_two_stage", "--data", "m.csv", "--free", "primary.pressure=1"], "expected LO:HI"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        ([], "required"),
    ],
    ids=lambda v: "_".join(v) if isinstance(v, list) else None,
)
def test_bad_arguments_give_a_clear_message_and_nonzero_exit(tmp_path, args, message):
    run = bondsim(*args, cwd=tmp_path)
    assert run.returncode != 0
    assert "Traceback" not in run.stderr, run.stderr
    assert message in run.stderr, run.stderr
    assert not (tmp_path / "bondsim-out").exists()  # nothing written on failure


def test_bad_files_give_a_clear_message_and_nonzero_exit(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("[geometry]\nstroke = = 0.45\n")
    run = bondsim("info", broken, cwd=tmp_path)
    assert run.returncode != 0 and "Traceback" not in run.stderr
    assert "invalid TOML" in run.stderr
    missing = tmp_path / "missing.toml"
    from bondsim.models.params import DATA

    missing.write_text((DATA / "naval_two_stage.toml").read_text().replace("travel = 0.20", ""))
    run = bondsim("info", missing, cwd=tmp_path)
    assert run.returncode != 0 and "Traceback" not in run.stderr
    assert "missing key 'floating_piston.travel'" in run.stderr
    run = bondsim("info", tmp_path / "does_not_exist.toml", cwd=tmp_path)
    assert run.returncode != 0 and "Traceback" not in run.stderr
    assert "no strut parameter file" in run.stderr


def test_unwritable_output_gives_a_message_not_a_traceback(tmp_path):
    (tmp_path / "a_file").write_text("")
    run = bondsim("latex", "naval_two_stage", "--eos", "ideal", "-o", "a_file/strut.tex", cwd=tmp_path)
    assert run.returncode != 0
    assert "Traceback" not in run.stderr, run.stderr
    assert "bondsim: error:" in run.stderr and "a_file" in run.stderr


# ---------------------------------------------------------------------------- help


@pytest.mark.parametrize(
    "sub",
    [[], ["study"], ["simulate"], ["latex"], ["info"], ["sweep"], ["sweep-plot"], ["fit"]],
    ids=lambda s: s[0] if s else "top",
)
def test_help(tmp_path, sub):
    run = bondsim(*sub, "--help", cwd=tmp_path, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("usage: bondsim")
    expected = {
        "": ["study", "simulate", "latex", "info", "sweep", "sweep-plot", "fit"],
        "study": ["eos", "servicing", "--out"],
        "sweep": ["--vary", "--lhs", "--seed", "--dask", "--out", "--workers", "--set"],
        "sweep-plot": ["--x", "--y", "--hue", "--output"],
        "fit": ["--rig", "--data", "--free", "--set", "quasi_static"],
        "simulate": ["--rig", "--eos", "--set", "--out", "quasi-static", "drop"],
        "latex": ["--flat", "--output", "--eos"],
        "info": ["--eos"],
    }[sub[0] if sub else ""]
    for word in expected:
        assert word in run.stdout


# --------------------------------------------------------------------------- study


def test_study_writes_table_and_figures_from_stub_results(tmp_path, monkeypatch):
    """run_study's table and figures on a reduced EOS list, with the three rigs
    replaced by cheap stubs (the real study takes minutes; see benchmarks/eos_study.py)."""
    from bondsim.models import study

    from bondsim.result import Result

    def fake(kind):
        def rig(strut, **kwargs):
            stiff = 1.0 if "ideal" in type(strut.primary.eos).__name__.lower() else 1.1
            t = np.linspace(0.0, 0.6, 61)
            x = 0.44 * np.sin(np.pi * t / 1.2)
            series = {
                "stroke": x,
                "stroke_rate": np.gradient(x, t),
                "force": stiff * 1e6 * x,
                "p_primary": stiff * 1e7 * x + 2.5e6,
                "p_secondary": stiff * 1e7 * x + 15e6,
                "T_primary": 293.15 + 100 * x,
                "T_secondary": 293.15 + 50 * x,
            }
            res = Result(t, series)
            res.info.update(
                max_stroke=float(x.max()), max_force=float(stiff * 1e6 * x.max()), efficiency=0.8, t_max_stroke=0.6
            )
            return res

        return rig

    for kind in ("quasi_static_test", "dynamic_test", "drop_test"):
        monkeypatch.setattr(study, kind, fake(kind))
    eos_list = (("ideal", "Ideal gas"), ("span", "Span et al. (reference)"))
    # workers=1: the pool's forked worker inherits the monkeypatched rigs
    rows = study.run_study(tmp_path, eos_list=eos_list, progress=lambda msg: None, quasi_duration=1.0, workers=1)
    assert [r["eos"] for r in rows] == ["Ideal gas", "Span et al. (reference)"]
    with open(tmp_path / "eos_deviation.csv", newline="") as fh:  # every column against the reference row
        dev = list(csv.DictReader(fh))
    assert [d["eos"] for d in dev] == ["Ideal gas", "Span et al. (reference)"]
    assert float(dev[0]["drop max force vs ref [%]"]) == pytest.approx(100 * (1.0 / 1.1 - 1), rel=1e-9)
    assert float(dev[0]["efficiency vs ref [%]"]) == pytest.approx(0.0, abs=1e-12)  # both stubs give 0.8
    assert all(float(v) == 0.0 for k, v in dev[1].items() if k != "eos")
    for name in (
        "fig4_force_stroke.png",
        "fig6_stroke.png",
        "fig7_stroke_rate.png",
        "drop_test.png",
        "eos_table.csv",
        "eos_table.md",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    assert study.STUDY_OVERRIDES == {}  # the study runs the shipped parameters, friction included


def test_study_deviations_by_hand_including_a_zero_reference():
    """A rigid ground's tyre energy is 0 for every EOS: its deviation is 0, not a division by zero."""
    from bondsim.models.study import deviations

    rows = [
        {"eos": "a", "F [kN]": 110.0, "tyre [kJ]": 0.0, "heat [kJ]": 1.0, "x [m]": "failed"},
        {"eos": "ref", "F [kN]": 100.0, "tyre [kJ]": 0.0, "heat [kJ]": 0.0, "x [m]": 0.4},
    ]
    first, ref = deviations(rows, rows[-1])
    assert first["F vs ref [%]"] == pytest.approx(10.0)
    assert first["tyre vs ref [%]"] == 0.0 and first["heat vs ref [%]"] == "n/a" and first["x vs ref [%]"] == "failed"
    assert ref["F vs ref [%]"] == 0.0 and ref["tyre vs ref [%]"] == 0.0


def test_run_study_on_two_eos_with_a_short_quasi_static_ramp(tmp_path):
    """The real study pipeline on a reduced list (ideal gas, Peng-Robinson; 10 s
    quasi-static ramp): measured 17 s alone, 33 s under load, on 2 cores (full study: 5-7 min)."""
    from bondsim.models.study import run_study

    eos_list = (("ideal", "Ideal gas"), ("pr", "Peng-Robinson"))
    log: list[str] = []
    # (the naval strut's former flapper design, whose pure oil the rebound pulls: tests/models/flapper.py)
    strut = flapper_design("naval_two_stage", tmp_path)
    rows = run_study(tmp_path, strut=strut, eos_list=eos_list, progress=log.append, quasi_duration=10.0)
    # the pure oil's rebound suction (-4 MPa in the naval drop) is in the study's log, named, not lost in a worker
    notes = [m.strip() for m in log if m.startswith("    ")]
    assert any(m.startswith("CavitationWarning: strut: the oil pressure strut.lower.p fell to -") for m in notes), log
    ideal, pr = rows
    first, second, end = (k for k in ideal if k.startswith("F_qs"))  # the strut's checkpoints (study.checkpoints)
    for name in (
        "fig4_force_stroke.png",
        "fig6_stroke.png",
        "fig7_stroke_rate.png",
        "drop_test.png",
        "eos_table.csv",
        "eos_table.md",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    # the ideal gas is the softer spring in the second stage: more stroke, less force and pressure
    assert ideal["drop max stroke [m]"] > pr["drop max stroke [m]"]
    assert ideal[end] < pr[end]
    assert ideal["drop max force [kN]"] < pr["drop max force [kN]"]
    assert ideal["dyn max stroke [m]"] > pr["dyn max stroke [m]"]
    for row in rows:  # inside the 0.45 m stroke; the 10 s ramp reaches 0.44 m
        assert 0.3 < row["drop max stroke [m]"] < 0.45
        assert row[first] < row[second] < row[end]
    assert not (tmp_path / "eos_deviation.csv").exists()  # no Span reference in the list


# --------------------------------------------------------------- sweep, fit, servicing

SHORT_DROP = ["--set", "rig.duration=0.15", "--set", "rig.output=150"]


def test_sweep_writes_parquet_rows_equal_to_direct_calls_and_plots(tmp_path):
    import pandas as pd

    args = ["sweep", "naval_two_stage", "--rig", "drop", "--eos", "ideal", "--vary", "primary.pressure=2e6:3e6:3"]
    run = bondsim(*args, *SHORT_DROP, "--workers", "2", "--out", "s.parquet", "--quiet", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    table = pd.read_parquet(tmp_path / "s.parquet")
    assert sorted(table["primary.pressure"]) == [2e6, 2.5e6, 3e6] and (table["status"] == "ok").all()
    row = table[table["primary.pressure"] == 3e6].iloc[0]
    res = drop_test(
        load_strut("naval_two_stage", eos="ideal", overrides={"primary.pressure": 3e6}), duration=0.15, output=150
    )
    assert row["max_stroke"] == pytest.approx(res.info["max_stroke"], rel=1e-12)
    plot = bondsim(
        "sweep-plot", "s.parquet", "--x", "primary.pressure", "--y", "max_stroke", "-o", "f.png", cwd=tmp_path
    )
    assert plot.returncode == 0, plot.stderr
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_interrupted_keeps_finished_rows_and_a_rerun_completes_them(tmp_path):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) during a 40-run Latin hypercube."""
    import os
    import signal
    import time

    import pandas as pd

    args = [sys.executable, "-m", "bondsim.cli", "sweep", "naval_two_stage", "--eos", "ideal", "--lhs", "40"]
    args += ["--vary", "rig.sink_speed=3:7", *SHORT_DROP, "--workers", "2", "--out", "s.parquet", "--quiet"]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 240
    while not (tmp_path / "s.parquet").exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    kept = pd.read_parquet(tmp_path / "s.parquet")
    assert proc.returncode == 130, err.decode()[-2000:]
    assert "Traceback" not in err.decode()
    assert 1 <= len(kept) < 40 and (kept["status"] == "ok").all()
    rerun = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    done = pd.read_parquet(tmp_path / "s.parquet")
    assert len(done) == 40 and done["run_id"].is_unique
    merged = done.set_index("run_id").loc[kept["run_id"]]
    assert merged["seconds"].tolist() == kept["seconds"].tolist()  # the kept rows were not run again


def test_fit_recovers_a_discharge_coefficient_from_a_measured_csv(tmp_path):
    truth = load_strut("naval_two_stage", eos="ideal", overrides={"orifice.discharge_coefficient": 0.72})
    res = drop_test(truth, duration=0.15, output=150)
    _, first = np.unique(res.t, return_index=True)  # event instants appear twice: keep one sample each
    # an instrument samples on its own clock, not at the model's events: at an event instant (the velocity reversal at
    # the maximum stroke, where the main seal's force steps by 6 kN) the fitted curve's interpolation gives the other
    # side of the step
    first = first[~np.isin(res.t[first], [event.time for event in res.events])]
    t, force = res.t[first][::3], res["force"][first][::3]
    with open(tmp_path / "measured.csv", "w") as fh:
        fh.write("t,force\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, force, strict=True)))
    args = ["fit", "naval_two_stage", "--rig", "drop", "--eos", "ideal", "--data", "measured.csv", *SHORT_DROP]
    run = bondsim(*args, "--free", "orifice.discharge_coefficient=0.5:0.95", "--out", "fit", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    line = next(x for x in run.stdout.splitlines() if "orifice.discharge_coefficient =" in x)
    assert float(line.split("=")[1].split("±")[0]) == pytest.approx(0.72, rel=0.01)
    assert (tmp_path / "fit" / "fit.png").stat().st_size > 10_000
    header, cols = read_csv(tmp_path / "fit" / "fitted.csv")
    assert header == ["t", "force"] and np.allclose(cols["force"], force, rtol=0.0, atol=0.01 * force.max())


def test_study_servicing_writes_chart_and_table(tmp_path):
    run = bondsim("study", "servicing", "--out", "serv", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "serv" / "servicing.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header, _ = read_csv_text(tmp_path / "serv" / "servicing.csv")
    assert header[:4] == ["eos", "ambient_temperature", "charge_pressure", "load"]


def read_csv_text(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]
