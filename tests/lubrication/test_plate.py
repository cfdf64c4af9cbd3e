"""The plate model (lubrication in x and y): its reduction to the 1D solver, its exact Jacobian, the
dispersion relation in 2D with its observed order, and the symmetry of a square layout."""
import numpy as np
import pytest

from lubrication.model import Patch, SheetModel
from lubrication.options import SolverOptions
from lubrication.plate import PlateModel, Rect
from lubrication.plate_discretisation import PlateDiscretisation
from lubrication.plate_solver import solve_plate
from lubrication.solvers import solve

TIGHT = SolverOptions(method="ida", linsolver="sparse", rtol=1e-8, atol=1e-11)
T_OUT = [0.004, 0.008, 0.012]


def _fig6(**kw):
    return SheetModel(patches=(Patch(0.3, 0.7),), **kw)


@pytest.mark.filterwarnings("ignore:Custom sparse Jacobian")
def test_strip_across_the_chamber_is_the_1d_model():
    """A y-uniform layout (sheet and patch across the chamber's width, its side edges on the walls)
    gives the 1D solver's h(x, t) and c(x, t): the discrete equations coincide, so to the solvers'
    tolerance, far below the signal h~ - 1 ~ 1e-3."""
    n = 64
    one = solve(_fig6(), n, T_OUT, TIGHT)
    plate = solve_plate(PlateModel.strip(_fig6(), width=8 / n), n, T_OUT, TIGHT)
    assert one.success and plate.success
    signal = np.abs(one.h[-1] - 1).max()
    assert signal > 5e-4
    np.testing.assert_allclose(plate.h, np.repeat(one.h[:, :, None], plate.y.size, axis=2), rtol=0,
                               atol=1e-6 * signal)
    np.testing.assert_allclose(plate.c, np.repeat(one.c[:, :, None], plate.yc.size, axis=2), rtol=0,
                               atol=1e-6 * np.abs(one.c).max())


@pytest.mark.filterwarnings("ignore:Custom sparse Jacobian")
def test_strip_along_y_is_the_1d_model_too():
    """The strip turned by 90 degrees: the sheet spans the chamber in x (its x-edges on the walls) and
    has free edges in y.  Only the y-operators carry the physics, and h(y) is the 1D h(x)."""
    n = 32
    m1 = _fig6()
    one = solve(m1, n, T_OUT[:1], TIGHT)
    turned = PlateModel(width=1.0, sheet=Rect(0.0, 1.0, m1.sheet_start, m1.sheet_end),
                        patches=(Rect(0.0, 1.0, 0.3, 0.7),))
    plate = solve_plate(turned, n, T_OUT[:1], TIGHT)
    assert plate.success
    signal = np.abs(one.h[-1] - 1).max()
    np.testing.assert_allclose(plate.h[-1], np.repeat(one.h[-1][None, :], plate.x.size, axis=0), rtol=0,
                               atol=1e-6 * signal)


def _random_state(d, rng):
    y = d.initial_state()
    y[d.h_index] += 0.05 * rng.standard_normal(d.n_sheet)
    y[d.c_index] = 0.1 * rng.random(d.n_c)
    y[d.p_index] = rng.standard_normal(d.p_index.size)
    return y


@pytest.mark.parametrize("chamber", ["whole", "edge_closure"])
@pytest.mark.parametrize("contact", [0.0, 1e-3], ids=["no-contact", "contact"])
@pytest.mark.parametrize("sheet", [Rect(0.25, 0.75, 0.25, 0.75), Rect(0.0, 0.75, 0.25, 1.0)],
                         ids=["free-edges", "two-walls"])
