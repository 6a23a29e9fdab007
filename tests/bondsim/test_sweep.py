"""bondsim.sweep: every row equals a direct call of the rig with the same inputs (to
1e-12 relative), on a local pool, in process and on a Dask LocalCluster; Latin
hypercubes are Latin and seeded; failures are recorded; a rerun resumes.

Runtime: short drop tests (0.15 s simulated) of the two-stage strut, ideal gas
mostly; 2 workers.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from bondsim.models import drop_test, load_strut
from bondsim.models.rigs import CavitationWarning

from bondsim.errors import ParameterError
from bondsim.sweep import design, latin_hypercube, sweep

STRUT = "naval_two_stage"
SHORT = {"rig.duration": 0.15, "rig.output": 150}
METRICS = ("max_stroke", "max_force", "load_factor", "efficiency", "energy_in", "strut_work")


def direct(row, keys):
    """The drop test called directly with the row's inputs."""
    eos = row.get("eos", "ideal")
    overrides = {k: row[k] for k in keys if k != "eos" and not k.startswith("rig.")}
    rig_args = {k[4:]: row[k] for k in keys if k.startswith("rig.")}
    rig_args["output"] = int(rig_args["output"])
    return drop_test(load_strut(STRUT, eos=eos, overrides=overrides), **rig_args)


def assert_rows_equal_direct_calls(table, keys):
    assert (table["status"] == "ok").all(), table["error"].tolist()
    for _, row in table.iterrows():
        res = direct(row, keys)
        for name in METRICS:
            assert row[name] == pytest.approx(res.info[name], rel=1e-12, abs=0.0), (name, dict(row))


def test_grid_on_two_workers_equals_direct_calls():
    """A full factorial over a derived key (the precharge fixes the gas mass) and a key
    baked into the equations (the oil bulk modulus: compiled per value)."""
    grid = {"primary.pressure": [2.0e6, 3.0e6], "oil.bulk_modulus": [1.2e9, 1.8e9]}
    table = sweep(STRUT, "drop", grid=grid, fixed={"eos": "ideal", **SHORT}, workers=2, progress=False)
    assert len(table) == 4
    assert [tuple(r) for r in table[list(grid)].to_numpy()] == [
        (p, b) for p in grid["primary.pressure"] for b in grid["oil.bulk_modulus"]
    ]
    assert_rows_equal_direct_calls(table, [*grid, "eos", *SHORT])
    # the inputs matter: a higher precharge gives less stroke, everything else equal
    low, high = (table[table["primary.pressure"] == p]["max_stroke"].to_numpy() for p in (2.0e6, 3.0e6))
    assert np.all(high < low)


def test_eos_and_rig_arguments_in_process():
    grid = {"eos": ["ideal", "pr"], "rig.sink_speed": [4.0, 6.0], "orifice.area_compressed": [2.5e-4]}
    table = sweep(STRUT, "drop", grid=grid, fixed=SHORT, workers=1, progress=False)
    assert table["eos"].tolist() == ["ideal", "ideal", "pr", "pr"]
    assert_rows_equal_direct_calls(table, [*grid, *SHORT])
    # kinetic energy in grows with the square of the sink speed
    slow, fast = table[table["eos"] == "pr"]["energy_in"].to_numpy()
    assert fast / slow == pytest.approx((6.0 / 4.0) ** 2, rel=1e-12)


def test_a_value_that_removes_a_component_is_compiled_as_its_own_structure():
    """Floating-piston friction zero: no friction component, no events (another structure)."""
    grid = {"friction.floating_piston.stiction": [0.0, 2000.0]}
    fixed = {"eos": "ideal", "friction.floating_piston.coulomb": 0.0, **SHORT}
    table = sweep(STRUT, "drop", grid=grid, fixed=fixed, workers=1, progress=False)
    assert_rows_equal_direct_calls(table, [*grid, *fixed])


def test_failed_runs_are_recorded_and_the_others_finish(tmp_path):
    grid = {"primary.pressure": [2.5e6, -1.0, 3.0e6]}
    table = sweep(STRUT, "drop", grid=grid, fixed={"eos": "ideal", **SHORT}, workers=2, progress=False)
    assert table["status"].tolist() == ["ok", "failed", "ok"]
    assert "ParameterError" in table["error"][1] and "primary.pressure" in table["error"][1]
    assert pd.isna(table["error"][0]) and np.isnan(table["max_stroke"][1])
    assert np.isfinite(table["max_stroke"][[0, 2]]).all()


