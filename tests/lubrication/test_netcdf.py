"""Solution.to_xarray / solution.nc: labelled arrays that round-trip through netCDF unchanged."""
import json

import numpy as np
import pytest
import xarray as xr

from lubrication.cli import main
from lubrication.model import SheetModel
from lubrication.options import SolverOptions
from lubrication.solution import Solution, TerminalEvent


def _solution():
    rng = np.random.default_rng(3)
    t, x, xc = np.array([0.0, 0.5, 1.25]), np.linspace(0.2, 0.8, 7), np.linspace(0.0, 1.0, 11)
    return Solution(t=t, x=x, h=rng.random((3, 7)), xc=xc, c=rng.random((3, 11)), status="touchdown",
                    message="sheet reached h~ = 0.05", method="ida",
                    stats={"steps": 12, "nfev": 3_000_000_000, "flag": True, "note": None,
                           "per_output": [1, 2, 3], "options": {"method": "ida", "rtol": 1e-7}},
                    event=TerminalEvent("touchdown", 1.25, 0.41, 0.049),
                    variables={"p": rng.random((3, 7)), "r": rng.random(5)})


def test_dataset_labels_and_attributes():
    sol = _solution()
    model = SheetModel(Ra=2.5)
    ds = sol.to_xarray(model=model, scene="synthetic")
    assert ds["h"].dims == ("t", "x") and ds["c"].dims == ("t", "xc") and ds["p"].dims == ("t", "x")
    assert ds["r"].dims == ("r_dim0",)
    assert np.array_equal(ds["h"].values, sol.h) and np.array_equal(ds["xc"].values, sol.xc)
    a = ds.attrs
    assert (a["status"], a["method"], a["scene"]) == ("touchdown", "ida", "synthetic")
    assert (a["event_name"], a["event_time"], a["event_position"]) == ("touchdown", 1.25, 0.41)
    assert a["stats_steps"] == 12 and a["stats_flag"] == 1 and a["stats_note"] == "null"
    assert a["stats_nfev"] == 3e9 and isinstance(a["stats_nfev"], float)   # beyond netCDF3's int32
    assert json.loads(a["stats_per_output"]) == [1, 2, 3]
    assert a["solver_rtol"] == 1e-7 and a["solver_method"] == "ida"      # from stats["options"]
    assert a["model_Ra"] == 2.5 and json.loads(a["model_patches"]) == [{"start": 0.3, "end": 0.7}]
    opts = SolverOptions(rtol=1e-9)
    assert sol.to_xarray(solver=opts).attrs["solver_rtol"] == 1e-9        # the options given win


def test_netcdf_round_trip_is_exact(tmp_path):
    sol = _solution()
    p = sol.to_netcdf(tmp_path / "s.nc", model=SheetModel(), solver=SolverOptions())
    with xr.open_dataset(p, engine="scipy") as ds:
        for k in ("t", "x", "xc", "h", "c", "p", "r"):
            assert np.array_equal(ds[k].values, getattr(sol, k) if hasattr(sol, k) else sol.variables[k])
        assert ds.attrs == sol.to_xarray(SheetModel(), SolverOptions()).attrs
    assert [q.name for q in tmp_path.iterdir()] == ["s.nc"]               # no temporary file left


def test_cli_format_netcdf_writes_both(tmp_path):
    assert main(["run", "fig6", "--set", "t_end=0.004", "--out", str(tmp_path / "a"), "--no-progress",
                 "--format", "netcdf"]) == 0
    npz = np.load(tmp_path / "a" / "solution.npz")
    meta = json.loads((tmp_path / "a" / "meta.json").read_text())
    with xr.open_dataset(tmp_path / "a" / "solution.nc", engine="scipy") as ds:
        for k in ("t", "x", "h", "xc", "c"):
            assert np.array_equal(ds[k].values, npz[k]), k
        assert ds["h"].shape == (2, npz["x"].size)
        assert ds.attrs["scene"] == "fig6" and ds.attrs["status"] == meta["status"] == "completed"
        assert ds.attrs["model_B"] == meta["model"]["B"] and ds.attrs["solver_rtol"] == meta["solver"]["rtol"]
        assert ds.attrs["n_chamber"] == meta["n_chamber"]


def test_cli_default_is_npz_only(tmp_path):
    assert main(["run", "fig6", "--set", "t_end=0.004", "--out", str(tmp_path), "--no-progress"]) == 0
    assert (tmp_path / "solution.npz").exists() and not (tmp_path / "solution.nc").exists()
    with pytest.raises(SystemExit):
        main(["run", "fig6", "--format", "hdf"])
