"""The 3D curves of a validation pair, kept for the figures (paper_figs draws Figs 6 and 8's right
column from them): RESULTS/validation/profiles_<pair>.npz."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["save_profiles", "load_profiles"]


def save_profiles(path: Path, info: dict, curves: list, flow: dict | None = None) -> Path:
    """The 3D curves of validation.compare.compare_pair, one row per time, and the flow in the
    plane y = L/2 at the last time (validation.extract.flow_plane) as flow_* arrays."""
    from chemomorph.config import dumps
    from chemomorph.io import savez_atomic

    arrays = {"t_tilde": np.array([cv["t"] for cv in curves]),
              "time_s": np.array([r["time_s_3d"] for r in info["times"]]),
              "x_chamber": np.asarray(curves[0]["tri_c"][0]),
              "c_tilde": np.array([cv["tri_c"][1] for cv in curves]),
              "x_sheet": np.array([cv["tri_h"][0] for cv in curves]),
              "h_minus_1": np.array([cv["tri_h"][1] for cv in curves])}
    if all("tri_dh" in cv for cv in curves):
        arrays["h_chem"] = np.array([cv["tri_dh"][1] for cv in curves])
    for k, v in (flow or {}).items():
        arrays[f"flow_{k}"] = np.asarray(v)
    if flow:
        arrays["C0"] = np.array(float(info["C0"]))
        arrays["h0_over_H"] = np.array(float(info["h0_3d_lu"]) / len(flow["z"]))   # the sheet's initial height
    meta = {k: info[k] for k in ("pair", "scene_3d", "tau_s", "time_scale", "C0", "c_ini_3d", "h0_3d_lu",
                                 "dt_3d_s", "sets_3d", "sets_3d_passive", "wall_3d_s") if k in info}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    savez_atomic(path, meta=np.array(dumps(meta)), **arrays)
    return Path(path)


def load_profiles(path: Path) -> tuple[dict, str]:
    """(arrays, one-line description of the 3D run) from a profiles file."""
    with np.load(path) as z:
        d = {k: z[k] for k in z.files if k != "meta"}
        meta = json.loads(str(z["meta"])) if "meta" in z.files else {}
    desc = (f"3D lattice-Boltzmann (fullsim) scene {meta.get('scene_3d', '?')}, "
            f"tau = {meta.get('tau_s', float('nan')):.4g} s, C0 = {meta.get('C0', float('nan')):.4g} mol/m^3, "
            f"dt = {meta.get('dt_3d_s', float('nan')):.3g} s, sets {' '.join(meta.get('sets_3d', []))}; "
            f"{Path(path).as_posix()}")
    return d, desc
