import numpy as np
import pytest

from fullsim import _d3q19_kernels as K
from fullsim import codegen, lbm
from fullsim.lattice import CS2, d3q19


def test_d3q19_generated_properties():
    vs = d3q19()
    assert vs.q == 19
    c, w = vs.c.astype(float), vs.w
    assert np.all(vs.c[vs.opp] == -vs.c)
    assert np.isclose(w.sum(), 1.0)
    assert np.allclose(np.einsum("q,qa->a", w, c), 0.0)
    assert np.allclose(np.einsum("q,qa,qb->ab", w, c, c), CS2 * np.eye(3))
    assert np.allclose(np.einsum("q,qa,qb,qc->abc", w, c, c, c), 0.0)
    # fourth moment isotropic: cs^4 (d_ab d_cd + d_ac d_bd + d_ad d_bc)
    eye = np.eye(3)
    iso = CS2**2 * (np.einsum("ab,cd->abcd", eye, eye) + np.einsum("ac,bd->abcd", eye, eye)
                    + np.einsum("ad,bc->abcd", eye, eye))
    assert np.allclose(np.einsum("q,qa,qb,qc,qd->abcd", w, c, c, c, c), iso)
    # TRT pairs are neighbours in the ordering
    assert all(vs.opp[i] == i + 1 for i in range(1, 19, 2))


def test_committed_kernel_is_what_the_generator_writes():
    assert codegen.TARGET.read_text() == codegen.generate()


@pytest.mark.parametrize("periodic", [(False, False, False), (True, False, False), (False, True, True)])
def test_ghost_links_write_each_ghost_once_and_read_no_ghost(periodic):
    """The links are the halo's reference: every destination (population, cell) written by one link only
    and no link reading a destination."""
    dq, dp, sq, sp = lbm.build_links((7, 5, 4), periodic)
    dst = dq * 10 ** 9 + dp
    assert np.unique(dst).size == dst.size
    assert np.intersect1d(dst, sq * 10 ** 9 + sp).size == 0


@pytest.mark.parametrize("periodic", [(False, False, False), (True, False, False), (False, True, True),
                                      (True, True, True)])
def test_halo_writes_what_the_links_say_and_nothing_else(periodic):
    """The kernel's per-slab halo against lbm.build_links: every ghost entry a fluid cell pulls gets its
    link's source value, and no fluid entry is touched."""
    shape = (7, 5, 4)
    rng = np.random.default_rng(3)
    fs = rng.normal(size=(19, int(np.prod(np.array(shape) + 2))))
    ref = fs.copy()
    dq, dp, sq, sp = lbm.build_links(shape, periodic)
    ref[dq, dp] = fs[sq, sp]
    for x in range(shape[0]):
        K.halo(fs, x, *shape, *periodic)
    np.testing.assert_array_equal(fs, ref)
