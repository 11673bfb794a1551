"""Test helpers: edited copies of the default prototype spec, and the commands that read one with
the check that a bad one is refused (one line, exit 2, nothing written)."""

from __future__ import annotations

import re
from pathlib import Path

from arq_bench.cli import main
from arq_bench.workspace import MARKER, default_spec_path

EFFECTS = ("imu_clipping", "gyro_attitude", "gyro_lowpass", "ekf_odometry", "mocap_link", "motor_electrical",
           "rotor_drag")
"""The spec's [fidelity] switches (the paper ARQ has them all on)."""


def effects_off(overrides: dict | None = None):
    """The paper ARQ with every [fidelity] effect off (the base model the tests of each part pin
    down), and any further dotted overrides (e.g. one effect back on)."""
    from arq_bench.spec import load_spec

    return load_spec(None, {**{f"fidelity.{k}": False for k in EFFECTS}, **(overrides or {})})


def edit_spec(tmp_path: Path, *substitutions: tuple[str, str], name: str = "proto.toml") -> Path:
    """A copy of the paper ARQ's spec in tmp_path/cad with regex substitutions applied (each must
    hit); tmp_path is made a workspace (its marker file), so the spec's URDFs go to tmp_path/urdf."""
    text = default_spec_path().read_text()
    for pattern, repl in substitutions:
        text, n = re.subn(pattern, repl, text, flags=re.MULTILINE)
        assert n >= 1, f"pattern {pattern!r} not found in cad/arq.toml"
    (tmp_path / MARKER).touch()
    (tmp_path / "cad").mkdir(exist_ok=True)
    path = tmp_path / "cad" / name
    path.write_text(text)
    return path


SPEC_COMMANDS = (
    ["urdf", "build", "--spec", "{f}"],
    ["urdf", "inspect", "--spec", "{f}"],
    ["springs", "size", "--spec", "{f}"],
    ["springs", "verify", "--spec", "{f}"],
    ["springs", "identify", "--spec", "{f}"],
    ["rig", "run", "wall_one_arm", "--spec", "{f}", "--trials", "1"],
    ["validate", "--quick", "--spec", "{f}"],
    ["validate", "--quick", "--baseline", "{f}"],
    ["calibrate", "--log", str(Path(__file__).resolve().parent / "data" / "px4-logs" / "sample_px4_events.ulg"),
     "--spec", "{f}"],
)
"""Every command that reads a prototype spec, with the spec to read as {f}."""


def snapshot(root: Path) -> dict[str, int]:
    """Every path under root with its modification time: what a command must leave as it was."""
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in root.rglob("*")}


def refused(ws: Path, capsys, argv: list[str], says: str) -> None:
    """Run a command in workspace ws and check that it refused: exit 2, nothing on stdout, one line
    on stderr (``error: ...`` containing ``says``, no traceback), nothing under ws written."""
    capsys.readouterr()
    before = snapshot(ws)
    status = main([*argv, "--project", str(ws)] if argv[0] != "init" else argv)
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if line.strip()]
    assert status == 2, (argv, out, err)
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, (argv, err)
    assert says in lines[0], (argv, lines[0])
    assert out == ""
    assert snapshot(ws) == before, f"{argv} wrote something"
