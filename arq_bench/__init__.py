"""arq-bench: a virtual hardware-design and test bench for the ARQ compliant-arm quadrotor.

The package follows the data flow of SPEC.md §4:

* ``arq_bench.workspace`` where a prototype's files are (its workspace folder, or the paper's
  ARQ packaged in ``arq_bench/paper_arq``);
* ``arq_bench.spec``    the prototype spec (cad/<name>.toml), validated and immutable;
* ``arq_bench.cad``     parametric meshes (trimesh) and user-supplied STL parts;
* ``arq_bench.model``   URDF generation (its freshness stamp: ``arq_bench.stamp``), obstacles;
* ``arq_bench.physics`` the only owner of PyBullet: world, rotors, compliant arms, sensors,
  inspection and rendering of what PyBullet loads;
* ``arq_bench.onboard`` the flight software of the robot; never imports PyBullet;
* ``arq_bench.rigs``, ``campaign``, ``report``, ``springs`` the test rigs, campaigns of trials,
  the validation report and spring sizing, built on the above; ``arq_bench.checks`` the
  calibration and the spring's verification, which fly the rigs; ``arq_bench.stats`` the
  statistics the report and the studies judge with;
* ``arq_bench.cli`` the command line, on top (the layers: tests/test_layers.py).
"""

from .version import __version__

# The small public API of the onboard stack, imported on first use so that `import arq_bench`
# stays light (no numpy, and never pybullet or trimesh).
_ONBOARD_API = ("characterize", "min_snap", "min_snap_waypoints", "segment_time", "recovery_target")

__all__ = ["__version__", *_ONBOARD_API]


def __getattr__(name: str):
    if name in _ONBOARD_API:
        from . import onboard

        return getattr(onboard, name)
    raise AttributeError(f"module 'arq_bench' has no attribute {name!r}")
