"""Putting a chosen spring into a prototype spec file, keeping its layout and comments
(:func:`arq_bench.spec.writer.rewrite_numbers` on the ``[springs]`` lines)."""

from __future__ import annotations

from pathlib import Path

from ..spec.writer import rewrite_numbers

KEYS = ("stiffness_n_m", "damping_n_s_m", "preload_n")


def write_springs(path: str | Path, values: dict[str, float], source: str, note: str, tolerances: dict | None = None):
    """Write spring values into the ``[springs]`` table of a spec file and return the reloaded spec.

    Parameters
    ----------
    path : the spec (TOML)
    values : any of ``stiffness_n_m``, ``damping_n_s_m``, ``preload_n`` (SI)
    source : provenance (``derived`` for a sizing, ``calibrated`` for an identification)
    note : provenance note (names the command that chose the value)
    tolerances : per key, a :class:`~arq_bench.spec.tolerance.Tolerance` to write with the value
        (the one the spring was sized for; else none, and the value has its source's default)
    """
    from ..spec import load_spec

    return load_spec(rewrite_numbers(path, {f"springs.{k}": v for k, v in values.items() if k in KEYS}, source,
                                     note, tolerances={f"springs.{k}": t for k, t in (tolerances or {}).items()}))