def test_jacobian_is_exact(sheet, contact, chamber):
    """The assembled Jacobian against central differences of the residual, at a random state, for free
    edges and for edges on the chamber walls, with and without the floor's contact (its range 0.99 puts
    about half the random heights inside it), with the open chamber and with the edge closure (and the
    network's bending), with a lift; and every nonzero inside the declared pattern."""
    m = PlateModel(Ra=50.0, B=2.1e-4, sheet=sheet, patches=(Rect(0.375, 0.625, 0.375, 0.625),),
                   sheet_buoyancy_over_C0=-0.4,   # the sheet's weight apart from c_ini: its own terms checked
                   contact_strength=contact, contact_range=0.99, chamber=chamber, sheet_weight=0.3,
                   lift=0.7, lift_sigma=0.1, bending="network" if chamber == "edge_closure" else "plate")
    d = PlateDiscretisation(m, 16)
    rng = np.random.default_rng(3)
    y, yp, cj = _random_state(d, rng), rng.standard_normal(d.size), 2.5
    J = d.jacobian(y, cj).toarray()
    fd = np.empty_like(J)
    for k in range(d.size):
        e = 1e-6
        dy = np.zeros(d.size)
        dy[k] = e
        fd[:, k] = (d.residual(y + dy, yp + cj * dy) - d.residual(y - dy, yp - cj * dy)) / (2 * e)
    scale = np.abs(J).max()
    assert np.abs(J - fd).max() < 1e-7 * scale
    outside = d.sparsity.toarray() == 0
    assert np.abs(fd[outside]).max() == 0
    data = np.empty(d.sparsity.nnz)
    d.jacobian_data(d.jacobian(y, cj), data)
    np.testing.assert_array_equal(data, _on_pattern(d, J))
    # the solver's fill (fixed maps from the faces' derivatives) against the assembled reference
    np.testing.assert_allclose(d.jacobian_fill(y, cj), data, rtol=0, atol=1e-13 * scale)
    nc = d.n_chamber
    for name, rows, cols in (("cc", slice(0, nc), slice(0, nc)), ("ss", slice(nc, None), slice(nc, None)),
                             ("sc", slice(nc, None), slice(0, nc))):
        np.testing.assert_allclose(d.block(data, name).toarray(), J[rows, cols], rtol=0, atol=0)


def _on_pattern(d, J):
    P = d.sparsity.tocsc()
    cols = np.repeat(np.arange(P.shape[1]), np.diff(P.indptr))
    return J[P.indices, cols]


def _growth(n, mode, width=1.0):
    """Discrete growth rate of cos(m pi x) cos(k pi y / width) on a sheet filling the chamber (all its
    edges on walls), no reaction: h_t / h at a small amplitude."""
    m = PlateModel(Ra=1.0, B=2.1e-7, Q=0.0, width=width, sheet=Rect(0.0, 1.0, 0.0, width), patches=())
    d = PlateDiscretisation(m, n)
    X, Y = np.meshgrid(d.x, d.y, indexing="ij")
    shape = np.cos(mode[0] * np.pi * X) * np.cos(mode[1] * np.pi * Y / width)
    eps = 1e-7
    y = d.consistent(1.0 + eps * shape, np.zeros((d.Nx, d.Ny)))
    ht, _ = d.rates(y)
    s = float(ht @ shape.ravel() / (eps * shape.ravel() @ shape.ravel()))
    k = np.pi * np.hypot(mode[0], mode[1] / width)
    return s, m.growth_rate(k)


@pytest.mark.parametrize("mode, width", [((6, 4), 1.0), ((7, 0), 1.0), ((0, 7), 1.0), ((3, 2), 0.3)],
                         ids=["6-4", "7-0", "0-7", "rectangular-cells"])
def test_growth_rate_is_the_dispersion_relation_at_second_order(mode, width):
    """s(k) = M(1) (2 Ra e c_ini k^2 - B k^6), k = |(kx, ky)|: isotropic in 2D.  The discrete rate
    converges to it with observed order 2 (cell-centred modes are exact eigenvectors of the mirror
    walls), on square cells and on the rectangular cells of a chamber 0.3 L wide (n = 32: 10 cells
    of 0.03 L across it against 0.03125 L along)."""
    errs = []
    for n in (32, 64):
        s, exact = _growth(n, mode, width)
        errs.append(abs(s - exact) / abs(exact))
    order = np.log2(errs[0] / errs[1])
    assert errs[1] < 0.005
    assert 1.8 < order < 2.3


def _wall_cells(n):
    """A strip whose edges lie off the faces of n (the Fig 4 strips' proportions): its grid has odd cells
    at the chamber's walls."""
    m = PlateModel(Q=0.0, width=0.15, sheet=Rect(0.0575, 0.9425, 0.0225, 0.1275), patches=())
    return PlateDiscretisation(m, n)


