"""Every command returns its exit status (0, 1 or 2): none falls off its end into None (the
design search did, after printing its result)."""

from __future__ import annotations

import ast
import inspect

import pytest

from arq_bench import cli
from arq_bench.springs import cli as springs_cli


def _commands():
    for module in (cli, springs_cli):
        for name, fn in vars(module).items():
            if (name.startswith("_cmd_") or name.startswith("cmd_")) and inspect.isfunction(fn):
                yield f"{module.__name__}.{name}", fn


@pytest.mark.parametrize("name,fn", list(_commands()), ids=lambda x: x if isinstance(x, str) else "")
def test_every_command_ends_in_a_return(name, fn):
    body = ast.parse(inspect.getsource(fn).lstrip()).body[0].body
    last = body[-1]
    assert isinstance(last, (ast.Return, ast.Raise)) and (not isinstance(last, ast.Return) or last.value is not None), \
        f"{name} can end without returning its exit status"


def test_there_are_commands_to_check():
    assert len(list(_commands())) >= 10
