"""Normal modes of the linearised system (3-47), their classification, and the MAC (3-52).

([K] + [K_f] + [K_g(u_S)]) phi = omega^2 ([M] + [M_f]) phi, solved by shift-invert about a
small negative shift so that the rigid-body and the lowest modes are resolved to round-off and
unstable (negative-eigenvalue) modes, e.g. with the bore flow alone, are found too.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from drillstring.config import ConfigError

__all__ = ["MODE_TYPES", "RIGID_FREQUENCY_HZ", "Modes", "mac", "solve_modes"]

MODE_TYPES = ("rigid", "axial", "torsional", "lateral")
# Below this |frequency| a mode is a rigid-body mode.  The shift-invert solve resolves the
# zero eigenvalue to ~1e-8 Hz on the thesis case; any physical mode is far above 1e-5 Hz.
RIGID_FREQUENCY_HZ = 1e-5
_DENSE_LIMIT = 4000  # free DOFs up to which the dense solver (all modes) is used


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[MAC]_ij = |<a_i, b_j>| / (||a_i|| ||b_j||), Eq. (3-52).

    The modulus is taken because the sign of a mode shape is arbitrary.  ``a`` and ``b`` hold
    mode shapes in columns over the same DOFs.
    """
    na = np.linalg.norm(a, axis=0)
    nb = np.linalg.norm(b, axis=0)
    return np.abs(a.T @ b) / np.outer(na, nb)


@dataclass
class Modes:
    """Normal modes of one model variant.

    Attributes
    ----------
    eigenvalues : omega^2, rad^2/s^2, ascending (negative: unstable mode)
    shapes : mode shapes in columns over all DOFs (zero at fixed DOFs), mass-normalised
    types : 'rigid' | 'axial' | 'torsional' | 'lateral' per mode
    energy_share : modal kinetic-energy share of the axial, torsional and lateral DOFs
    pair : index of the lateral pair a mode belongs to (-1 if none); within a pair the first
        mode is the one in the x-y plane (v, theta_z), the second in the x-z plane
    x : node coordinates, m
    label : description of the variant (e.g. 'prestress, fluid')
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    types: list[str]
    energy_share: np.ndarray
    pair: np.ndarray
    x: np.ndarray
    label: str = ""
    attrs: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.eigenvalues.size

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies sqrt(|omega^2|) / (2 pi), Hz (see :attr:`stable`)."""
        f = np.sqrt(np.abs(self.eigenvalues)) / (2 * np.pi)
        return np.where(np.array(self.types) == "rigid", 0.0, f)

    @property
    def stable(self) -> np.ndarray:
        """False where omega^2 < 0 (imaginary frequency: the linearised system is unstable)."""
        return (self.eigenvalues >= 0) | (np.array(self.types) == "rigid")

    def of_type(self, kind: str) -> np.ndarray:
        """Indices of the modes of one type, in ascending frequency."""
        if kind not in MODE_TYPES:
            raise ValueError(f"unknown mode type {kind!r}; expected one of {MODE_TYPES}")
        return np.flatnonzero(np.array(self.types) == kind)

    def frequencies_of(self, kind: str) -> np.ndarray:
        """Frequencies (Hz) of the modes of one type; for 'lateral', one value per pair."""
        idx = self.of_type(kind)
        if kind == "lateral":
            idx = np.array([i for i in idx if self.pair[i] < 0 or i == 0
                            or self.pair[i - 1] != self.pair[i]], dtype=int)
        return self.frequency_hz[idx]

    def mac(self, other: Modes) -> np.ndarray:
        """MAC matrix (3-52) between these modes (rows) and ``other``'s (columns)."""
        return mac(self.shapes, other.shapes)

    def to_records(self) -> list[dict]:
        """One dict per mode: rank (from 1), frequency_hz, type, stable."""
        f = self.frequency_hz
        return [{"rank": i + 1, "frequency_hz": float(f[i]), "type": self.types[i],
                 "stable": bool(self.stable[i])} for i in range(len(self))]

    def table(self) -> str:
        """Text table like Table 3.8: rank, frequency (Hz), type; pairs share one row."""
        lines = [f"{'rank':>9}  {'frequency (Hz)':>15}  type", "-" * 40]
        f, i = self.frequency_hz, 0
        while i < len(self):
            j = i + 1 if (i + 1 < len(self) and self.pair[i] >= 0
                          and self.pair[i + 1] == self.pair[i]) else i
            rank = f"{i + 1}" if j == i else f"{i + 1}-{j + 1}"
            freq = f"{f[i]:.4f}" + ("" if self.stable[i] else "i")
            lines.append(f"{rank:>9}  {freq:>15}  {self.types[i]}")
            i = j + 1
        return "\n".join(lines)

    def to_dataset(self):
        """The modes as an xarray Dataset (dims mode, node) with units in attributes."""
        import xarray as xr

        n_nodes = self.x.size
        shp = self.shapes.reshape(n_nodes, 6, -1)
        names = ("u", "v", "theta_z", "w", "theta_y", "theta_x")
        units = ("m", "m", "rad", "m", "rad", "rad")
        data = {nm: (("node", "mode"), shp[:, k, :], {"units": u, "long_name": f"mode shape {nm}"})
                for k, (nm, u) in enumerate(zip(names, units, strict=True))}
        data["frequency"] = ("mode", self.frequency_hz, {"units": "Hz"})
        data["eigenvalue"] = ("mode", self.eigenvalues, {"units": "rad^2/s^2",
                                                         "long_name": "omega^2 (3-47)"})
        data["type"] = ("mode", np.array(self.types, dtype=str))
        data["stable"] = ("mode", self.stable.astype(np.int8))
        data["pair"] = ("mode", self.pair)
        for k, fam in enumerate(("axial", "torsional", "lateral")):
            data[f"energy_share_{fam}"] = ("mode", self.energy_share[:, k], {"units": "1"})
        return xr.Dataset(data, coords={"mode": np.arange(1, len(self) + 1),
                                        "x": ("node", self.x, {"units": "m",
                                                               "long_name": "depth from top"})},
                          attrs={"variant": self.label, **self.attrs})


