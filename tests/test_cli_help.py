"""Every option of every subcommand explains itself: help text, and its default when it has
one (a test walks the parser, as python-control's kwargs test walks its functions)."""

from __future__ import annotations

import argparse

import pytest

from asv_jsbsim.cli import build_parser


def _subparsers(ap: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in ap._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


PARSER = build_parser()
SUBCOMMANDS = _subparsers(PARSER)


def test_every_subcommand_has_help():
    for action in PARSER._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            assert set(helps) == set(SUBCOMMANDS)
            assert all(helps.values()), helps


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_every_option_has_help_and_its_default(name):
    for action in SUBCOMMANDS[name]._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help and action.help.strip(), (name, action.dest)
        if action.option_strings and not isinstance(
                action, argparse._StoreTrueAction | argparse._StoreFalseAction |
                argparse._CountAction | argparse._AppendAction) and action.default not in (
                None, argparse.SUPPRESS):
            assert "default" in action.help, (name, action.dest, action.help)
        if action.option_strings and action.default is None and action.nargs != 0:
            assert "default" in action.help or action.required, (name, action.dest)
