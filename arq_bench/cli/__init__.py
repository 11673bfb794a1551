"""The ``arq-bench`` command line.

Every command prints what it did and where it wrote it. Bad input gets one line,
``error: <file or field>: <reason>``, and exit status 2; a stale URDF under ``--check`` exits 1, and
so does a ``rig run`` whose success rate is below its ``--fail-under``.

One module per command group (:mod:`.model`: init and urdf; :mod:`.validate`; :mod:`.rig`;
:mod:`.studies`: envelope, design search, sensitivity; :mod:`.springs`; :mod:`.spec`;
:mod:`.control`; :mod:`.log`: a robot's logs; :mod:`.calibrate`: the spec's numbers from a log),
each with its ``add_parser``; the flags they share are declared once in
:mod:`.common`, the flags' argument types in :mod:`.args`. The top of the package's layers:
nothing in arq_bench imports it but ``arq_bench/__main__.py``.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import ArqError
from . import calibrate, control, log, model, rig, spec, springs, studies, validate
from .common import Parser

COMMAND_GROUPS = (model, validate, rig, studies, springs, spec, control, log, calibrate)
"""The command groups, in the order ``arq-bench --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="arq-bench", description="A virtual hardware-design and test bench for the ARQ, the "
                     "compliant-arm quadrotor: URDFs from a prototype spec, test rigs, spring sizing, validation.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for group in COMMAND_GROUPS:
        group.add_parser(sub, Parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; return its exit status (0 ok, 1 check failed, 2 bad input)."""
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except ArqError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def console_main() -> None:
    """Entry point of the ``arq-bench`` script."""
    from ..physics.streams import reserve_stdout_for_python

    reserve_stdout_for_python()
    try:
        status = main()
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. piped into `head`: stop quietly
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (lives until exit)
        status = 0
    sys.exit(status)
