"""Forward kinematics of the arm and hand in numpy, for pictures (MODEL.md §1, §2).

A reimplementation of ``include/ilgm/sim/kinematics.hpp`` / ``src/sim/kinematics.cpp`` (read
that header's joint-axis table): world frame W with the origin at the shoulder, x forward, y
left, z up; lengths in mu, angles in rad.

    R_WU = Ry(−flex) · Rx(−abd) · Rz(rot)              shoulder
    R_WF = R_WU · Ry(π/2 − elbow)                       elbow (forearm along x_F)
    R_WH = R_WF · Rx(−bank) · Rz(−heading) · Ry(pitch)  wrist; x_H = d, y_H = r, z_H = −p
    long finger: proximal along Ry(mcp)·x_H, distal along Ry(mcp + distal)·x_H
    thumb: T1 = R_WH · Rx(−cmc_flex) · Rz(−cmc_abd); metacarpal along y_T1, proximal along
           T1·Rz(−mcp)·y, distal along T1·Rz(−2·mcp)·y (IP = MCP; the thumb opposes the fingers)

The start posture (shoulder 0, elbow 90°, wrist 0) puts the elbow at (0, 0, −800), the wrist
at (700, 0, −800), d = +x, r = +y and the palm normal p = −z (palm down).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Tuple

import numpy as np

from .runfile import JOINT_NAMES

#: Segment names in the order of sim::Segment (thumb first, then index, middle, ring, little).
SEGMENT_NAMES = [
    "thumb_metacarpal", "thumb_proximal", "thumb_distal",
    "index_proximal", "index_distal", "middle_proximal", "middle_distal",
    "ring_proximal", "ring_distal", "little_proximal", "little_distal",
]
LONG_FINGERS = ["index", "middle", "ring", "little"]


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclass
class HandGeometry:
    """Arm and hand geometry of a configuration (keys of the "arm" group), mu.

    Hand points are stored as hand-frame vectors (d, r, 0), as ``ArmHandModel`` stores them;
    MODEL.md and the configuration write them as (r, d)."""
    upper_arm: float
    forearm: float
    knuckles_H: Dict[str, np.ndarray]      #: finger -> knuckle (d, r, 0)
    phalanges: Dict[str, Tuple[float, float]]
    thumb_base_H: np.ndarray
    thumb_lengths: Tuple[float, float, float]
    phalanx_radius: float
    palm_thickness: float

    @classmethod
    def from_config(cls, c: dict) -> "HandGeometry":
        def rd(v):
            return np.array([float(v[1]), float(v[0]), 0.0])
        return cls(
            upper_arm=float(c.get("upper_arm_length", 800.0)),
            forearm=float(c.get("forearm_length", 700.0)),
            knuckles_H={f: rd(c.get(f"knuckle_{f}_rd")) for f in LONG_FINGERS},
            phalanges={f: tuple(float(x) for x in c.get(f"phalanges_{f}")) for f in LONG_FINGERS},
            thumb_base_H=rd(c.get("thumb_base_rd", [35.0, 10.0])),
            thumb_lengths=tuple(float(x) for x in c.get("phalanges_thumb", [98, 90, 50])),
            phalanx_radius=float(c.get("phalanx_radius", 16.0)),
            palm_thickness=float(c.get("palm_thickness", 30.0)),
        )

    @classmethod
    def default(cls) -> "HandGeometry":
        """MODEL.md §2's geometry (the configuration defaults)."""
        return cls.from_config({
            "knuckle_index_rd": [67, 156], "knuckle_middle_rd": [0, 159],
            "knuckle_ring_rd": [-45, 152], "knuckle_little_rd": [-83, 144],
            "phalanges_index": [88, 77], "phalanges_middle": [108, 90],
            "phalanges_ring": [94, 84], "phalanges_little": [55, 63]})


@dataclass
class Pose:
    """Everything a picture needs of one posture (world frame, mu)."""
    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    R_WU: np.ndarray
    R_WF: np.ndarray
    R_WH: np.ndarray          #: columns d, r, −p
    segments: Dict[str, Tuple[np.ndarray, np.ndarray]]  #: name -> (start, end)
    knuckles: Dict[str, np.ndarray]
    thumb_base: np.ndarray

    @property
    def d(self) -> np.ndarray:
        return self.R_WH[:, 0]

    @property
    def r(self) -> np.ndarray:
        return self.R_WH[:, 1]

    @property
    def p(self) -> np.ndarray:
        """Palm normal (the side the fingers flex toward)."""
        return -self.R_WH[:, 2]

    @property
    def palm_centre(self) -> np.ndarray:
        """Mean of wrist, index knuckle and little knuckle (MODEL.md §2)."""
        return (self.wrist + self.knuckles["index"] + self.knuckles["little"]) / 3.0

    def palm_polygon(self) -> np.ndarray:
        """Outline of the palm: wrist, thumb base, the four knuckles, back to the wrist side;
        ``[k, 3]``."""
        return np.array([self.wrist, self.thumb_base, self.knuckles["index"],
                         self.knuckles["middle"], self.knuckles["ring"],
                         self.knuckles["little"]])

    def fingertip(self, finger: str) -> np.ndarray:
        name = "thumb_distal" if finger == "thumb" else f"{finger}_distal"
        return self.segments[name][1]