def _eig_dense(k: np.ndarray, m: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    # Shift-invert, dense: with L L^T = K - sigma M, the eigenvalues of L^-1 M L^-T are
    # 1 / (lambda - sigma); the largest ones (lowest lambda) come out to round-off.
    sigma = -1.0
    for _ in range(12):
        try:
            chol = sla.cholesky(k - sigma * m, lower=True)
            break
        except sla.LinAlgError:
            sigma *= 100.0  # an eigenvalue below sigma (unstable mode): shift further down
    else:
        raise np.linalg.LinAlgError("no shift makes K - sigma M positive definite")
    li = sla.solve_triangular(chol, m, lower=True)
    c = sla.solve_triangular(chol, li.T, lower=True)
    n = k.shape[0]
    mu, y = sla.eigh(0.5 * (c + c.T), subset_by_index=(n - count, n - 1))
    phi = sla.solve_triangular(chol, y, lower=True, trans="T")
    return sigma + 1.0 / mu, phi


def _eig_sparse(k, m, count: int) -> tuple[np.ndarray, np.ndarray]:
    vals, vecs = spla.eigsh(sp.csc_matrix(k), k=count, M=sp.csc_matrix(m), sigma=-1.0,
                            which="LM")
    return vals, vecs


def solve_modes(stiffness: sp.spmatrix, mass: sp.spmatrix, free: np.ndarray,
                families: dict[str, np.ndarray], x: np.ndarray, count: int | None = None,
                label: str = "") -> Modes:
    """Solve (3-47) on the free DOFs and classify the modes.

    Parameters
    ----------
    stiffness, mass : global [K] + [K_f] + [K_g] and [M] + [M_f]
    free : free DOF indices (boundary conditions of Section 3.4 applied by elimination)
    families : DOF indices per family (see :func:`drillstring.fem.assembly.family_of_dofs`)
    count : number of lowest modes (default: all, up to the dense limit)
    """
    kf = sp.csr_matrix(stiffness)[free][:, free]
    mf = sp.csr_matrix(mass)[free][:, free]
    if not (np.isfinite(kf.data).all() and np.isfinite(mf.data).all()):
        raise ConfigError("config: the stiffness or mass matrix holds NaN or infinite values: "
                          "a value of the configuration is beyond any physical scale (see the "
                          "plausible ranges)")
    n = free.size
    count = n if count is None else min(int(count), n)
    if count < 1:
        raise ValueError("count must be at least 1")
    if n <= _DENSE_LIMIT:
        lam, phi_f = _eig_dense(kf.toarray(), mf.toarray(), count)
    else:
        lam, phi_f = _eig_sparse(kf, mf, min(count, n - 2))
    # Mass-normalise and refine with the Rayleigh quotient (accurate for the highest modes).
    mphi = mf @ phi_f
    phi_f = phi_f / np.sqrt(np.einsum("ij,ij->j", phi_f, mphi))
    lam = np.einsum("ij,ij->j", phi_f, kf @ phi_f)
    order = np.argsort(lam)
    lam, phi_f = lam[order], phi_f[:, order]
    # a deterministic sign: the largest component of every shape is positive
    big = np.argmax(np.abs(phi_f), axis=0)
    phi_f = phi_f * np.sign(phi_f[big, np.arange(lam.size)])

    shapes = np.zeros((stiffness.shape[0], lam.size))
    shapes[free] = phi_f
    full_mass = sp.csr_matrix(mass)
    share = _energy_share(shapes, full_mass, families)
    rigid = np.abs(lam) < (2 * np.pi * RIGID_FREQUENCY_HZ) ** 2
    types = ["rigid" if r else ("axial", "torsional", "lateral")[int(np.argmax(s))]
             for r, s in zip(rigid, share, strict=True)]
    pair = _pair_lateral(lam, types, shapes, full_mass, families)
    share = _energy_share(shapes, full_mass, families)
    return Modes(eigenvalues=lam, shapes=shapes, types=types, energy_share=share, pair=pair,
                 x=np.asarray(x), label=label)


def _energy_share(shapes, mass, families) -> np.ndarray:
    """Share of phi^T M phi carried by the axial, torsional and lateral DOFs (M does not couple
    the families, so the shares add up to one)."""
    e = shapes * (mass @ shapes)
    lat = np.concatenate([families["lateral_y"], families["lateral_z"]])
    parts = np.stack([e[families["axial"]].sum(0), e[families["torsional"]].sum(0),
                      e[lat].sum(0)], axis=1)
    return parts / parts.sum(axis=1, keepdims=True)


def _pair_lateral(lam, types, shapes, mass, families, rtol: float = 1e-6) -> np.ndarray:
    """Find the degenerate lateral pairs and rotate each pair so that its first mode lies in the
    x-y plane and its second in the x-z plane (the two planes decouple by symmetry)."""
    pair = np.full(lam.size, -1)
    lat = [i for i, t in enumerate(types) if t == "lateral"]
    y = families["lateral_y"]
    n_pairs, k = 0, 0
    while k + 1 < len(lat):
        i, j = lat[k], lat[k + 1]
        if abs(lam[j] - lam[i]) <= rtol * max(abs(lam[i]), abs(lam[j])):
            basis = shapes[:, [i, j]]
            my = (mass @ basis)[y]
            energy_y = basis[y].T @ my               # 2x2 kinetic energy in the x-y plane
            _, rot = np.linalg.eigh(energy_y)
            shapes[:, [i, j]] = basis @ rot[:, ::-1]   # largest x-y energy first
            pair[[i, j]] = n_pairs
            n_pairs += 1
            k += 2
        else:
            k += 1
    return pair
