"""Global sparse matrices, stabilizer springs (3-29) and boundary conditions (Section 3.4).

Global DOF of node n and local DOF d (0..5 = u v theta_z w theta_y theta_x): 6 n + d.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import scipy.sparse as sp

from drillstring.config import Stabilizer
from drillstring.fem.geometry import Mesh
from drillstring.fem.timoshenko import DOF, shape_functions

__all__ = [
    "assemble_matrix",
    "assemble_vector",
    "clamped_top_dofs",
    "dof",
    "dynamic_fixed_dofs",
    "family_of_dofs",
    "free_dofs",
    "stabilizer_stiffness",
]

NODE_DOFS = 6


def dof(node: int | np.ndarray, name: str) -> int | np.ndarray:
    """Global index of DOF ``name`` ('u', 'v', 'theta_z', 'w', 'theta_y', 'theta_x') at ``node``."""
    return NODE_DOFS * np.asarray(node) + DOF[name]


def _element_dofs(n_elements: int, node_dofs: int) -> np.ndarray:
    return node_dofs * np.arange(n_elements)[:, None] + np.arange(2 * node_dofs)[None, :]


def assemble_matrix(mesh: Mesh, element_matrices: np.ndarray) -> sp.csr_matrix:
    """Sum element matrices (n_el, 2d, 2d) of two-node elements with d DOFs per node (6 for
    the Timoshenko element, 2 for the axial-torsional one) into a global CSR matrix."""
    size = element_matrices.shape[-1]
    idx = _element_dofs(mesh.n_elements, size // 2)
    rows = np.repeat(idx, size, axis=1).ravel()
    cols = np.tile(idx, (1, size)).ravel()
    n = size // 2 * mesh.n_nodes
    return sp.coo_matrix((element_matrices.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def assemble_vector(mesh: Mesh, element_vectors: np.ndarray) -> np.ndarray:
    """Sum element vectors (n_el, 2d) into a global vector (d n_nodes,)."""
    size = element_vectors.shape[-1]
    out = np.zeros(size // 2 * mesh.n_nodes)
    np.add.at(out, _element_dofs(mesh.n_elements, size // 2).ravel(), element_vectors.ravel())
    return out


def stabilizer_stiffness(mesh: Mesh, stabilizers: Iterable[Stabilizer]) -> sp.csr_matrix:
    """Point springs k_stab on v and w at x_stab, Eq. (3-29), N/m.

    A stabilizer between nodes acts through the element's shape functions,
    k (N_v^T N_v + N_w^T N_w) at its local coordinate; at a node that is the plain nodal spring.
    (3-29) is printed without the restoring minus sign: the spring force is -k_stab v.
    """
    full = np.zeros((mesh.n_elements, 12, 12))
    for st in stabilizers:
        e, xi = mesh.locate(st.position)
        N, _ = shape_functions(np.array([xi]), mesh.length[e:e + 1],
                               mesh.shear_parameter[e:e + 1])
        nv, nw = N.v[0, 0], N.w[0, 0]
        full[e] += st.stiffness * (np.outer(nv, nv) + np.outer(nw, nw))
    return assemble_matrix(mesh, full)


def dynamic_fixed_dofs(mesh: Mesh) -> np.ndarray:
    """DOFs removed in dynamics and modal analysis (Section 3.4, docs/interpretation.md).

    Top: v, w, theta_y, theta_z fixed, and theta_x (the imposed top rotation is a Dirichlet
    condition carried by a lifting mode, not an eigenmode); the axial displacement u is free.
    Bit: v, w fixed.  This leaves one rigid-body eigenmode: the axial translation.
    """
    top = [dof(0, d) for d in ("v", "w", "theta_y", "theta_z", "theta_x")]
    bit = [dof(mesh.n_nodes - 1, d) for d in ("v", "w")]
    return np.array(top + bit)


def clamped_top_dofs(mesh: Mesh) -> np.ndarray:
    """DOFs fixed for the static prestress (3-45): the top is clamped (all six DOFs)."""
    return np.arange(NODE_DOFS)


def free_dofs(n_dof: int, fixed: np.ndarray) -> np.ndarray:
    """Complement of ``fixed`` in range(n_dof)."""
    mask = np.ones(n_dof, dtype=bool)
    mask[fixed] = False
    return np.flatnonzero(mask)


def family_of_dofs(n_nodes: int) -> dict[str, np.ndarray]:
    """Global DOF indices of each family: axial (u), torsional (theta_x), and lateral in the
    x-y plane (v, theta_z) and in the x-z plane (w, theta_y)."""
    nodes = np.arange(n_nodes)
    return {"axial": dof(nodes, "u"), "torsional": dof(nodes, "theta_x"),
            "lateral_y": np.sort(np.concatenate([dof(nodes, "v"), dof(nodes, "theta_z")])),
            "lateral_z": np.sort(np.concatenate([dof(nodes, "w"), dof(nodes, "theta_y")]))}
