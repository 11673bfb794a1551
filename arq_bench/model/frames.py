"""Frames read back from a URDF file: where the rotor, Hall and magnet frames sit.

The physics loads the URDF with its fixed frame links merged into their parents (12 links
fewer to step), so the frames' poses are read from the file itself: each fixed joint's origin
in its parent link, and each parent's joint origin in the base.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Frame:
    name: str
    parent: str  # the moving link that carries it ("base" or "arm_i")
    position_in_base: tuple[float, float, float]  # with every joint at zero


def _origin(joint: ET.Element) -> tuple[tuple[float, float, float], float]:
    o = joint.find("origin")
    xyz = tuple(float(v) for v in (o.get("xyz", "0 0 0").split())) if o is not None else (0.0, 0.0, 0.0)
    rpy = tuple(float(v) for v in (o.get("rpy", "0 0 0").split())) if o is not None else (0.0, 0.0, 0.0)
    if abs(rpy[0]) > 1e-12 or abs(rpy[1]) > 1e-12:
        raise ValueError(f"joint {joint.get('name')}: only yaw rotations are supported")
    return xyz, rpy[2]


def fixed_frames(urdf: str | Path) -> dict[str, Frame]:
    """Every link hanging on a fixed joint below the base or an arm link, by name."""
    root = ET.parse(str(urdf)).getroot()
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    out = {}
    for child, joint in joints.items():
        parent = joint.find("parent").get("link")
        if joint.get("type") != "fixed" or child.startswith("arm_"):
            continue
        xyz, _ = _origin(joint)
        if parent == "base":
            out[child] = Frame(child, "base", xyz)
            continue
        pxyz, pyaw = _origin(joints[parent])
        c, s = math.cos(pyaw), math.sin(pyaw)
        pos = (pxyz[0] + c * xyz[0] - s * xyz[1], pxyz[1] + s * xyz[0] + c * xyz[1], pxyz[2] + xyz[2])
        out[child] = Frame(child, parent, pos)
    return out
