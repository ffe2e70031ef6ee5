"""Elastic materials of the spheres and beams (SI units).

``Material(name, E, nu, rho)``: Young's modulus E in Pa, Poisson ratio nu,
density rho in kg/m^3.  Handbook values below are typical room-temperature
figures; sources are named per entry so that a reader can check them.
"""
from __future__ import annotations

from dataclasses import dataclass

from granlammps.errors import one_of, real, require


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material: E [Pa], nu [-], rho [kg/m^3]."""

    name: str
    E: float
    nu: float
    rho: float

    def __post_init__(self):
        require(isinstance(self.name, str), "material.name", "a string", self.name)
        real(self.E, f"{self.name}.E", "a finite number > 0 Pa", low=0.0, low_open=True)
        real(self.nu, f"{self.name}.nu", "in (-1, 0.5)", low=-1.0, high=0.5, low_open=True, high_open=True)
        real(self.rho, f"{self.name}.rho", "a finite number > 0 kg/m^3", low=0.0, low_open=True)


#: Mean bead of the thesis (SPEC.md §2): E0 = 200 GPa, nu0 = 0.30, rho0 = 7850.
STEEL = Material("steel", 200e9, 0.30, 7850.0)
#: Beam of chapter 6 (SPEC.md §6).
EPOXY = Material("epoxy", 2.3e9, 0.37, 1200.0)

# Handbook properties for the material pairs of Fig. 5.8.  Values and sources:
#   stainless steel 304: E 193 GPa, nu 0.29, rho 8000 (ASM Handbook Vol. 1, 1990);
#   Delrin (acetal homopolymer): E 3.1 GPa, nu 0.35, rho 1420 (DuPont Delrin design guide);
#   polycarbonate: E 2.38 GPa, nu 0.37, rho 1200 (Callister, Materials Science, App. B);
#   aluminium 6061-T6: E 68.9 GPa, nu 0.33, rho 2700 (ASM Handbook Vol. 2);
#   alumina 99.5 %: E 370 GPa, nu 0.22, rho 3890 (CoorsTek AD-995 data sheet);
#   PTFE: E 0.5 GPa, nu 0.46, rho 2200 (Callister, App. B);
#   brass C260: E 110 GPa, nu 0.375, rho 8530 (ASM Handbook Vol. 2).
HANDBOOK: dict[str, Material] = {
    m.name: m
    for m in (
        STEEL,
        EPOXY,
        Material("stainless_steel", 193e9, 0.29, 8000.0),
        Material("delrin", 3.1e9, 0.35, 1420.0),
        Material("polycarbonate", 2.38e9, 0.37, 1200.0),
        Material("aluminium", 68.9e9, 0.33, 2700.0),
        Material("alumina", 370e9, 0.22, 3890.0),
        Material("ptfe", 0.5e9, 0.46, 2200.0),
        Material("brass", 110e9, 0.375, 8530.0),
    )
}


def material(name: str) -> Material:
    """Look a material up by name in :data:`HANDBOOK`."""
    return HANDBOOK[one_of(name, "material", HANDBOOK)]


#: The materials numbered as in Fig. 5.8 (SPEC.md §5) and its pairs "heavy light" (e.g. 21: Delrin big
#: spheres, stainless-steel intruders).
FIG_5_8_MATERIALS = {1: "stainless_steel", 2: "delrin", 3: "polycarbonate", 4: "aluminium", 5: "alumina",
                     6: "ptfe", 7: "brass"}
FIG_5_8_PAIRS = ("21", "25", "34", "37", "41", "54", "61", "65", "67", "71")


def fig_5_8_pair(code: str) -> tuple[Material, Material]:
    """(heavy, light) materials of a Fig. 5.8 pair code such as "21"."""
    ok = isinstance(code, str) and len(code) == 2 and all(c in "1234567" for c in code)
    require(ok, "pair", "two digits 1..7 (heavy, light)", code)
    return material(FIG_5_8_MATERIALS[int(code[0])]), material(FIG_5_8_MATERIALS[int(code[1])])
