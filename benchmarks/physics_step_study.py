"""Choosing the physics step: a 2 m/s one-arm wall impact at 1, 2, 4 and 8 kHz.

For the rigid and the compliant robot (gravity off, arm 1 pointing at the wall), prints the
deepest cage penetration, the contact duration, the rebound coefficient, the largest arm
compression and the wall time, so the 1 kHz results can be read against the converged ones.

    python benchmarks/physics_step_study.py
"""

import math
import time

from arq_bench.physics.client import pb
from arq_bench.physics.world import REPO_URDF_DIR, Obstacle, World
from arq_bench.spec import load_spec

spec=load_spec()
wall=str(REPO_URDF_DIR/'obstacles'/'wall.urdf')
for variant in ("rigid","compliant"):
  for hz in (1000, 2000, 4000, 8000):
    sp=load_spec(overrides={"rates.physics_hz": float(hz), "rates.inner_loop_hz": 500.0 if hz>=500 else hz, "imu.rate_hz": 500.0})
    with World(sp, variant=variant, obstacles=(Obstacle(wall,(0.5,0,0)),), start_position=(0,0,1.0), start_yaw=math.radians(45), hover_start=False) as w:
        c,b=w.client,w.body
        pb.setGravity(0,0,0,physicsClientId=c)
        pb.resetBaseVelocity(b,(2.0,0,0),(0,0,0),physicsClientId=c)
        pen=0; t0=None; t1=None; qmax=0
        t=time.perf_counter()
        for _k in range(int(0.4*hz)):
            w.step()
            cps=pb.getContactPoints(b,w.obstacles[0],physicsClientId=c)
            if cps:
                pen=min(pen, min(p[8] for p in cps)); t1=w.t
                if t0 is None: t0=w.t
            if w.arm_joints: qmax=max(qmax, max(w.arms.compression))
        v=pb.getBaseVelocity(b,physicsClientId=c)[0][0]
        print(variant, hz, 'pen mm %.2f'%(pen*1e3), 'contact ms %.1f'%((t1-t0)*1e3 if t0 else 0), 'rebound %.3f'%(-v/2), 'qmax mm %.2f'%(qmax*1e3), 'wall s %.2f'%(time.perf_counter()-t))
