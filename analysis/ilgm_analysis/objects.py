"""The target objects of MODEL.md §3 as geometry for pictures and checks.

Conventions as in the simulation (``include/ilgm/sim/object.hpp``): the object frame O has its
origin at the object centre. Sphere: any orientation. Cylinder: its axis is local z; the rod
("cylinder") lies left–right at tilt 0 (R_rest = Rx(−90°) maps local z to world +y); the coin
lies flat (axis = world z, R_rest = I). Box (plate, cube): half extents along local x, y, z,
aligned with the world at tilt 0 (plate_size = forward, left, up). Tilt turns the object about
the forward axis x: R_WO = Rx(tilt) · R_rest. The centre is distance · u(azimuth, elevation)
from the shoulder, u(a, b) = (cos b cos a, −cos b sin a, sin b) (MODEL.md §1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np



def rot_x(a: float) -> np.ndarray:
    """Rotation by ``a`` rad about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


@dataclass
class ObjectModel:
    name: str                 #: sphere, cylinder, coin, plate, cube
    shape: str                #: sphere, cylinder, box
    radius: float = 0.0       #: sphere, cylinder
    half_length: float = 0.0  #: cylinder, along local z
    half_extents: Optional[np.ndarray] = None  #: box
    R_rest: np.ndarray = None

    @classmethod
    def from_config(cls, c: dict) -> "ObjectModel":
        name = c.get("object", "sphere")
        if name == "sphere":
            return cls(name, "sphere", radius=float(c["sphere_radius"]), R_rest=np.eye(3))
        if name == "cylinder":
            return cls(name, "cylinder", radius=float(c["cylinder_radius"]),
                       half_length=0.5 * float(c["cylinder_length"]), R_rest=rot_x(-np.pi / 2))
        if name == "coin":
            return cls(name, "cylinder", radius=float(c["coin_radius"]),
                       half_length=0.5 * float(c["coin_thickness"]), R_rest=np.eye(3))
        if name == "plate":
            return cls(name, "box", half_extents=0.5 * np.asarray(c["plate_size"], float),
                       R_rest=np.eye(3))
        if name == "cube":
            return cls(name, "box", half_extents=np.full(3, 0.5 * float(c["cube_side"])),
                       R_rest=np.eye(3))
        raise ValueError(f"unknown object {name!r} (sphere, cylinder, coin, plate, cube)")

    def describe(self) -> str:
        if self.shape == "sphere":
            return f"{self.name} r={self.radius:g}"
        if self.shape == "cylinder":
            return f"{self.name} r={self.radius:g} length={2 * self.half_length:g}"
        return f"{self.name} {' x '.join(f'{2 * h:g}' for h in self.half_extents)}"


@dataclass
class ObjectPose:
    centre: np.ndarray   #: mu, world frame
    R_WO: np.ndarray     #: object frame -> world


def direction(azimuth: float, elevation: float) -> np.ndarray:
    """u(α, β) = (cosβ cosα, −cosβ sinα, sinβ) (rad; α > 0 to the right, β > 0 up)."""
    return np.array([np.cos(elevation) * np.cos(azimuth), -np.cos(elevation) * np.sin(azimuth),
                     np.sin(elevation)])


def place(obj: ObjectModel, tilt: float, azimuth: float, elevation: float,
          distance: float) -> ObjectPose:
    """The object's pose for a placement (angles in rad, distance in mu), e.g. from a row of
    ``RunFile.postures()`` (object_tilt, object_azimuth, object_elevation, object_distance)."""
    return ObjectPose(distance * direction(azimuth, elevation), rot_x(tilt) @ obj.R_rest)


def place_from_posture(obj: ObjectModel, row) -> ObjectPose:
    return place(obj, float(row["object_tilt"]), float(row["object_azimuth"]),
                 float(row["object_elevation"]), float(row["object_distance"]))


def signed_distance(obj: ObjectModel, pose: ObjectPose, p_W) -> np.ndarray:
    """Signed distance (mu) from points ``p_W`` (``[..., 3]``) to the surface: > 0 outside."""
    p = (np.asarray(p_W, float) - pose.centre) @ pose.R_WO  # to the object frame
    if obj.shape == "sphere":
        return np.linalg.norm(p, axis=-1) - obj.radius
    if obj.shape == "cylinder":
        rho = np.hypot(p[..., 0], p[..., 1])
        d = np.stack([rho - obj.radius, np.abs(p[..., 2]) - obj.half_length], axis=-1)
        return np.linalg.norm(np.maximum(d, 0.0), axis=-1) + np.minimum(d.max(axis=-1), 0.0)
    q = np.abs(p) - obj.half_extents
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def segment_distance(obj: ObjectModel, pose: ObjectPose, a, b, samples: int = 401) -> float:
    """Minimum of the signed distance along the segment a..b (dense sampling; within
    |b − a| / (samples − 1) of the exact minimum because the SDF is 1-Lipschitz)."""
    t = np.linspace(0.0, 1.0, samples)[:, None]
    pts = np.asarray(a, float) + t * (np.asarray(b, float) - np.asarray(a, float))
    return float(signed_distance(obj, pose, pts).min())


def surface_mesh(obj: ObjectModel, pose: ObjectPose, n: int = 40) -> List[tuple]:
    """Surfaces for ``Axes3D.plot_surface``: a list of (X, Y, Z) grids in the world frame."""
    out = []

    def to_world(P):  # P: [..., 3] in O
        W = P @ pose.R_WO.T + pose.centre
        return W[..., 0], W[..., 1], W[..., 2]

    if obj.shape == "sphere":
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2))
        P = obj.radius * np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1)
        out.append(to_world(P))
    elif obj.shape == "cylinder":
        u, z = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(-1, 1, 2) * obj.half_length)
        P = np.stack([obj.radius * np.cos(u), obj.radius * np.sin(u), z], -1)
        out.append(to_world(P))
        for s in (-1, 1):
            u, r = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, obj.radius, 2))
            P = np.stack([r * np.cos(u), r * np.sin(u), np.full_like(u, s * obj.half_length)], -1)
            out.append(to_world(P))
    else:
        h = obj.half_extents
        g = np.linspace(-1, 1, 2)
        for axis in range(3):
            for s in (-1, 1):
                a, b = np.meshgrid(g, g)
                P = np.zeros(a.shape + (3,))
                others = [i for i in range(3) if i != axis]
                P[..., axis] = s * h[axis]
                P[..., others[0]] = a * h[others[0]]
                P[..., others[1]] = b * h[others[1]]
                out.append(to_world(P))
    return out
