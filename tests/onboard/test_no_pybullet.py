"""The onboard stack never imports PyBullet, directly or through another module."""

from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import arq_bench.onboard

ROOT = Path(__file__).resolve().parents[2]


def test_every_onboard_module_imports_without_pybullet():
    found = pkgutil.walk_packages(arq_bench.onboard.__path__, "arq_bench.onboard.")
    names = [m.name for m in found]
    assert "arq_bench.onboard.controller" in names and "arq_bench.onboard.detector" in names
    code = (
        "import importlib, sys\n"
        f"for name in {['arq_bench', 'arq_bench.onboard', *names]!r}:\n"
        "    importlib.import_module(name)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('pybullet', 'trimesh'))\n"
        "bad += [m for m in sys.modules\n"
        "        if m.startswith(('arq_bench.physics', 'arq_bench.model'))]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_top_level_package_is_light():
    code = (
        "import sys, arq_bench\n"
        "arq_bench.characterize, arq_bench.min_snap\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('pybullet', 'trimesh')))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert proc.returncode == 0 and proc.stdout.strip() == "[]", proc.stdout + proc.stderr
