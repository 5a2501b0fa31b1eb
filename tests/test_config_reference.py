"""The configuration reference (docs, generated at build time) covers every field of the
pydantic model with its unit, default and range."""

from typing import get_args

from pydantic import BaseModel

from drillstring.config import Config
from drillstring.output.config_reference import fields, markdown, unit_of


def _item_model(model, name):
    """The model of the entries of the list field ``name`` (None: not a list of groups)."""
    args = get_args(type(model).model_fields[name].annotation)
    return args[0] if args and isinstance(args[0], type) and issubclass(args[0], BaseModel) \
        else None


def _leaf_keys(model, prefix=""):
    for name in type(model).model_fields:
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            yield from _leaf_keys(value, f"{prefix}{name}.")
        elif isinstance(value, list) and value and isinstance(value[0], BaseModel):
            yield from _leaf_keys(value[0], f"{prefix}{name}[].")
        elif isinstance(value, list) and not value and _item_model(model, name):
            # an empty list of groups (trajectory.friction_intervals): the group's fields
            yield from (f"{prefix}{name}[].{k}" for k in _item_model(model, name).model_fields)
        else:
            yield prefix + name


def test_every_field_of_the_model_is_in_the_reference():
    keys = [f.key for f in fields()]
    assert len(keys) == len(set(keys))
    assert set(_leaf_keys(Config())) <= set(keys)
    page = markdown()
    for k in keys:
        assert f"| `{k}` |" in page


def test_every_number_has_a_unit_and_a_range():
    for f in fields():
        if f.type == "number":
            assert f.unit, f.key
        if f.type in ("number", "integer"):
            assert f.range, f.key


def test_units_and_defaults_read_from_the_descriptions():
    by_key = {f.key: f for f in fields()}
    assert by_key["material.young_modulus"].unit == "Pa"
    assert by_key["bitrock.a2"].unit == "m/(N s)"
    assert by_key["material.poisson_ratio"].range == "> -1 and < 0.5"
    assert by_key["sections[].length"].default == [1400.0, 200.0]
    assert by_key["sections[].elements"].default_axial_torsional == [105, 15]
    assert "`newton`" in by_key["simulation.scheme"].range
    assert unit_of("sections.1.outer_diameter") == "m" and unit_of("no.such") == ""
