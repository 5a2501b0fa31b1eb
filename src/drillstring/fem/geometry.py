"""Mesh of the string and cross-section properties per element.

Nodes are numbered from the top (x = 0) to the bit (x = L); element e joins nodes e and e+1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring.config import Config

__all__ = ["Mesh"]


@dataclass(frozen=True)
class Mesh:
    """Finite-element mesh with per-element properties (arrays of shape (n_elements,)).

    Attributes
    ----------
    x : node coordinates from the top, m, shape (n_nodes,)
    length : element length l_e, m
    section : index of the configuration section of each element
    outer_diameter, inner_diameter : D_o, D_i, m
    young_modulus, shear_modulus, density, shear_factor : E (Pa), G (Pa), rho (kg/m^3), k_s
    """

    x: np.ndarray
    length: np.ndarray
    section: np.ndarray
    outer_diameter: np.ndarray
    inner_diameter: np.ndarray
    young_modulus: float
    shear_modulus: float
    density: float
    shear_factor: float

    @classmethod
    def from_config(cls, cfg: Config) -> Mesh:
        lengths, sections, do, di = [], [], [], []
        for i, s in enumerate(cfg.sections):
            lengths.append(np.full(s.elements, s.length / s.elements))
            sections.append(np.full(s.elements, i))
            do.append(np.full(s.elements, s.outer_diameter))
            di.append(np.full(s.elements, s.inner_diameter))
        le = np.concatenate(lengths)
        x = np.concatenate([[0.0], np.cumsum(le)])
        # Section ends exactly where the configuration says (no round-off drift in x).
        ends = np.cumsum([s.elements for s in cfg.sections])
        x[ends] = np.cumsum([s.length for s in cfg.sections])
        m = cfg.material
        return cls(x=x, length=np.diff(x), section=np.concatenate(sections),
                   outer_diameter=np.concatenate(do), inner_diameter=np.concatenate(di),
                   young_modulus=m.young_modulus, shear_modulus=m.shear_modulus,
                   density=m.density, shear_factor=m.shear_factor)

    @property
    def n_elements(self) -> int:
        return self.length.size

    @property
    def n_nodes(self) -> int:
        return self.x.size

    @property
    def area(self) -> np.ndarray:
        """Cross-sectional area A, m^2."""
        return np.pi / 4.0 * (self.outer_diameter**2 - self.inner_diameter**2)

    @property
    def inertia(self) -> np.ndarray:
        """Area moment of inertia I = pi (D_o^4 - D_i^4) / 64, m^4 (Eq. 3-8)."""
        return np.pi / 64.0 * (self.outer_diameter**4 - self.inner_diameter**4)

    @property
    def polar_inertia(self) -> np.ndarray:
        """Polar moment of inertia I_p = 2 I, m^4 (Eq. 3-8)."""
        return 2.0 * self.inertia

    @property
    def inner_area(self) -> np.ndarray:
        """Bore area A_i = pi D_i^2 / 4, m^2."""
        return np.pi / 4.0 * self.inner_diameter**2

    @property
    def outer_area(self) -> np.ndarray:
        """Area of the outer contour A_o = pi D_o^2 / 4, m^2."""
        return np.pi / 4.0 * self.outer_diameter**2

    @property
    def shear_parameter(self) -> np.ndarray:
        """phi = 12 E I / (k_s G A l_e^2) of the Timoshenko shape functions (Appendix A)."""
        return 12.0 * self.young_modulus * self.inertia / (
            self.shear_factor * self.shear_modulus * self.area * self.length**2)

    @property
    def mid_x(self) -> np.ndarray:
        """Element mid-points, m."""
        return 0.5 * (self.x[:-1] + self.x[1:])

    def locate(self, x: float) -> tuple[int, float]:
        """Element index and local coordinate xi in [0, 1] of the point at depth x (m)."""
        e = int(np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, self.n_elements - 1))
        return e, float((x - self.x[e]) / self.length[e])
