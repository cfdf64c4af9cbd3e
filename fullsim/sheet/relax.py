"""Fluid-free overdamped dynamics of the sheet, dr/dt = mu F, mu = 1/(6 pi eta a).

Used only to verify the network on its own (relaxation of a pre-bent sheet, settling
under gravity on the Morse wall); in the coupled runs a node moves with the fluid
velocity interpolated to it (eqn 5) and its force goes to the fluid (fullsim.sheet.coupler).
Explicit Euler is a gradient descent: the energy falls monotonically when
mu dt is below 1 / (largest stiffness eigenvalue); `stable_step` gives a safe step.
"""
import numpy as np


def stiffest_spring(kappa_s, kappa_b, b0, eps, omega):
    """An upper estimate of the sheet's largest stiffness eigenvalue (stretch, bend, Morse wall)."""
    return max(4.0 * kappa_s / b0, 16.0 * kappa_b / b0 ** 3, 8.0 * eps * omega ** 2)


def stable_step(mu, kappa_s, kappa_b, b0, eps, omega, safety=0.2):
    """A step below the explicit limit of the stiffest spring (stretch, bend, Morse)."""
    return safety / (mu * stiffest_spring(kappa_s, kappa_b, b0, eps, omega))


def relax(pos, forces, mu, dt, n_steps, every=1):
    """Integrate n_steps of dr/dt = mu F(r); returns final positions and the sampled
    (step, stretch + bend energy, steric energy, total incl. gravity potential)."""
    pos = pos.copy()
    history = []
    for n in range(n_steps + 1):
        f, e, _, _ = forces(pos)
        if n % every == 0 or n == n_steps:
            history.append((n, e["stretch"] + e["bend"], e["steric"]))
        if n == n_steps:
            break
        pos += mu * dt * f
    return pos, np.array(history)
