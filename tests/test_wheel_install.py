"""The whole design loop for a user's own prototype, from a built wheel, in a folder outside the
checkout (issue 11's acceptance run): init, a heavier variant, its URDFs, its springs, a rig
campaign and a quick validation beside the paper's ARQ."""

from __future__ import annotations

import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

from arq_bench.report.validate import ROWS

REPO = Path(__file__).resolve().parents[1]
BATTERY = ('mass_kg = { value = 0.299, source = "derived", inputs = ["reference.total_mass_kg", '
           '"reference.mass_without_battery_kg"], note = "1.419 kg - 1.12 kg (paper)" }')
HEAVY_BATTERY = 'mass_kg = { value = 0.450, source = "assumed", note = "3S 5200 mAh" }'


def _tree(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def test_the_design_loop_runs_from_a_built_wheel_outside_the_checkout(tmp_path):
    # Build the wheel from a copy of the sources (the build writes its own files beside them).
    src = tmp_path / "src"
    src.mkdir()
    for rel in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / rel, src / rel)
    shutil.copytree(REPO / "arq_bench", src / "arq_bench", ignore=shutil.ignore_patterns("__pycache__"))
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", str(tmp_path / "dist"), str(src)],
                   check=True, capture_output=True)
    (wheel,) = (tmp_path / "dist").glob("arq_bench-*.whl")
    site = tmp_path / "site"
    subprocess.run([*pip, "install", "--no-deps", "--target", str(site), str(wheel)], check=True, capture_output=True)
    installed = _tree(site)

    home = tmp_path / "home"
    work = tmp_path / "work"
    home.mkdir()
    work.mkdir()
    env = {"PATH": os.environ.get("PATH", ""), "HOME": str(home), "PYTHONPATH": str(site),
           "MPLCONFIGDIR": str(home / "mpl"), "PYTHONDONTWRITEBYTECODE": "1"}

    def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
        proc = subprocess.run([sys.executable, "-m", "arq_bench", *args], cwd=cwd, env=env, capture_output=True,
                              text=True, timeout=600)
        assert proc.returncode == 0, f"arq-bench {' '.join(args)}: {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
        return proc

    where = subprocess.run([sys.executable, "-c", "import arq_bench; print(arq_bench.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True, check=True).stdout
    assert where.startswith(str(site)), where  # the wheel's copy, not the checkout's

    cli("init", "proto", cwd=work)
    proto = work / "proto"
    text = (proto / "cad" / "arq.toml").read_text()
    assert text.count(BATTERY) == 1
    (proto / "cad" / "heavy.toml").write_text(text.replace(BATTERY, HEAVY_BATTERY))
    cli("urdf", "build", "--spec", "cad/heavy.toml", cwd=proto)
    cli("springs", "size", "--spec", "cad/heavy.toml", "--write", cwd=proto)
    assert 'source = "derived", note = "arq-bench springs size' in (proto / "cad" / "heavy.toml").read_text()
    run = cli("rig", "run", "wall_one_arm", "--spec", "cad/heavy.toml", "--trials", "3", "--no-progress", cwd=proto)
    assert "3 trials run" in run.stdout and "1570 g" in run.stdout
    cli("validate", "--quick", "--spec", "cad/heavy.toml", "--baseline", "cad/arq.toml", "--no-progress", cwd=proto)

    # Everything was written inside proto/, and the installed package was not touched.
    assert sorted(p.name for p in work.iterdir()) == ["proto"]
    assert _tree(site) == installed
    # The trials flew the heavy prototype: its mass is in every stored trial and in the report.
    with sqlite3.connect(proto / "results" / "rigs.sqlite") as db:
        masses = [json.loads(r)["conditions"]["vehicle_mass_kg"] for (r,) in db.execute("SELECT result FROM trials")]
    assert len(masses) == 3 and all(abs(m - 1.570) < 1e-3 for m in masses)
    report = (proto / "results" / "report-heavy" / "report.md").read_text()
    assert re.search(r"^# arq-bench validation of ARQ \(heavy\)", report, re.MULTILINE)
    assert "1570 g as built" in report and "1419 g as built" in report
    assert "against the baseline ARQ (arq)" in report
    results = json.loads((proto / "results" / "report-heavy" / "results.json").read_text())
    assert results["prototype"]["spec"] == "heavy" and results["baseline"]["prototype"]["spec"] == "arq"
    assert set(results["rows"]) == set(results["baseline"]["rows"]) == {row.name for row in ROWS}
    heavy_mass = results["rows"]["wall_one_arm"]["stats"]["vehicle_mass_kg"]["mean"]
    base_mass = results["baseline"]["rows"]["wall_one_arm"]["stats"]["vehicle_mass_kg"]["mean"]
    assert abs(heavy_mass - 1.570) < 1e-3 and abs(base_mass - 1.419) < 1e-3