def test_a_grid_fitted_to_an_off_face_strip_conserves_and_converges():
    """The fitted grid's cells at the walls differ from the rest (0.5-1.5 of a cell).  The chamber's
    diffusion and the open layer's flux stay conservative on it (the area-weighted sum of their
    divergence vanishes), and the decay rate of the Neumann mode cos(pi x) cos(pi y / w) converges to
    D pi^2 (1 + 1/w^2) at second order."""
    rng = np.random.default_rng(0)
    errs = []
    for n in (64, 128, 256):
        d = _wall_cells(n)
        assert not np.allclose(d.wx, d.wx[1]) and not np.allclose(d.wy, d.wy[1])   # wall cells of their own
        v = rng.standard_normal(d.n_chamber)
        for op in (d.lap_c, d.open_lap):
            assert abs(d.cell_area @ (op @ v)) < 1e-12 * np.abs(op @ v).max() * d.cell_area.sum()
        X, Y = np.meshgrid(d.xc, d.yc, indexing="ij")
        mode = (np.cos(np.pi * X) * np.cos(np.pi * Y / 0.15)).ravel()
        rate = -(d.cell_area * mode) @ (d.lap_c @ mode) / ((d.cell_area * mode) @ mode)
        exact = np.pi**2 * (1 + 1 / 0.15**2)
        errs.append(abs(rate - exact) / exact)
    # the wall cells' sides jump between grids (0.50, 0.79, 0.79 of a cell at the y-walls), so the order
    # is read over the last doubling, with the error falling at each
    assert errs[0] > errs[1] > errs[2] and errs[-1] < 1e-3
    assert np.log2(errs[1] / errs[2]) > 1.7, errs


@pytest.mark.filterwarnings("ignore:Custom sparse Jacobian")
def test_square_layout_stays_symmetric_under_x_y_exchange():
    """A square sheet with a square central patch in a square chamber: h(x, y) = h(y, x) and the
    four-fold symmetry hold along the run (the discretisation treats x and y alike)."""
    m = PlateModel(sheet=Rect(0.21875, 0.78125, 0.21875, 0.78125), patches=(Rect(0.3125, 0.6875, 0.3125, 0.6875),))
    sol = solve_plate(m, 32, [0.004], TIGHT.replace(linsolver="gmres"))
    assert sol.success
    h = sol.h[-1]
    amp = np.abs(h - 1).max()
    assert amp > 1e-5
    np.testing.assert_allclose(h, h.T, rtol=0, atol=1e-6 * amp)
    np.testing.assert_allclose(h, h[::-1, :], rtol=0, atol=1e-6 * amp)


@pytest.mark.filterwarnings("ignore:Custom sparse Jacobian")
def test_preconditioned_gmres_gives_the_direct_solution():
    """The default linear solver (GMRES, exact block-triangular preconditioner) and the direct LU of the
    coupled Jacobian: the same run to the tolerance."""
    m = PlateModel(sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=(Rect(0.375, 0.625, 0.3, 0.7),))
    a = solve_plate(m, 32, [0.004], TIGHT)
    b = solve_plate(m, 32, [0.004], TIGHT.replace(linsolver="gmres"))
    assert a.success and b.success
    signal = np.abs(a.h[-1] - 1).max()
    assert signal > 1e-5
    np.testing.assert_allclose(b.h[-1], a.h[-1], rtol=0, atol=1e-5 * signal)


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="sheet"):
        PlateModel(sheet=Rect(0.5, 1.2, 0.0, 0.5))
    with pytest.raises(ValueError, match="patch"):
        PlateModel(sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=(Rect(0.1, 0.3, 0.3, 0.4),))
    with pytest.raises(ValueError, match="rect.x1"):
        Rect(0.5, 0.4, 0.0, 1.0)
    with pytest.raises(ValueError, match="x-edge at 0.04 within 1.5 cells .* n >= 38"):
        PlateDiscretisation(PlateModel(sheet=Rect(0.04, 0.8, 0.2, 0.8), patches=()), 32)
    with pytest.raises(ValueError, match="width"):
        PlateModel(width=-1.0)
    with pytest.raises(ValueError, match="'ida'"):
        solve_plate(PlateModel(), 32, [0.001], SolverOptions(method="cvode"))
    with pytest.raises(ValueError, match="linsolver"):
        solve_plate(PlateModel(), 32, [0.001], SolverOptions(method="ida", linsolver="band"))


