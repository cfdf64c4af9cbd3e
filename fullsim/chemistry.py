"""Chemistry tables of Manna et al. 2020 (Tables 1 and 2) and the stoichiometry we use.

Units as printed in the paper, with converters to SI:
beta in M^-1 (per mol/L; 1 M^-1 = 1e-3 m^3/mol), D in m^2/s, K_M in M
(1 M = 1000 mol/m^3), k_e in 1/s.  Only species with a diffusivity and a beta
are tracked on the lattice; the solvent (H2O), O2 (ignored for density by the
paper) and NH3 (no beta given) are not.
"""
from dataclasses import dataclass

M_PER_MOL_M3 = 1e-3  # 1 mol/m^3 = 1e-3 M
MOL_M3_PER_M = 1e3


@dataclass(frozen=True)
class Chemical:
    name: str
    density_g_cc: float
    diffusivity: float | None  # m^2/s
    molar_mass: float  # g/mol
    beta_per_M: float | None  # 1/M

    @property
    def beta_si(self):
        """Solutal expansion coefficient in m^3/mol."""
        return None if self.beta_per_M is None else self.beta_per_M * M_PER_MOL_M3

    @property
    def tracked(self):
        return self.diffusivity is not None and self.beta_per_M is not None


# Table 1
CHEMICALS = {
    c.name: c
    for c in (
        Chemical("H2O", 1.00, None, 18.015, None),
        Chemical("H2O2", 1.45, 1.43e-9, 34.015, 0.01056),
        Chemical("PNPP", 1.65, 0.209e-9, 371.14, 0.1462),
        Chemical("PNP", 1.27, 0.92e-9, 139.11, 0.02957),
        Chemical("NaH2PO4", 2.04, 0.88e-9, 119.98, 0.07092),
        Chemical("(NH2)2CO", 1.32, 1.38e-9, 60.06, 0.01456),
        Chemical("NH4HCO3", 1.59, 1.48e-9, 79.05, 0.02933),
    )
}
ALIASES = {"urea": "(NH2)2CO", "(NH4)HCO3": "NH4HCO3"}


@dataclass(frozen=True)
class Enzyme:
    name: str
    k_e: float  # 1/s
    K_M_molar: float  # M
    substrate: str
    substrate_stoich: int
    products: tuple  # ((name, stoich), ...) tracked products only
    untracked_products: tuple = ()

    @property
    def K_M_si(self):
        """Michaelis constant in mol/m^3."""
        return self.K_M_molar * MOL_M3_PER_M

    def product_yield(self):
        """Moles of each tracked product per mole of substrate consumed."""
        return {p: n / self.substrate_stoich for p, n in self.products}


# Table 2 with the stoichiometry of eqns (8)-(10)
ENZYMES = {
    e.name: e
    for e in (
        # 2 H2O2 -> 2 H2O + O2 (solvent and O2 not tracked, as in the paper)
        Enzyme("CAT", 2.1e5, 0.093, "H2O2", 2, (), ("H2O", "O2")),
        # PNPP -> PNP + NaH2PO4
        Enzyme("AP", 26.0, 0.00125, "PNPP", 1, (("PNP", 1), ("NaH2PO4", 1))),
        # (NH2)2CO + 2 H2O -> NH4HCO3 + NH3 (NH3 not tracked: no beta given)
        Enzyme("UR", 23000.0, 0.0013, "(NH2)2CO", 1, (("NH4HCO3", 1),), ("NH3",)),
    )
}


def chemical(name):
    name = ALIASES.get(name, name)
    if name not in CHEMICALS:
        raise KeyError(f"unknown chemical {name!r}; known: {sorted(CHEMICALS)} (aliases {sorted(ALIASES)})")
    return CHEMICALS[name]


def enzyme(name):
    if name not in ENZYMES:
        raise KeyError(f"unknown enzyme {name!r}; known: {sorted(ENZYMES)}")
    return ENZYMES[name]
