"""fullsim tests run the Numba kernels on one thread: on this 2-core machine, shared with
other jobs, a second thread only adds scheduling stalls to tiny test domains."""
import numba
import pytest


@pytest.fixture(autouse=True, scope="session")
def _one_numba_thread():
    numba.set_num_threads(1)


@pytest.fixture(autouse=True, scope="session")
def _fresh_numba_cache():
    """Tests that call kernels directly, before any Simulation is built, see the current source too."""
    from fullsim._cache import clear_stale
    clear_stale()
