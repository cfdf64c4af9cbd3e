import numpy as np
import pytest

from fullsim.sheet import reactions as rx

SPECIES = ["H2O2", "PNPP", "PNP", "NaH2PO4"]


def _setup(seed=0):
    rng = np.random.default_rng(seed)
    shape = (10, 9, 8)
    conc = 1.0 + 50.0 * rng.random((len(SPECIES),) + shape)
    pos = np.array([1.0, 1.0, 1.0]) + rng.random((12, 3)) * (np.array(shape) - 2.0)
    enz = ["CAT"] * 4 + ["AP"] * 4 + ["UR"] * 2 + [""] * 2
    reactions = rx.build_reactions(enz, {"CAT": 3.6e-6, "AP": 4.7e-8, "UR": 1.8e-6}, SPECIES)
    return conc, pos, reactions


def test_only_enzymes_with_substrate_work():
    _, _, reactions = _setup()
    assert [r.enzyme for r in reactions] == ["AP", "CAT"]   # no urea: UR idle
    ap = reactions[0]
    assert list(ap.species) == [1, 2, 3] and list(ap.coeffs) == [-1.0, 1.0, 1.0]
    assert list(ap.nodes) == [4, 5, 6, 7]


def test_species_balance_to_round_off_and_reference():
    conc, pos, reactions = _setup()
    area, to_conc = 2 * 1.98e-8, 1.67e-3 / 1e-12
    src = np.zeros_like(conc)
    tot = rx.make_sheet_chemistry(reactions, area, to_conc)(conc, pos, src)
    consumed_h2o2 = -src[0].sum()
    assert abs(consumed_h2o2 - tot["CAT"] * to_conc) < 1e-13 * consumed_h2o2
    pnpp = -src[1].sum()
    assert abs(pnpp - tot["AP"] * to_conc) < 1e-13 * pnpp
    # products = yield (1 each) x substrate consumed
    assert abs(src[2].sum() - pnpp) < 1e-13 * pnpp and abs(src[3].sum() - pnpp) < 1e-13 * pnpp
    ref = np.zeros_like(conc)
    tot_ref = rx.react_reference(reactions, conc, pos, ref, area, to_conc)
    assert np.allclose(src, ref, rtol=1e-12, atol=1e-20)
    assert tot_ref.keys() == tot.keys() and all(abs(tot[k] - tot_ref[k]) < 1e-12 * tot[k] for k in tot)


def test_michaelis_menten_rate_value():
    # uniform field: node rate = S r_m C/(K_M + C) exactly
    shape = (8, 8, 8)
    conc = np.full((1,) + shape, 93.0)  # C = K_M of catalase (0.093 M)
    reactions = rx.build_reactions(["CAT"], {"CAT": 2e-6}, ["H2O2"])
    tot = rx.make_sheet_chemistry(reactions, 1e-8, 1.0)(conc, np.array([[4.2, 3.9, 1.3]]), np.zeros_like(conc))
    assert abs(tot["CAT"] - 1e-8 * 2e-6 * 0.5) < 1e-28


def test_bad_inputs_refused():
    with pytest.raises(KeyError, match="unknown enzyme"):
        rx.build_reactions(["XYZ"], {"XYZ": 1.0}, SPECIES)
    with pytest.raises(ValueError, match="no rate"):
        rx.build_reactions(["CAT"], {}, SPECIES)
    with pytest.raises(ValueError, match="not a lattice species"):
        rx.build_reactions(["AP"], {"AP": 1e-8}, ["PNPP"])
    with pytest.raises(ValueError, match="must be > 0"):
        rx.make_sheet_chemistry([], 0.0, 1.0)
