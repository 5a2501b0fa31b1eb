"""Command-line polish: the help states units and defaults, --quiet/--verbose anywhere, errors
are one line with a hint (a traceback only with --verbose)."""

import argparse

import pytest

from drillstring.cli import build_parser, main
from drillstring.cli.common import positive_float, positive_int


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return parser, sub.choices


def test_top_level_help_lists_every_command_and_the_units(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    commands = _subparsers()[1]
    for name in commands:
        assert name in out
    assert "SI" in out and "--quiet" in out and "--verbose" in out


@pytest.mark.parametrize("name", sorted(_subparsers()[1]))
def test_every_option_with_a_value_states_its_default(name):
    sp = _subparsers()[1][name]
    fmt = sp._get_formatter()
    help_text = sp.format_help()
    chosen = {id(a) for g in sp._mutually_exclusive_groups if g.required
              for a in g._group_actions}  # e.g. --synthetic-delta | --observed
    assert "--quiet" in help_text and "--verbose" in help_text
    for a in sp._actions:
        if not a.option_strings or a.nargs == 0 or a.required or a.help is None \
                or id(a) in chosen:
            continue
        text = fmt._get_help_string(a) % {"default": a.default}
        numeric = a.type in (int, float, positive_int, positive_float)
        if a.default not in (None, []) or numeric:  # (--set appends to [])
            assert "default" in text, (name, a.option_strings, text)


def test_quiet_and_verbose_before_or_after_the_command(capsys):
    assert main(["--quiet", "config"]) == 0
    assert main(["config", "-q"]) == 0
    p = build_parser()
    assert p.parse_args(["-v", "config"]).verbose is True
    assert p.parse_args(["config", "--verbose"]).verbose is True
    assert p.parse_args(["config"]).quiet is False
    with pytest.raises(SystemExit):
        p.parse_args(["config", "-q", "-v"])  # one or the other


def test_errors_are_one_line_with_a_hint_and_a_traceback_only_when_verbose(capsys, tmp_path):
    bad = ["config", "--set", "simulation.time_step=0.5"]
    assert main(bad) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "time_step" in err[0] and "(hint: " in err[0]
    assert main(["-v", *bad]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().splitlines()[-1].startswith("drillstring: error")


def test_the_help_lists_the_variants_the_api_knows():
    # the command's help names them without importing the analysis (start-up stays cheap)
    from drillstring.api.modes import VARIANTS
    from drillstring.api.simulation_options import FULL_VARIANTS
    from drillstring.cli.modes import VARIANT_NAMES

    assert VARIANT_NAMES == tuple(VARIANTS)
    commands = _subparsers()[1]
    for name in FULL_VARIANTS:
        assert name in commands["simulate"].format_help()
