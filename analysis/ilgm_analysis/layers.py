"""Layer grids, input conditions and the learned distributions (MODEL.md §5.1, §5.2).

The grids are rebuilt from a run's configuration exactly as ``src/learn/layers.cpp`` and
``src/learn/circuit.cpp`` build them. Unit numbering of a grid with code lengths (n0, n1, n2):
unit = (i0·n1 + i1)·n2 + i2, the first dimension slowest, so ``v.reshape(n0, n1, n2)`` of any
per-unit vector gives ``v[i0, i1, i2]``. Dimensions:

- H: (azimuth MER, elevation PAR, radius RAD) — the via-point offset around the object;
- R: (bank, pitch, heading) — the wrist rotation (absent when ``auto_hand_orientation``, SE1a);
- V: (v) — the virtual-finger (enclosure) value 0…1;
- A: one unit ("an object is there") unless ``affordance_sees_condition``; then one unit per
  input condition: (tilt) for ``condition = "tilt"``, (azimuth, elevation, distance) for
  ``"location"``.

Angles of grids are reported in degrees (the configuration's unit), lengths in mu.

Distributions (MODEL.md §5.2): ``N(x)_i = max(0, x_i) / Σ_j max(0, x_j)`` (uniform when every
entry is ≤ 0); p_H = N(W_AH·a), p_V = N(W_AV·a), and
p_R = N(N(W_AR·a) ⊙ N(W_HR·h) ⊙ N(W_VR·v)) for chosen H and V codes h, v (one-hot).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import pandas as pd


def evenly_spaced(n: int, first: float, last: float, single: float) -> np.ndarray:
    """Preferred values of ``n`` units from ``first`` to ``last`` (one unit: ``single``)."""
    n = int(n)
    if n < 1:
        raise ValueError("a layer dimension needs at least one unit")
    if n == 1:
        return np.array([float(single)])
    v = first + (last - first) * np.arange(n) / (n - 1)
    v[-1] = last
    return v


@dataclass
class Grid:
    """A layer grid: ``names[d]`` and ``units[d]`` of each dimension, preferred ``values[d]``."""
    layer: str
    names: List[str]
    units: List[str]
    values: List[np.ndarray]

    @property
    def shape(self) -> Tuple[int, ...]:
        return tuple(len(v) for v in self.values)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.values else 0

    def coords(self, unit: int) -> Tuple[int, ...]:
        """Grid coordinates of a unit (first dimension slowest)."""
        return tuple(int(i) for i in np.unravel_index(unit, self.shape))

    def preferred(self, unit: int) -> Dict[str, float]:
        """Preferred value of ``unit`` along every dimension, by dimension name."""
        c = self.coords(unit)
        return {n: float(v[i]) for n, v, i in zip(self.names, self.values, c)}

    def grid_position(self, d: int, value: float) -> float:
        """Fractional grid position of ``value`` along dimension ``d`` (0 for one unit)."""
        axis = self.values[d]
        if axis.size < 2:
            return 0.0
        step = (axis[-1] - axis[0]) / (axis.size - 1)
        return 0.0 if step == 0 else (value - axis[0]) / step


@dataclass
class Layers:
    """The grids of one configuration and its input conditions."""
    H: Grid
    V: Grid
    R: Optional[Grid]          #: None when the hand orients itself (SE1a)
    A: Grid
    condition_kind: str        #: none, tilt, location
    sees_condition: bool       #: A encodes the condition
    conditions: pd.DataFrame   #: one row per condition (see ``conditions_table``)
    encode_var: float = 1.0
    use_VR: bool = True
    extra: dict = field(default_factory=dict)

    @property
    def has_R(self) -> bool:
        return self.R is not None


def layers_of(config: dict) -> Layers:
    """The layer grids of a configuration (a run's ``config`` dict)."""
    c = config
    H = Grid("H", ["azimuth", "elevation", "radius"], ["deg", "deg", "mu"], [
        evenly_spaced(c["hand_locMER_code_len"], *c["hand_locMER_range_deg"],
                      0.5 * sum(c["hand_locMER_range_deg"])),
        evenly_spaced(c["hand_locPAR_code_len"], *c["hand_locPAR_range_deg"],
                      0.5 * sum(c["hand_locPAR_range_deg"])),
        evenly_spaced(c["hand_locRAD_code_len"], *c["hand_locRAD_range"],
                      c["hand_locRAD_single"]),
    ])
    V = Grid("V", ["v"], ["1"], [evenly_spaced(c["virtual_finger_code_len"], 0.0, 1.0, 0.5)])
    R = None
    if not c.get("auto_hand_orientation", False):
        R = Grid("R", ["bank", "pitch", "heading"], ["deg", "deg", "deg"], [
            evenly_spaced(c["hand_rotBANK_code_len"], *c["hand_rotBANK_range_deg"],
                          0.5 * sum(c["hand_rotBANK_range_deg"])),
            evenly_spaced(c["hand_rotPITCH_code_len"], *c["hand_rotPITCH_range_deg"],
                          0.5 * sum(c["hand_rotPITCH_range_deg"])),
            evenly_spaced(c["hand_rotHEADING_code_len"], *c["hand_rotHEADING_range_deg"], 0.0),
        ])
    kind = c.get("condition", "none")
    if kind == "none":
        grid = Grid("A", ["object"], [""], [np.array([0.0])])
    elif kind == "tilt":
        lo, hi = c["minTILT"], c["maxTILT"]
        grid = Grid("A", ["tilt"], ["deg"],
                    [evenly_spaced(c["tilt_code_len"], lo, hi, 0.5 * (lo + hi))])
    elif kind == "location":
        mer, par, rad = c["obj_locMER_range_deg"], c["obj_locPAR_range_deg"], c["obj_locRAD_range"]
        grid = Grid("A", ["azimuth", "elevation", "distance"], ["deg", "deg", "mu"], [
            evenly_spaced(c["obj_locMER_code_len"], *mer, 0.5 * sum(mer)),
            evenly_spaced(c["obj_locPAR_code_len"], *par, 0.5 * sum(par)),
            evenly_spaced(c["obj_locRAD_code_len"], *rad, 0.5 * sum(rad)),
        ])
    else:
        raise ValueError(f"unknown condition kind {kind!r} (none, tilt, location)")
    sees = bool(c.get("affordance_sees_condition", False)) and kind != "none"
    A = grid if sees else Grid("A", ["object"], [""], [np.array([0.0])])
    return Layers(H=H, V=V, R=R, A=A, condition_kind=kind, sees_condition=sees,
                  conditions=conditions_table(c, grid, kind),
                  encode_var=float(c.get("obj_encode_var", 1.0)),
                  use_VR=bool(c.get("use_VR", True)), extra={"condition_grid": grid})


def conditions_table(config: dict, grid: Grid, kind: str) -> pd.DataFrame:
    """One row per input condition (index = the condition number of ``/attempts/condition``):
    tilt_deg, azimuth_deg, elevation_deg, distance_mu of the object placement."""
    c = config
    base = {"tilt_deg": float(c.get("object_tilt_deg", 0.0)),
            "azimuth_deg": float(c.get("object_azimuth_deg", 0.0)),
            "elevation_deg": float(c.get("object_elevation_deg", -20.0)),
            "distance_mu": float(c.get("object_distance", 1300.0))}
    rows = []
    for u in range(grid.size):
        row = dict(base)
        p = grid.preferred(u)
        if kind == "tilt":
            row["tilt_deg"] = p["tilt"]
        elif kind == "location":
            row.update(azimuth_deg=p["azimuth"], elevation_deg=p["elevation"],
                       distance_mu=p["distance"])
        rows.append(row)
    df = pd.DataFrame(rows)
    df.index.name = "condition"
    return df


def affordance_code(layers: Layers, condition: Union[int, dict, None] = 0) -> np.ndarray:
    """A's input code (length A units) for a condition: its number (row of
    ``layers.conditions``), or a placement dict with any of tilt_deg, azimuth_deg,
    elevation_deg, distance_mu (also off the grid; missing entries from condition 0).
    A blind to the condition: [1] whatever the condition. Tilt: one-hot at the nearest unit.
    Location: a Gaussian bump exp(−D²/(2·obj_encode_var)) at the fractional grid position
    (obj_encode_var = 0: one-hot at the nearest unit), as ``src/learn/layers.cpp``."""
    if condition is None:
        condition = 0
    if isinstance(condition, (int, np.integer)):
        if not 0 <= int(condition) < len(layers.conditions):
            raise IndexError(f"condition {condition} out of range: {len(layers.conditions)} "
                             f"conditions")
        place = layers.conditions.iloc[int(condition)].to_dict()
    else:
        place = layers.conditions.iloc[0].to_dict()
        unknown = set(condition) - set(place)
        if unknown:
            raise KeyError(f"unknown placement fields {sorted(unknown)} (use {sorted(place)})")
        place.update({k: float(v) for k, v in condition.items()})
    A = layers.A
    a = np.zeros(A.size)
    if not layers.sees_condition:
        a[0] = 1.0
        return a
    if layers.condition_kind == "tilt":
        x = A.grid_position(0, place["tilt_deg"])
        a[int(np.clip(_lround(x), 0, A.shape[0] - 1))] = 1.0
        return a
    pos = [A.grid_position(0, place["azimuth_deg"]), A.grid_position(1, place["elevation_deg"]),
           A.grid_position(2, place["distance_mu"])]
    if layers.encode_var <= 0:
        idx = tuple(int(np.clip(_lround(p), 0, n - 1)) for p, n in zip(pos, A.shape))
        a[np.ravel_multi_index(idx, A.shape)] = 1.0
        return a
    ii = np.indices(A.shape).reshape(3, -1).T
    d2 = ((ii - np.asarray(pos)) ** 2).sum(axis=1)
    return np.exp(-d2 / (2.0 * layers.encode_var))


def _lround(x: float) -> int:
    """std::lround: halves away from zero."""
    return int(np.sign(x) * np.floor(abs(x) + 0.5))


def normalize(x) -> np.ndarray:
    """N(x) = max(0, x) / Σ max(0, x); uniform when every entry is ≤ 0 (MODEL.md §5.2)."""
    x = np.maximum(np.asarray(x, dtype=float), 0.0)
    s = x.sum()
    if not s > 0:
        return np.full(x.shape, 1.0 / x.size) if x.size else x
    return x / s


def hand_position(weights: Dict[str, np.ndarray], layers: Layers,
                  condition: Union[int, dict, None] = 0) -> np.ndarray:
    """p_H = N(W_AH·a) as an array of the H grid's shape (azimuth, elevation, radius)."""
    a = affordance_code(layers, condition)
    return normalize(weights["W_AH"] @ a).reshape(layers.H.shape)


def virtual_finger(weights: Dict[str, np.ndarray], layers: Layers,
                   condition: Union[int, dict, None] = 0) -> np.ndarray:
    """p_V = N(W_AV·a), ``[V units]``."""
    a = affordance_code(layers, condition)
    return normalize(weights["W_AV"] @ a)


def wrist_rotation(weights: Dict[str, np.ndarray], layers: Layers,
                   condition: Union[int, dict, None] = 0,
                   given: Union[str, Tuple[int, int]] = "mode") -> np.ndarray:
    """p_R as an array of the R grid's shape (bank, pitch, heading).

    ``given = "none"``: N(W_AR·a) alone (what A alone says about the wrist).
    ``given = "mode"``: conditioned on the most likely H and V units (argmax of p_H and p_V):
    N(N(W_AR·a) ⊙ N(W_HR·h) ⊙ N(W_VR·v)) with one-hot h, v (V→R only when use_VR).
    ``given = (h_unit, v_unit)``: conditioned on those units.
    Raises ValueError when the configuration has no R layer (SE1a)."""
    if layers.R is None or weights["W_AR"].shape[0] == 0:
        raise ValueError("this configuration has no R layer (automatic hand orientation, SE1a)")
    a = affordance_code(layers, condition)
    p = normalize(weights["W_AR"] @ a)
    if given != "none":
        if given == "mode":
            h = int(np.argmax(normalize(weights["W_AH"] @ a)))
            v = int(np.argmax(normalize(weights["W_AV"] @ a)))
        else:
            h, v = (int(x) for x in given)
        p = p * normalize(weights["W_HR"][:, h])
        if layers.use_VR:
            p = p * normalize(weights["W_VR"][:, v])
        p = normalize(p)
    return p.reshape(layers.R.shape)


def mode_units(weights: Dict[str, np.ndarray], layers: Layers,
               condition: Union[int, dict, None] = 0) -> Dict[str, object]:
    """The most likely H, V (and R given them) units and their preferred values."""
    a = affordance_code(layers, condition)
    h = int(np.argmax(normalize(weights["W_AH"] @ a)))
    v = int(np.argmax(normalize(weights["W_AV"] @ a)))
    out = {"h_unit": h, "v_unit": v, "H": layers.H.preferred(h), "V": layers.V.preferred(v)}
    if layers.has_R and weights["W_AR"].shape[0]:
        r = int(np.argmax(wrist_rotation(weights, layers, condition, (h, v)).ravel()))
        out.update(r_unit=r, R=layers.R.preferred(r))
    return out
