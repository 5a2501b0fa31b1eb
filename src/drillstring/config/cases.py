"""The thesis' two cases: the full model's (Chapter 3, Appendix F) and the simplified
axial-torsional model's (Sections 4.7-4.8, Table 4.1)."""

from __future__ import annotations

from drillstring.config.model import Config
from drillstring.config.simulation import Damping, Operation, ReducedBasis, Simulation
from drillstring.config.string import Section

__all__ = ["axial_torsional_config", "thesis_config"]


def thesis_config() -> Config:
    """The thesis case of Chapter 3 (Appendix F): the full 3D model's reference case of
    Section 3.7.2 (1400 m of drill pipe, 200 m of drill collar, mud, stabilizer, 100 kN on the
    bit, 50 RPM at the top)."""
    return Config()


def axial_torsional_config() -> Config:
    """The simplified axial-torsional case of Sections 4.7-4.8 (Table 4.1).

    Table 4.1 gives one inner diameter for pipe and collar; the 120 elements are uniform
    (13.33 m: 105 in the pipe, 15 in the collar); alpha = 0.1, beta = 8e-5; 7 torsional +
    4 axial modes; window (60, 100) s; operating point 100 RPM, f_c = 100 kN.  The bit-rock
    constants are those of Appendix F.  No fluid in this model (4-44).
    """
    return Config(
        sections=[Section(name="drill pipe", length=1400.0, outer_diameter=0.12,
                          inner_diameter=0.095, elements=105),
                  Section(name="drill collar", length=200.0, outer_diameter=0.15,
                          inner_diameter=0.095, elements=15)],
        stabilizers=[],
        damping=Damping(alpha=0.1, beta=8e-5),
        operation=Operation(top_speed_hz=100.0 / 60.0, static_bit_force=100e3),
        simulation=Simulation(t_end=100.0, window=[60.0, 100.0], output_interval=0.01,
                              modes=ReducedBasis(axial=4, torsional=7, lateral=0)))
