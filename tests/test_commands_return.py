"""Every command returns its exit status (0, 1 or 2): none falls off its end into None (the
design search did, after printing its result)."""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil

import pytest

from arq_bench import cli


def _commands():
    for info in pkgutil.iter_modules(cli.__path__):  # every command group of the command line
        module = importlib.import_module(f"{cli.__name__}.{info.name}")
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
