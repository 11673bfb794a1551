"""Putting a chosen spring into a prototype spec file, keeping its layout and comments
(:func:`arq_bench.spec.writer.rewrite_numbers` on the ``[springs]`` lines)."""

from __future__ import annotations

from pathlib import Path

from ..spec.writer import rewrite_numbers

KEYS = ("stiffness_n_m", "damping_n_s_m", "preload_n")


def write_springs(path: str | Path, values: dict[str, float], source: str, note: str):
    """Write spring values into the ``[springs]`` table of a spec file and return the reloaded spec.

    Parameters
    ----------
    path : the spec (TOML)
    values : any of ``stiffness_n_m``, ``damping_n_s_m``, ``preload_n`` (SI)
    source : provenance (``derived`` for a sizing, ``calibrated`` for an identification)
    note : provenance note (names the command that chose the value)
    """
    from ..spec import load_spec

    return load_spec(rewrite_numbers(path, {f"springs.{k}": v for k, v in values.items() if k in KEYS}, source,
                                     note))
