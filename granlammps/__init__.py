"""granlammps: stress waves in granular crystals (Hertz contacts) with LAMMPS and an RK4 chain solver."""

__version__ = "0.1.0"
