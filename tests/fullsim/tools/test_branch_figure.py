"""branch_figure: branches of one parameter in one figure, caption runs beside them."""
import csv

import numpy as np
import pytest

from fullsim.tools import branch_figure

COLS = ["index", "direction", "sheet.rates.CAT", "steady", "minutes", "t_min", "rest_dx", "centre_dx", "midedge_dx",
        "corner_dx", "max_dx", "drift_dx", "label", "lifted_shape", "wall_s", "status", "message", "start"]


def _branch(d, key="sheet.rates.CAT", points=((1e-6, 3.0), (2e-6, 5.0))):
    d.mkdir()
    cols = [key if c == "sheet.rates.CAT" else c for c in COLS]
    with open(d / "branches.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for k, (v, c) in enumerate(points):
            w.writerow({**dict.fromkeys(cols, ""), "index": k, "direction": "up", key: v, "steady": "True",
                        "rest_dx": 3.0, "centre_dx": c, "status": "done"})
    return d


def _run(d, minutes, z_centre):
    d.mkdir()
    n = 4
    pos = np.zeros((n * n, 3))
    pos[:, 2] = 3.0
    z = pos[:, 2].reshape(n, n)
    z[1:3, 1:3] = z_centre
    pos[:, 2] = z.ravel()
    np.savez(d / f"snapshot_{minutes:08.2f}min.npz", positions=pos, nodes=np.array([n, n]), label="dome")


def test_the_figure_reads_the_branches_and_the_runs(tmp_path):
    a, b = _branch(tmp_path / "a"), _branch(tmp_path / "b", points=((3e-6, 7.0),))
    _run(tmp_path / "run", 390.0, 8.25)
    _run(tmp_path / "run2", 30.0, 4.0)
    assert branch_figure.read_branch(a)[0] == "sheet.rates.CAT"
    assert branch_figure.run_centre(tmp_path / "run") == (390.0, 8.25, "dome")
    out = branch_figure.draw([a, b], tmp_path / "f.png", runs=[(tmp_path / "run", 3.6e-6)], at_min=390.0)
    assert out.stat().st_size > 1000


def test_mixed_parameters_and_missing_folders_are_refused(tmp_path):
    a, b = _branch(tmp_path / "a"), _branch(tmp_path / "b", key="sheet.excess_density")
    with pytest.raises(ValueError, match="different parameters"):
        branch_figure.draw([a, b], tmp_path / "f.png")
    with pytest.raises(ValueError, match="no branches.csv"):
        branch_figure.read_branch(tmp_path / "none")
    _run(tmp_path / "run", 30.0, 4.0)
    with pytest.raises(ValueError, match="no snapshot at 390"):
        branch_figure.run_centre(tmp_path / "run", 390.0)