@pytest.mark.filterwarnings("ignore:Custom sparse Jacobian")
def test_strong_drive_ends_in_touchdown_with_place_and_time():
    """An extreme case: Ra 300 folds the sheet onto the floor.  The run stops with the touchdown event,
    says where (inside the sheet) and when, and keeps the outputs reached."""
    m = PlateModel(Ra=300.0, B=2.1e-5, sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=(Rect(0.375, 0.625, 0.375, 0.625),))
    sol = solve_plate(m, 32, [1e-4, 1e-2], SolverOptions(method="ida", linsolver="gmres", rtol=1e-6, atol=1e-9))
    assert sol.status == "touchdown"
    ev = sol.event
    assert 0.25 < ev.position < 0.75 and 0 < ev.time < 1e-2
    assert ev.value <= 0.05 + 1e-9 and sol.t[-1] == pytest.approx(ev.time)
    assert sol.h[-1].min() == pytest.approx(ev.value)


@pytest.mark.filterwarnings("ignore:Custom sparse Jacobian")
def test_stiff_bending_relaxes_a_bump_without_overshoot():
    """A stiff case: B 1e4 x the scene's with no drive.  A bump relaxes over 100 of its bending times; IDA
    stays stable with steps over 100 x the explicit limit of the grid's fastest mode, and the bump comes
    down monotonically."""
    m = PlateModel(Ra=0.0, Q=0.0, B=2.1e-3, sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=())
    d = PlateDiscretisation(m, 32)
    X, Y = np.meshgrid(d.x, d.y, indexing="ij")
    bump = 1.0 + 0.01 * np.exp(-((X - 0.5) ** 2 + (Y - 0.5) ** 2) / 0.01)
    y0 = d.consistent(bump, np.zeros((d.Nx, d.Ny)))
    h_t, _ = d.rates(y0)
    tau_bend = 1.0 / np.abs(h_t).max() * 0.01   # the time the bump's top takes to move by its height
    sol = solve_plate(m, 32, [tau_bend, 100 * tau_bend], TIGHT.replace(linsolver="gmres"), initial=y0)
    assert sol.success
    explicit_steps = 100 * tau_bend * abs(m.growth_rate(np.pi / d.dx)) / 2   # forward Euler on the grid mode
    assert explicit_steps > 1e5 and sol.stats["steps"] < explicit_steps / 100
    top = sol.h[:, 8, 8]
    assert top[-1] < top[1] < top[0]
    assert sol.h.min() > 0.98 and np.all(np.isfinite(sol.h))


def _growth_weighted(n, mode, sb):
    m = PlateModel(Ra=1.0, B=2.1e-7, Q=0.0, sheet=Rect(0.0, 1.0, 0.0, 1.0), patches=(), sheet_buoyancy_over_C0=sb)
    d = PlateDiscretisation(m, n)
    X, Y = np.meshgrid(d.x, d.y, indexing="ij")
    shape = np.cos(mode[0] * np.pi * X) * np.cos(mode[1] * np.pi * Y)
    eps = 1e-7
    ht, _ = d.rates(d.consistent(1.0 + eps * shape, np.zeros((d.Nx, d.Ny))))
    return float(ht @ shape.ravel() / (eps * shape.ravel() @ shape.ravel())), m.growth_rate(np.pi * np.hypot(*mode))


@pytest.mark.parametrize("sb", [-1.0, 0.3, 2.0])
def test_the_sheets_own_weight_sets_the_growth_rate(sb):
    """s(k) = M(1) (2 Ra e b k^2 - B k^6) with b the sheet's buoyancy (SheetModel's sheet_buoyancy_over_C0, in
    2D): the discrete rate converges to it at second order; a heavy sheet (b < 0) with no reaction damps the
    mode that a buoyant one (b = 2) grows."""
    errs = []
    for n in (32, 64):
        s, exact = _growth_weighted(n, (3, 2), sb)
        errs.append(abs(s - exact) / abs(exact))
    assert errs[1] < 0.005 and 1.8 < np.log2(errs[0] / errs[1]) < 2.3
    assert (s < 0) == (sb < 0)


