"""Test-wide settings: fail on floating-point errors, draw off-screen."""
import matplotlib as mpl
import numpy as np

mpl.use("Agg")
np.seterr(all="raise", under="ignore")
