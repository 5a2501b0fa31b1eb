"""Reduced-order model (3-48 to 3-51): mode selection, projection and the lifting."""

import numpy as np
import pytest

from drillstring.config import axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.reduced import select_modes


@pytest.fixture(scope="module")
def model():
    return AxialTorsionalString()


def test_selection_by_type_and_count_matches_table_4_1(model):
    red = model.reduced()
    assert red.modes.types.count("rigid") == 1
    assert red.modes.types.count("torsional") == 7 and red.modes.types.count("axial") == 4


def test_selection_by_frequency_cut_off(model):
    modes = model.modes()
    cfg = with_overrides(axial_torsional_config(), ["simulation.modes.max_frequency_hz=2.5"])
    idx = select_modes(modes, cfg.simulation.modes, lateral=False)
    f = modes.frequency_hz
    assert set(idx) == {i for i in range(len(modes)) if f[i] <= 2.5}
    assert np.all(f[idx] <= 2.5)


def test_too_many_modes_is_a_clear_error(model):
    cfg = with_overrides(axial_torsional_config(), ["simulation.modes.axial=1000"])
    with pytest.raises(ValueError, match=r"simulation\.modes\.axial"):
        select_modes(model.modes(), cfg.simulation.modes, lateral=False)


def test_reduced_matrices_are_modal(model):
    red = model.reduced()
    # mass-normalised, K-orthogonal modes: M_r = I, K_r = diag(omega^2) to round-off
    assert np.allclose(red.mass, np.eye(red.size), atol=1e-10)
    lam = red.modes.eigenvalues
    assert np.allclose(red.stiffness, np.diag(lam), atol=1e-8 * lam.max())
    a, b = model.config.damping.alpha, model.config.damping.beta
    assert np.allclose(red.damping, a * red.mass + b * red.stiffness, atol=1e-10 * lam.max())


def test_lifting_is_a_rigid_rotation_and_source_is_its_damping(model):
    red = model.reduced()
    K = model.total_stiffness()
    assert np.abs(K @ red.lifting).max() < 1e-6
    # g_r = -Omega Phi^T (alpha M r): the damping torque on the rigid rotation (3-46)
    expected = -red.top_speed * model.config.damping.alpha * (
        red.basis.T @ (model.mass_matrix @ red.lifting))
    assert np.allclose(red.source, expected)
    # initial condition: uniform axial speed, carried by the rigid axial mode only
    v = red.basis @ red.initial_velocity
    u_dofs = model.dof(np.arange(model.mesh.n_nodes), "u")
    assert np.allclose(v[u_dofs], model.config.operation.initial_axial_speed, rtol=1e-9)