def test_a_weighted_sheet_with_no_drive_stays_flat():
    """No reaction, a sheet heavier than the solution, started with a bump: it relaxes back to flat."""
    m = PlateModel(Ra=1.0, B=2.1e-7, Q=0.0, sheet=Rect(0.0, 1.0, 0.0, 1.0), patches=(), sheet_buoyancy_over_C0=-1.0)
    d = PlateDiscretisation(m, 32)
    X, Y = np.meshgrid(d.x, d.y, indexing="ij")
    bump = 1e-3 * np.cos(3 * np.pi * X) * np.cos(2 * np.pi * Y)
    sol = solve_plate(m, 32, [0.05, 0.2], TIGHT, initial=d.consistent(1.0 + bump, np.zeros((d.Nx, d.Ny))))
    assert sol.status == "completed"
    amp = [np.abs(sol.h[k] - 1.0).max() for k in range(sol.t.size)]
    assert amp[2] < amp[1] < amp[0] and amp[2] < 0.5 * amp[0]
    assert np.abs(sol.c).max() < 1e-15       # no source: the chamber stays at c = 0 to round-off




def test_the_floors_contact_pushes_the_sheet_out_of_its_layer():
    """A dip of the sheet into the repulsive layer (h~ = 0.053 < contact_range 0.1), no drive: its bottom rises
    faster with the contact than under bending alone (the disjoining pressure is repulsive), and a dip that stays
    above the layer does not feel it."""
    rates = {}
    for depth in (0.97, 0.8):
        for eps in (0.0, 1e-3):
            m = PlateModel(Ra=0.0, B=2.1e-5, Q=0.0, sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=(),
                           contact_strength=eps, contact_range=0.1)
            d = PlateDiscretisation(m, 32)
            X, Y = np.meshgrid(d.x, d.y, indexing="ij")
            h = 1.0 - depth * np.exp(-((X - 0.5) ** 2 + (Y - 0.5) ** 2) / 0.02)
            ht, _ = d.rates(d.consistent(h, np.zeros((d.Nx, d.Ny))))
            k = int(np.argmin(h))
            rates[depth, eps] = (h.ravel()[k], ht[k])
    (low, bare), (_, pushed) = rates[0.97, 0.0], rates[0.97, 1e-3]
    assert low < 0.1 and pushed > 2 * bare > 0
    assert rates[0.8, 1e-3][1] == rates[0.8, 0.0][1]     # above the layer (h~ = 0.24): no contact force


@pytest.mark.parametrize("chamber", ["whole", "edge_closure"])
def test_a_weighted_sheet_with_free_edges_rests_where_it_lies(chamber):
    """No reaction, a sheet heavier than the solution with four free edges, at h~ = 1: no flow.  With the
    open chamber this holds only if the floor's pressure beside the sheet carries the weight of the fluid
    under the sheet's level (the edge's pressure continuity), so a wrong sign or factor there moves it."""
    m = PlateModel(Ra=3.0, B=2.1e-7, Q=0.0, sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=(),
                   sheet_buoyancy_over_C0=-0.7, chamber=chamber)
    d = PlateDiscretisation(m, 32)
    y = d.initial_state()
    J = 2 * m.Ra * m.h0_over_H * abs(m.sheet_buoyancy_over_C0)   # the edge's hydrostatic jump
    flux_scale = max(d.O, 1.0) * (2 / d.dx) * J / d.dx           # a balance that misses it at one face
    assert np.abs(d.residual(y, np.zeros(d.size))).max() < 1e-14 * flux_scale
    sol = solve_plate(m, 32, [0.05, 0.2], TIGHT)
    assert sol.status == "completed" and np.abs(sol.h - 1.0).max() < 1e-12


def _edge_flux(d, y):
    """The largest flux of both layers together through one face of the sheet's free edges."""
    c, h, P = y[d.c_index], y[d.h_index], y[d.p_index]
    return max(np.abs(ax["edge"] * d._faces(ax, h, c, P)["qsum"]).max() for ax in d.axes)