def joint_vector(q) -> np.ndarray:
    """An 18-vector of joint angles (rad) from an array or a mapping/row with JOINT_NAMES."""
    if hasattr(q, "keys") or hasattr(q, "index") and not isinstance(q, np.ndarray):
        try:
            return np.array([float(q[n]) for n in JOINT_NAMES])
        except (KeyError, TypeError):
            pass
    q = np.asarray(q, dtype=float).ravel()
    if q.size != len(JOINT_NAMES):
        raise ValueError(f"a posture has {len(JOINT_NAMES)} joint angles, got {q.size}")
    return q


def start_posture(config: dict = None) -> np.ndarray:
    """The start posture of every approach (keys start_arm_deg, start_wrist_deg; fingers at 0
    clamped into their limits — all the default limits include 0), rad."""
    c = config or {}
    q = np.zeros(len(JOINT_NAMES))
    q[0:4] = np.radians(c.get("start_arm_deg", [0.0, 0.0, 0.0, 90.0]))
    q[4:7] = np.radians(c.get("start_wrist_deg", [0.0, 0.0, 0.0]))
    return q


def forward_kinematics(q, geometry: HandGeometry = None) -> Pose:
    """The posture ``q`` (18 joint angles, rad, JOINT_NAMES order) as world-frame points."""
    g = geometry or HandGeometry.default()
    q = joint_vector(q)
    J = {n: q[i] for i, n in enumerate(JOINT_NAMES)}
    R_WU = rot_y(-J["shoulder_flex"]) @ rot_x(-J["shoulder_abd"]) @ rot_z(J["shoulder_rot"])
    R_WF = R_WU @ rot_y(np.pi / 2 - J["elbow"])
    shoulder = np.zeros(3)
    elbow = -g.upper_arm * R_WU[:, 2]
    wrist = elbow + g.forearm * R_WF[:, 0]
    R_WH = R_WF @ rot_x(-J["wrist_bank"]) @ rot_z(-J["wrist_heading"]) @ rot_y(J["wrist_pitch"])
    x_H, z_H = R_WH[:, 0], R_WH[:, 2]

    def in_hand(p_H):
        return wrist + R_WH @ p_H

    def finger_dir(a):  # cos·d + sin·p
        return np.cos(a) * x_H - np.sin(a) * z_H

    segments = {}
    knuckles = {}
    for f in LONG_FINGERS:
        k = in_hand(g.knuckles_H[f])
        prox, dist = g.phalanges[f]
        mcp, distal = J[f"{f}_mcp"], J[f"{f}_distal"]
        mid = k + prox * finger_dir(mcp)
        tip = mid + dist * finger_dir(mcp + distal)
        knuckles[f] = k
        segments[f"{f}_proximal"] = (k, mid)
        segments[f"{f}_distal"] = (mid, tip)
    T1 = R_WH @ rot_x(-J["thumb_cmc_flex"]) @ rot_z(-J["thumb_cmc_abd"])

    def thumb_dir(a):  # y of T1·Rz(−a): MCP and IP turn about −z_T1, curling toward the fingers
        return np.cos(a) * T1[:, 1] + np.sin(a) * T1[:, 0]

    base = in_hand(g.thumb_base_H)
    l0, l1, l2 = g.thumb_lengths
    mcp = base + l0 * T1[:, 1]
    ip = mcp + l1 * thumb_dir(J["thumb_mcp"])
    tip = ip + l2 * thumb_dir(2.0 * J["thumb_mcp"])
    segments["thumb_metacarpal"] = (base, mcp)
    segments["thumb_proximal"] = (mcp, ip)
    segments["thumb_distal"] = (ip, tip)
    segments = {n: segments[n] for n in SEGMENT_NAMES}
    return Pose(shoulder=shoulder, elbow=elbow, wrist=wrist, R_WU=R_WU, R_WF=R_WF, R_WH=R_WH,
                segments=segments, knuckles=knuckles, thumb_base=base)
