"""The scene table [lift]: a prescribed upward force under the sheet's centre, without chemistry.

    [lift]
    weights = 1.0      # the force's total, in units of the sheet's whole weight (N V (rho_s - rho0) g)
    sigma_dx = 3.0     # Gaussian width (dx)
    above_dx = 6.0     # its centre: this far above the sheet's initial plane, over the sheet's centre

A fixed body force density f_z(x) = S G(x) on the fluid, G a Gaussian normalised on the lattice
(sum over the cells = 1) and S = weights x the sheet's weight, so the total force is exactly S.
It separates the sheet's mechanics (weight, floor contact, bending) from the chemistry: the
flow it drives lifts the sheet's middle as the chemical plumes do, at a strength one chooses
(fullsim.tools.branches steps it up and down).  Needs a [sheet] with excess_density > 0.
"""
import numpy as np

from .sections import Section
from .units import SetupError, check_number

KEYS = {"weights": 0.0, "sigma_dx": 3.0, "above_dx": 6.0}


def _check(table):
    check_number("lift", "weights", table["weights"], lo=0, unit="sheet weights")
    check_number("lift", "sigma_dx", table["sigma_dx"], lo=0, lo_open=True, unit="dx")
    check_number("lift", "above_dx", table["above_dx"], unit="dx above the sheet's initial plane")


def _sheet_lattice(cfg):
    from .scene import build_units
    from .sheet.section import _spec
    from .sheet.spec import to_lattice

    if "sheet" not in cfg:
        raise SetupError("[lift] needs a [sheet]: its strength is given in sheet weights")
    spec = _spec(cfg["sheet"])
    lat = to_lattice(spec, build_units(cfg), tuple(int(n) for n in cfg["domain"]["shape"]))
    return spec, lat


def prepare(cfg):
    _check(cfg["lift"])
    spec, lat = _sheet_lattice(cfg)
    if lat.weight <= 0.0 and cfg["lift"]["weights"] > 0:
        raise SetupError(f"[lift] weights = {cfg['lift']['weights']!r} needs a sheet with weight: "
                         f"[sheet] excess_density = {spec.excess_density!r} must be > 0")


def gaussian_field(shape, centre, sigma, total):
    """(3, nx, ny, nz) force density, z component total x the lattice-normalised Gaussian at centre."""
    axes = [np.arange(n) + 0.5 for n in shape]
    g = [np.exp(-0.5 * ((a - c) / sigma) ** 2) for a, c in zip(axes, centre)]
    G = g[0][:, None, None] * g[1][None, :, None] * g[2][None, None, :]
    F = np.zeros((3,) + tuple(shape))
    F[2] = total * G / G.sum()
    return F


def attach(sim, table, ctx):
    spec, lat = _sheet_lattice(ctx.config)
    n = spec.nodes[0] * spec.nodes[1]
    b0 = lat.b0
    centre = (lat.origin[0] + 0.5 * (spec.nodes[0] - 1) * b0, lat.origin[1] + 0.5 * (spec.nodes[1] - 1) * b0,
              lat.origin[2] + float(table["above_dx"]))
    total = float(table["weights"]) * n * lat.weight
    if total > 0.0:
        sim.force_field = gaussian_field(sim.shape, centre, float(table["sigma_dx"]), total).astype(sim.dtype)


SCENE_SECTION = Section("lift", KEYS, prepare=prepare, attach=attach)