def test_rows_are_written_to_parquet_and_a_rerun_skips_them(tmp_path):
    out = tmp_path / "sweep.parquet"
    fixed = {"eos": "ideal", **SHORT}
    first = sweep(STRUT, "drop", grid={"rig.sink_speed": [4.0, 5.0]}, fixed=fixed, workers=1, out=out, progress=False)
    on_disk = pd.read_parquet(out)
    assert sorted(on_disk["run_id"]) == sorted(first["run_id"])
    again = sweep(
        STRUT, "drop", grid={"rig.sink_speed": [4.0, 5.0, 6.0]}, fixed=fixed, workers=1, out=out, progress=False
    )
    assert again["rig.sink_speed"].tolist() == [4.0, 5.0, 6.0]
    # the first two rows were read back, not run again: their timings are the recorded ones
    assert again["seconds"][:2].tolist() == first["seconds"].tolist()
    assert len(pd.read_parquet(out)) == 3
    assert_rows_equal_direct_calls(again, ["rig.sink_speed", *fixed])


def test_latin_hypercube_is_latin_seeded_and_inside_the_ranges():
    ranges = {"primary.pressure": (2e6, 3e6), "orifice.area_compressed": (1e-4, 3e-4)}
    points = latin_hypercube(ranges, 20, seed=7)
    assert points == latin_hypercube(ranges, 20, seed=7)
    assert points != latin_hypercube(ranges, 20, seed=8)
    for key, (lo, hi) in ranges.items():
        x = np.array([p[key] for p in points])
        assert np.all((x >= lo) & (x <= hi))
        strata = np.floor((x - lo) / (hi - lo) * 20).astype(int)
        assert sorted(strata) == list(range(20)), key  # one sample in each of the 20 strata


def test_design_crosses_the_grid_with_the_hypercube():
    points = design({"eos": ["ideal", "pr"]}, {"primary.pressure": (2e6, 3e6)}, samples=3, seed=1)
    assert [p["eos"] for p in points] == ["ideal"] * 3 + ["pr"] * 3
    assert [p["primary.pressure"] for p in points[:3]] == [p["primary.pressure"] for p in points[3:]]


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"grid": {"geometry.strok": [0.4]}}, "unknown key 'geometry.strok'"),
        ({"grid": {"rig.speed": [1.0]}}, "the drop rig has no argument 'speed'"),
        ({"ranges": {"primary.pressure": (3e6, 2e6)}, "samples": 4}, "lo < hi"),
        ({"ranges": {"primary.pressure": (2e6, 3e6)}}, "samples="),
        ({"samples": 4}, "needs ranges"),
        ({"grid": {"primary.pressure": []}}, "non-empty list"),
        ({"grid": {"eos": ["pr"]}, "fixed": {"eos": "ideal"}}, "both varied and fixed"),
        ({"rig": "wind_tunnel"}, "unknown rig 'wind_tunnel'"),
    ],
)
def test_bad_designs_are_refused_by_name(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        sweep(STRUT, **{"rig": "drop", **kwargs}, workers=1, progress=False)


def test_dask_local_cluster_gives_the_local_rows():
    distributed = pytest.importorskip("dask.distributed")
    grid = {"orifice.area_compressed": [1.5e-4, 2.5e-4]}
    fixed = {"eos": "ideal", **SHORT}
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_dask = sweep(STRUT, "drop", grid=grid, fixed=fixed, scheduler=client, progress=False)
        by_address = sweep(
            STRUT,
            "drop",
            grid={"rig.sink_speed": [4.0]},
            fixed=fixed,
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    local = sweep(STRUT, "drop", grid=grid, fixed=fixed, workers=1, progress=False)
    for name in METRICS:
        np.testing.assert_allclose(on_dask[name], local[name], rtol=1e-12, atol=0.0)
    assert_rows_equal_direct_calls(by_address, ["rig.sink_speed", *fixed])


def test_a_cavitating_design_says_so_in_its_row():
    """A naval strut whose recoil chamber's refill valve is too small for the drop (5e-5 m² instead of 1e-3 m²): the
    annulus cannot fill as fast as the stroke enlarges it and its pure oil is pulled (about -26 MPa at touchdown): the
    row keeps the rig's CavitationWarning (not printed by the worker) beside min_oil_pressure, which equals a direct
    call.  (The shipped design no longer pulls: its recoil chamber keeps every oil pressure above 2 MPa.)"""
    grid = {"recoil.refill_area": [5e-5]}
    table = sweep(STRUT, "drop", grid=grid, fixed={"eos": "ideal"}, workers=1, progress=False)
    (row,) = [r for _, r in table.iterrows()]
    with pytest.warns(CavitationWarning, match="strut.recoil.p"):  # the direct call prints it
        res = drop_test(load_strut(STRUT, eos="ideal", overrides={"recoil.refill_area": 5e-5}))
    assert row["status"] == "ok" and row["min_oil_pressure"] == res.info["min_oil_pressure"] < -1e6
    assert row["warnings"].startswith("CavitationWarning: strut: the oil pressure strut.recoil.p fell to -")
