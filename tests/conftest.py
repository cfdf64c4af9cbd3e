"""Test-wide settings: fail on floating-point errors, draw off-screen."""
import matplotlib
import numpy as np

matplotlib.use("Agg")
np.seterr(all="raise", under="ignore")
