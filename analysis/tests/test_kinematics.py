"""The numpy forward kinematics against known postures (MODEL.md §2, the joint-axis table of
include/ilgm/sim/kinematics.hpp), and against the engine: every stored final posture of a
successful grasp must touch the object it was recorded with."""

import math

import numpy as np
import pytest

from ilgm_analysis import JOINT_NAMES, kinematics as kin, objects as obj

J = {n: i for i, n in enumerate(JOINT_NAMES)}
X, Y, Z = np.eye(3)


def posture(**deg):
    q = kin.start_posture()
    for name, value in deg.items():
        q[J[name]] = math.radians(value)
    return q


def test_start_posture():
    p = kin.forward_kinematics(kin.start_posture())
    np.testing.assert_allclose(p.elbow, [0, 0, -800], atol=1e-9)
    np.testing.assert_allclose(p.wrist, [700, 0, -800], atol=1e-9)
    np.testing.assert_allclose(p.d, X, atol=1e-12)   # distal = forward
    np.testing.assert_allclose(p.r, Y, atol=1e-12)   # thumb side = left (right hand)
    np.testing.assert_allclose(p.p, -Z, atol=1e-12)  # palm down
    # Open flat hand: index tip = wrist + (156 + 88 + 77) d + 67 r (MODEL.md §2).
    np.testing.assert_allclose(p.fingertip("index"), [700 + 321, 67, -800], atol=1e-9)
    np.testing.assert_allclose(p.fingertip("little"), [700 + 144 + 55 + 63, -83, -800], atol=1e-9)
    # Thumb at zero: base (r, d) = (35, 10), then 98 + 90 + 50 radially outward.
    np.testing.assert_allclose(p.fingertip("thumb"), [710, 35 + 238, -800], atol=1e-9)
    np.testing.assert_allclose(p.palm_centre, [700 + (156 + 144) / 3, (67 - 83) / 3, -800])


def test_arm_postures():
    p = kin.forward_kinematics(np.zeros(18))  # arm straight down
    np.testing.assert_allclose(p.wrist, [0, 0, -1500], atol=1e-9)
    p = kin.forward_kinematics(posture(shoulder_flex=90, elbow=0))  # straight forward
    np.testing.assert_allclose(p.elbow, [800, 0, 0], atol=1e-9)
    np.testing.assert_allclose(p.wrist, [1500, 0, 0], atol=1e-9)
    p = kin.forward_kinematics(posture(shoulder_abd=90, elbow=0))  # out to the right
    np.testing.assert_allclose(p.wrist, [0, -1500, 0], atol=1e-9)
    p = kin.forward_kinematics(posture(shoulder_rot=90))  # internal rotation: forearm left
    np.testing.assert_allclose(p.wrist, [0, 700, -800], atol=1e-9)


def test_wrist_and_finger_axes():
    p = kin.forward_kinematics(posture(wrist_pitch=90))  # flexion: d turns toward p (down)
    np.testing.assert_allclose(p.d, -Z, atol=1e-12)
    p = kin.forward_kinematics(posture(wrist_bank=-90))  # thumb up, palm facing left
    np.testing.assert_allclose(p.r, Z, atol=1e-12)
    np.testing.assert_allclose(p.p, Y, atol=1e-12)
    p = kin.forward_kinematics(posture(wrist_bank=-180))  # palm up
    np.testing.assert_allclose(p.p, Z, atol=1e-12)
    p = kin.forward_kinematics(posture(wrist_heading=90))  # ulnar deviation: d toward -r
    np.testing.assert_allclose(p.d, -Y, atol=1e-12)
    p = kin.forward_kinematics(posture(index_mcp=90))  # proximal phalanx along p
    a, b = p.segments["index_proximal"]
    np.testing.assert_allclose(b - a, [0, 0, -88], atol=1e-9)
    p = kin.forward_kinematics(posture(middle_mcp=45, middle_distal=45))
    a, b = p.segments["middle_distal"]
    np.testing.assert_allclose(b - a, [0, 0, -90], atol=1e-9)
    p = kin.forward_kinematics(posture(thumb_cmc_flex=90))  # thumb swings toward p
    a, b = p.segments["thumb_metacarpal"]
    np.testing.assert_allclose((b - a) / 98, -Z, atol=1e-12)
    p = kin.forward_kinematics(posture(thumb_cmc_abd=90))  # thumb turns toward d
    a, b = p.segments["thumb_metacarpal"]
    np.testing.assert_allclose((b - a) / 98, X, atol=1e-12)
    # MCP 45 and IP = MCP: the thumb curls toward the fingers (d), as the engine's thumb does
    # since it opposes them (src/sim/kinematics.cpp, MCP/IP about -z_T1).
    p = kin.forward_kinematics(posture(thumb_mcp=45))
    a, b = p.segments["thumb_distal"]
    np.testing.assert_allclose((b - a) / 50, X, atol=1e-12)
    # Segment lengths never change.
    q = np.random.default_rng(0).uniform(-1.5, 1.5, 18)
    p = kin.forward_kinematics(q)
    lengths = {n: np.linalg.norm(b - a) for n, (a, b) in p.segments.items()}
    assert lengths["index_proximal"] == pytest.approx(88) and lengths["ring_distal"] == pytest.approx(84)
    assert lengths["thumb_proximal"] == pytest.approx(90)
    assert np.linalg.norm(p.wrist - p.elbow) == pytest.approx(700)


