"""Mode associations by MAC stated in the text of Section 3.7.1 (the frequencies of the
lateral tables are withheld in our copy of the thesis, but the associations are printed).

Ranks below count lateral pairs (1 = the lowest pair) in the model without its rigid mode.
"""

import numpy as np
import pytest

from drillstring import DrillString, FluidTerms

NO_FLUID = FluidTerms.none()


@pytest.fixture(scope="module")
def ds():
    return DrillString.from_config()


def associated_pairs(a, b, n_pairs):
    """For the first member of each of the first lateral pairs of ``a``: the pair of ``b`` with
    the largest MAC (pair number from 1)."""
    m = a.mac(b)
    first = [i for i in a.of_type("lateral") if a.pair[i] >= 0][: 2 * n_pairs : 2]
    b_lat = list(b.of_type("lateral"))
    return [b_lat.index(int(np.argmax(m[i]))) // 2 + 1 for i in first]


def test_prestress_association_matches_section_3_7_1(ds):
    # "The first lateral shape for the model considering the prestressed state is associated
    # with the ninth ... without the prestressed state, the second with the first, the third
    # with the second, the fourth with the eighteenth."
    a = ds.modes(None, NO_FLUID, prestress=True)
    b = ds.modes(None, NO_FLUID, prestress=False)
    assert associated_pairs(a, b, 4) == [9, 1, 2, 18]


def test_fluid_association_matches_section_3_7_1(ds):
    # "the first lateral shape for the model with fluid is associated with the second lateral
    # shape for the model without fluid, the second with the third, the third with the first,
    # the fourth with the fifth"
    a = ds.modes(None, FluidTerms())
    b = ds.modes(None, NO_FLUID)
    assert associated_pairs(a, b, 4) == [2, 3, 1, 5]


def test_added_stiffness_association_matches_section_3_7_1(ds):
    # "The first lateral shape for the model without fluid is associated with the third lateral
    # shape for the model with added fluid stiffness, the second with the first, the third with
    # the second, the fourth with the seventh"
    a = ds.modes(None, NO_FLUID)
    b = ds.modes(None, FluidTerms(mass=False))
    assert associated_pairs(a, b, 4) == [3, 1, 2, 7]


def test_added_mass_lowers_lateral_frequencies_about_20_percent_without_changing_shapes(ds):
    # "The presence of the fluid adds around 50% of mass, this is why the natural frequencies
    # are around 20% lower ... the shapes practically do not change" (Table 3.5).
    a = ds.modes(None, NO_FLUID)
    b = ds.modes(None, FluidTerms(stiffness=False))
    fa, fb = a.frequencies_of("lateral")[:5], b.frequencies_of("lateral")[:5]
    assert np.all((fb / fa > 0.74) & (fb / fa < 0.82))
    assert associated_pairs(a, b, 5) == [1, 2, 3, 4, 5]


def test_flow_speed_barely_changes_lateral_frequencies(ds):
    # Table 3.7: "the flow speed is not so important" (1.5 m/s vs 10 m/s); 1 % bound.
    from drillstring.config import with_overrides

    f = [DrillString(with_overrides(ds.config, [f"fluid.inlet_flow_velocity={u}"]))
         .modes(40).frequencies_of("lateral")[:5] for u in (1.5, 10.0)]
    assert np.allclose(f[0], f[1], rtol=1e-2)
