"""arq-bench: a virtual hardware-design and test bench for the ARQ compliant-arm quadrotor.

The package follows the data flow of SPEC.md §4:

* ``arq_bench.spec``    the prototype spec (cad/arq.toml), validated and immutable;
* ``arq_bench.cad``     parametric meshes (trimesh) and user-supplied STL parts;
* ``arq_bench.model``   URDF generation, inspection and rendering;
* ``arq_bench.physics`` the only owner of PyBullet: world, rotors, compliant arms, sensors;
* ``arq_bench.onboard`` the flight software of the robot; never imports PyBullet.
"""

__version__ = "0.1.0"