def test_objects_rest_orientation():
    cfg = {"object": "cylinder", "cylinder_radius": 100.0, "cylinder_length": 700.0}
    rod = obj.ObjectModel.from_config(cfg)
    pose = obj.place(rod, 0.0, 0.0, 0.0, 1000.0)
    np.testing.assert_allclose(pose.centre, [1000, 0, 0])
    assert obj.signed_distance(rod, pose, [1000, 349, 0]) == pytest.approx(-1)  # along y
    assert obj.signed_distance(rod, pose, [1000, 0, 99]) == pytest.approx(-1)
    up = obj.place(rod, math.pi / 2, 0.0, 0.0, 1000.0)  # tilt 90: stands vertical
    assert obj.signed_distance(rod, up, [1000, 0, 349]) == pytest.approx(-1)
    coin = obj.ObjectModel.from_config({"object": "coin", "coin_radius": 100.0,
                                        "coin_thickness": 50.0})
    flat = obj.place(coin, 0.0, math.radians(30), math.radians(-20), 1300.0)
    u = np.array([math.cos(math.radians(-20)) * math.cos(math.radians(30)),
                  -math.cos(math.radians(-20)) * math.sin(math.radians(30)),
                  math.sin(math.radians(-20))])
    np.testing.assert_allclose(flat.centre, 1300 * u)
    assert obj.signed_distance(coin, flat, flat.centre + [0, 0, 30]) == pytest.approx(5)
    box = obj.ObjectModel.from_config({"object": "plate", "plate_size": [150, 150, 30]})
    b = obj.place(box, 0, 0, 0, 500)
    assert obj.signed_distance(box, b, [500, 0, 20]) == pytest.approx(5)
    assert obj.signed_distance(box, b, [500 + 75 + 3, 75 + 4, 0]) == pytest.approx(5)


def test_engine_postures_touch_their_object(se1a):
    """Cross-check of this module and objects.py against the engine: a successful grasp has at
    least 2 contacts (palm included), the fingers stopped closing at contact, so some phalanx
    capsule lies on the object surface (within contact_tolerance), none lies deep inside, and
    the object centre is on the palm side of the hand."""
    post = se1a.postures()
    assert len(post) > 0
    for _, row in post.iterrows():
        rf = se1a.run(row["key"])
        c = rf.config
        geo = kin.HandGeometry.from_config(c)
        pose = kin.forward_kinematics(row, geo)
        model = obj.ObjectModel.from_config(c)
        opose = obj.place_from_posture(model, row)
        gaps = [obj.segment_distance(model, opose, a, b) - geo.phalanx_radius
                for a, b in pose.segments.values()]
        tol = c["contact_tolerance"]
        assert min(gaps) <= tol + 1.0, (row["key"], row["attempt"], min(gaps))
        # A wrong frame or sign would put fingers tens of mu into or away from the object.
        assert min(gaps) > -3 * geo.phalanx_radius, (row["key"], row["attempt"], min(gaps))
        assert np.dot(opose.centre - pose.palm_centre, pose.p) > 0