def test_the_open_chamber_carries_flux_through_the_sheets_edges():
    """A patch in one corner of a free square sheet.  With the edge closure no fluid crosses an edge; with the
    open chamber it enters at some edges and leaves at others (the net is zero in both: the sheet's footprint
    holds a fixed volume), circulating through the open layer."""
    kw = dict(Ra=20.0, B=2.1e-5, Q=0.5, sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=(Rect(0.25, 0.5, 0.25, 0.5),))
    out = {}
    for chamber in ("whole", "edge_closure"):
        m = PlateModel(**kw, chamber=chamber)
        d = PlateDiscretisation(m, 32)
        sol = solve_plate(m, 32, [0.01], TIGHT)
        assert sol.status == "completed"
        y = d.consistent(sol.h[-1], sol.c[-1])
        out[chamber] = (_edge_flux(d, y), sol.h[-1])
    lower = max(np.abs(ax["edge"] * d._faces(ax, y[d.h_index], y[d.c_index], y[d.p_index])["qlo"]).max()
                for ax in d.axes)                           # the lower layer's edge flux, for scale
    assert out["edge_closure"][0] == 0.0
    assert out["whole"][0] > 1e-2 * lower


def test_a_heavy_sheet_sinks_from_its_free_edges():
    """The sheet's weight as a normal load, no drive: with four free edges the fluid is squeezed out at the
    edges, so the edges sink first (below the centre) and the volume under the sheet falls; a sheet that spans
    the chamber (no free edge) carries the same weight on its pressure jump and does not move."""
    kw = dict(Ra=1.0, B=2.1e-6, Q=0.0, patches=(), sheet_weight=1e-3)
    m = PlateModel(**kw, sheet=Rect(0.25, 0.75, 0.25, 0.75))
    sol = solve_plate(m, 32, [0.01, 0.02], TIGHT)
    assert sol.status == "completed"
    h = sol.h[-1]
    edge, centre = h[0, h.shape[1] // 2], h[h.shape[0] // 2, h.shape[1] // 2]
    assert edge < 1.0 and edge < centre
    assert sol.h[2].mean() < sol.h[1].mean() < 1.0
    span = PlateModel(**kw, sheet=Rect(0.0, 1.0, 0.0, 1.0))
    still = solve_plate(span, 32, [0.01, 0.02], TIGHT)
    assert still.status == "completed" and np.abs(still.h - 1.0).max() < 1e-12


def test_a_heavy_sheet_rests_on_the_floor_at_its_contact_height():
    """A sheet with its weight w as a load and the floor's Morse repulsion, no drive: it sinks onto the floor
    and rests, flat, where the disjoining pressure carries the weight, 2 eps om s (s - 1) = w with
    s = exp(om (r0 - h)): h = r0 - ln((1 + sqrt(1 + 2 w / (eps om))) / 2) / om, whatever its start."""
    w, eps, r0, om = 0.1, 0.1, 0.5, 40.0
    m = PlateModel(Ra=1.0, B=2.1e-5, Q=0.0, patches=(), sheet_weight=w, sheet=Rect(0.25, 0.75, 0.25, 0.75),
                   contact_strength=eps, contact_range=r0, contact_width=om)
    sol = solve_plate(m, 16, [1.0, 3.0], TIGHT)
    assert sol.status == "completed"
    rest = r0 - np.log((1 + np.sqrt(1 + 2 * w / (eps * om))) / 2) / om
    assert r0 - rest > 1e-4                                   # it is pressed into the layer, measurably
    np.testing.assert_allclose(sol.h[-1], rest, rtol=0, atol=1e-3 * (r0 - rest))


def _several(contact=1e-3):
    """Three solutes: A -> 2 B on a central patch and on the wall y = width, C -> B on the wall x = 0; B denser
    (weight -0.5 per unit of its depletion, which is negative where it is made), C lighter than A."""
    from lubrication.plate import PlateReaction, PlateSpecies
    species = (PlateSpecies("A", D=0.19, weight=1.0, cini_over_C0=1.0),
               PlateSpecies("B", D=0.1, weight=-0.5, cini_over_C0=0.0),
               PlateSpecies("C", D=0.3, weight=0.7, cini_over_C0=0.5))
    reactions = (PlateReaction(substrate=0, Q=0.19, KM_over_C0=0.8, products=((1, 2.0),),
                               patches=(Rect(0.375, 0.625, 0.375, 0.625),), name="AB"),
                 PlateReaction(substrate=2, Q=0.05, KM_over_C0=0.3, products=((1, 1.0),), walls=("x_lo",), name="CB"),
                 # a second enzyme on A (as the urease of two walls): their rate derivatives add
                 PlateReaction(substrate=0, Q=0.03, KM_over_C0=0.8, products=((1, 2.0),), walls=("y_hi",), name="AB2"))
    return PlateModel(Ra=50.0, B=2.1e-4, sheet=Rect(0.25, 0.75, 0.25, 0.75), species=species, reactions=reactions,
                      sheet_buoyancy_over_C0=-0.4, contact_strength=contact, contact_range=0.99, sheet_weight=0.3)


def test_jacobian_is_exact_with_several_species():
    """Several species and a wall enzyme: the assembled Jacobian against central differences, its pattern,
    the solver's fill and the preconditioner's blocks."""
    d = PlateDiscretisation(_several(), 16)
    assert d.n_c == 3 * d.n_chamber
    rng = np.random.default_rng(5)
    y, yp, cj = _random_state(d, rng), rng.standard_normal(d.size), 2.5
    y[d.c_index] = 0.1 * rng.standard_normal(d.n_c)
    J = d.jacobian(y, cj).toarray()
    fd = np.empty_like(J)
    for k in range(d.size):
        dy = np.zeros(d.size)
        dy[k] = 1e-6
        fd[:, k] = (d.residual(y + dy, yp + cj * dy) - d.residual(y - dy, yp - cj * dy)) / 2e-6
    scale = np.abs(J).max()
    assert np.abs(J - fd).max() < 1e-7 * scale
    n_c = d.n_c          # the chamber rows on their own scale (the plate's bending rows dwarf them)
    assert np.abs(J[:n_c] - fd[:n_c]).max() < 1e-7 * np.abs(J[:n_c]).max()
    assert np.abs(fd[d.sparsity.toarray() == 0]).max() == 0
    data = _on_pattern(d, J)
    np.testing.assert_allclose(d.jacobian_fill(y, cj), data, rtol=0, atol=1e-13 * scale)
    np.testing.assert_array_equal(d.block(data, "cc").toarray(), J[:n_c, :n_c])
    np.testing.assert_array_equal(d.block(data, "sc").toarray(), J[n_c:, :n_c])
    # the preconditioner's chamber factor: species by species in the reactions' order, an exact inverse
    from scipy.sparse.linalg import splu

    from lubrication.plate_solver import _ChamberFactor
    r = rng.standard_normal(n_c)
    for given_cj in (None, cj):     # with cj, B (no enzyme uses it up) is solved in the Laplacian's modes
        f = _ChamberFactor(d, d.block(data, "cc"), splu, given_cj)
        assert f.order == [0, 2, 1]                      # B after both its substrates
        assert (type(f.lu[1]).__name__ == "_Modes") == (given_cj is not None)
        np.testing.assert_allclose(J[:n_c, :n_c] @ f.solve(r), r, rtol=0, atol=1e-12)
    # at a large cj the substrates' rate derivatives are small beside it: their blocks too in the modes, refined
    big = d.jacobian(y, 1e4)
    f = _ChamberFactor(d, d.block(_on_pattern(d, big.toarray()), "cc"), splu, 1e4)
    assert [type(f.lu[k]).__name__ for k in (0, 1, 2)] == ["_ModesRefined", "_Modes", "_ModesRefined"]
    assert max(f.lu[0].steps, f.lu[2].steps) >= 1
    Acc = big.toarray()[:n_c, :n_c]
    np.testing.assert_allclose(Acc @ f.solve(r), r, rtol=0, atol=1e-8 * np.abs(r).max())


def test_several_species_conserve_their_moles_and_the_wall_makes_its_rate():
    """A -> 2 B and C -> B: 2 c_A + c_B + c_C is conserved (area-weighted over the chamber, diffusion
    included); from the fresh solution the wall's enzyme makes Q_w C/(K_M + C) per wall length, over the
    wall's whole length (the chamber's width)."""
    m = _several()
    d = PlateDiscretisation(m, 16)
    nc, area = d.n_chamber, d.cell_area
    c = 0.2 * np.random.default_rng(1).random(d.n_c)
    rate = d.chamber_rate(c).reshape(3, nc)
    total = area @ (2 * rate[0] + rate[1] + rate[2])
    assert abs(total) < 1e-13 * np.abs(area @ np.abs(rate).T).max()
    wall = d.reaction(np.zeros(d.n_c)).reshape(3, nc)[2]      # C's depletion rate: the wall enzyme alone
    r = m.reactions[1]
    assert area @ wall == pytest.approx(r.Q * 0.5 / (r.KM_over_C0 + 0.5) * m.width, rel=1e-12)
    assert np.count_nonzero(wall) == d.Ny                      # in the cells beside x = 0 only


def test_one_species_given_as_a_list_is_the_one_reactant_model():
    """The one-reactant model written as one PlateSpecies and one PlateReaction: the same residual."""
    from lubrication.plate import PlateReaction, PlateSpecies
    one = PlateModel(Ra=50.0, B=2.1e-4, D=0.19, Q=0.19, cini_over_C0=1.0, KM_over_C0=0.8,
                     sheet=Rect(0.25, 0.75, 0.25, 0.75), patches=(Rect(0.375, 0.625, 0.375, 0.625),))
    listed = one.replace(species=(PlateSpecies("A", D=0.19, cini_over_C0=1.0),),
                         reactions=(PlateReaction(substrate=0, Q=0.19, KM_over_C0=0.8, patches=one.patches),))
    a, b = PlateDiscretisation(one, 16), PlateDiscretisation(listed, 16)
    rng = np.random.default_rng(2)
    y, yp = _random_state(a, rng), rng.standard_normal(a.size)
    np.testing.assert_allclose(b.residual(y, yp), a.residual(y, yp), rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("bending, symbol", [("plate", lambda kx, ky: (kx**2 + ky**2) ** 2),
                                             ("network", lambda kx, ky: kx**4 + ky**4)])
def test_bending_operator_converges_to_its_symbol(bending, symbol):
    """A sheet that spans the chamber (all four edges on walls: mirror ghosts) under h = 1 + a cos(kx x)
    cos(ky y): the discrete bending operator gives symbol(kx, ky) h at observed order 2, the isotropic
    plate (kx^2 + ky^2)^2 and the network's row-and-column form kx^4 + ky^4."""
    kx, ky = 2 * np.pi, 3 * np.pi / 0.75
    errs = []
    for n in (32, 64):
        m = PlateModel(width=0.75, sheet=Rect(0, 1, 0, 0.75), patches=(Rect(0.25, 0.75, 0.25, 0.5),), bending=bending)
        d = PlateDiscretisation(m, n)
        X, Y = np.meshgrid(d.x, d.y, indexing="ij")
        mode = np.cos(kx * X) * np.cos(ky * Y)
        errs.append(np.abs(d.L4 @ mode.ravel() - symbol(kx, ky) * mode.ravel()).max() / symbol(kx, ky))
    order = np.log2(errs[0] / errs[1])
    assert errs[1] < 0.02 and 1.8 < order < 2.2, (errs, order)


def test_network_bending_is_the_3d_sheets_own():
    """The 3D sheet's node network (fullsim.sheet.network, its numpy reference energy) stores
    (F/2) (h_xx^2 + h_yy^2) per area, F = kappa_b / b0, for a gentle doubly curved surface: what
    bending = "network" solves; the isotropic plate's (F/2) (lap h)^2 is twice it for this mode."""
    from fullsim.sheet.network import bending_energy_reference, flat_positions, square_network

    n, b0, kappa_b, a = 97, 1.0, 1.0, 0.05
    net = square_network(n, n, b0, shear_bonds=False)
    pos = flat_positions(net, (0.0, 0.0, 0.0))
    side = (n - 1) * b0
    k = 2 * np.pi / side
    x, y = pos[:, 0], pos[:, 1]
    pos[:, 2] = a * np.cos(k * x) * np.cos(k * y)
    e_net = bending_energy_reference(pos, net, kappa_b)
    F = kappa_b / b0
    # integrals over the sheet of h_xx^2 + h_yy^2 and of (lap h)^2 for this mode
    e_rows = 0.5 * F * 2 * (a * k**2) ** 2 * side**2 / 4
    e_plate = 0.5 * F * (2 * a * k**2) ** 2 * side**2 / 4
    assert e_net == pytest.approx(e_rows, rel=0.02)
    assert abs(e_net / e_plate - 1) > 0.4   # not the isotropic plate
