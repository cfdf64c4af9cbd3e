"""fullsim tests run the Numba kernels on one thread: on this 2-core machine, shared with
other jobs, a second thread only adds scheduling stalls to tiny test domains."""
import numba
import pytest


@pytest.fixture(autouse=True, scope="session")
def _one_numba_thread():
    numba.set_num_threads(1)
