"""The beam finite-element engine (SPEC.md §6): structured Q4 mesh, plane-stress stiffness, lumped mass.

Linear core only: :mod:`mesh` (the structured mesh and its node sets),
:mod:`q4` (vectorised element stiffness and lumped mass), :mod:`assembly`
(COO -> CSR once, fixed dofs by condensation) and :mod:`modes` (natural
frequencies, static solve).  SI units throughout.
"""
