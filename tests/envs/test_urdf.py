"""The project's Go2 URDF: loads in PyBullet and pinocchio, and both agree."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pybullet as p
import pytest
import yaml

from envs.go2.kinematics import FOOT_LINK_NAMES, JOINT_NAMES, Go2Kinematics, go2_urdf_path

FACTS = "/work/shared/reference/go2_facts.yaml"


@pytest.fixture(scope="module")
def bullet():
    cid = p.connect(p.DIRECT)
    body = p.loadURDF(go2_urdf_path(), [0, 0, 0.5], flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
    yield cid, body
    p.disconnect(cid)


def _facts():
    try:
        with open(FACTS) as fh:
            return yaml.safe_load(fh)
    except FileNotFoundError:  # pragma: no cover - figures copied below
        return None


def _joints(cid, body):
    out = {}
    for j in range(p.getNumJoints(body, physicsClientId=cid)):
        info = p.getJointInfo(body, j, physicsClientId=cid)
        out[info[1].decode()] = info
    return out


def test_total_mass_bullet_and_pinocchio(bullet):
    cid, body = bullet
    m_bullet = sum(
        p.getDynamicsInfo(body, j, physicsClientId=cid)[0] for j in range(-1, p.getNumJoints(body, physicsClientId=cid))
    )
    model = pin.buildModelFromUrdf(go2_urdf_path(), pin.JointModelFreeFlyer())
    m_pin = pin.computeTotalMass(model)
    assert m_bullet == pytest.approx(15.017, abs=0.01)
    assert m_pin == pytest.approx(15.017, abs=0.01)


def test_link_tree_and_joint_limits(bullet):
    cid, body = bullet
    joints = _joints(cid, body)
    revolute = [n for n, info in joints.items() if info[2] == p.JOINT_REVOLUTE]
    assert revolute == list(JOINT_NAMES)
    for foot in FOOT_LINK_NAMES:
        assert joints[foot.replace("_foot", "_foot_joint")][2] == p.JOINT_FIXED
    facts = _facts()
    lim = (
        facts["limits"]
        if facts
        else {
            "hip": {"lower": -1.0472, "upper": 1.0472, "effort": 23.7, "velocity": 30.1},
            "thigh_front": {"lower": -1.5708, "upper": 3.4907, "effort": 23.7, "velocity": 30.1},
            "thigh_rear": {"lower": -0.5236, "upper": 4.5379, "effort": 23.7, "velocity": 30.1},
            "calf": {"lower": -2.7227, "upper": -0.83776, "effort": 35.55, "velocity": 20.07},
        }
    )
    kin = Go2Kinematics()
    for i, name in enumerate(JOINT_NAMES):
        kind = name.split("_")[1]
        key = kind if kind != "thigh" else ("thigh_front" if name[0] == "F" else "thigh_rear")
        info = joints[name]
        for got, want in ((info[8], "lower"), (info[9], "upper"), (info[10], "effort"), (info[11], "velocity")):
            assert got == pytest.approx(lim[key][want], abs=1e-6), (name, want)
        assert kin.lower_limits[i] == pytest.approx(lim[key]["lower"], abs=1e-6)
        assert kin.upper_limits[i] == pytest.approx(lim[key]["upper"], abs=1e-6)
        assert kin.effort_limits[i] == pytest.approx(lim[key]["effort"], abs=1e-6)


def test_feet_have_unit_friction(bullet):
    cid, body = bullet
    joints = _joints(cid, body)
    for foot in FOOT_LINK_NAMES:
        j = joints[foot.replace("_foot", "_foot_joint")]
        link_index = list(joints).index(j[1].decode())
        assert p.getDynamicsInfo(body, link_index, physicsClientId=cid)[1] == pytest.approx(1.0)


@pytest.mark.parametrize("q_leg", [(0.0, 0.8, -1.5), (0.3, 0.4, -2.0), (-0.2, 1.2, -1.0)])
def test_foot_fk_agrees_between_bullet_and_pinocchio(bullet, q_leg):
    cid, body = bullet
    p.resetBasePositionAndOrientation(body, [0, 0, 0.5], [0, 0, 0, 1], physicsClientId=cid)
    joints = _joints(cid, body)
    names = list(joints)
    q = np.tile(np.asarray(q_leg), 4)
    for name, qi in zip(JOINT_NAMES, q):
        p.resetJointState(body, names.index(name), float(qi), physicsClientId=cid)
    # PyBullet's base position is the centre of mass: compare in the base link frame
    link_ids = [names.index(f.replace("_foot", "_foot_joint")) for f in FOOT_LINK_NAMES]
    states = p.getLinkStates(body, link_ids, computeForwardKinematics=1, physicsClientId=cid)
    feet_world = np.array([s[4] for s in states])
    com, com_quat = p.getBasePositionAndOrientation(body, physicsClientId=cid)
    dyn = p.getDynamicsInfo(body, -1, physicsClientId=cid)
    inv_pos, inv_quat = p.invertTransform(dyn[3], dyn[4])
    base_pos, base_quat = p.multiplyTransforms(com, com_quat, inv_pos, inv_quat)
    R = np.asarray(p.getMatrixFromQuaternion(base_quat)).reshape(3, 3)
    feet_bullet = (feet_world - np.asarray(base_pos)) @ R
    feet_pin = Go2Kinematics().foot_positions_base(q)
    assert np.abs(feet_bullet - feet_pin).max() < 1e-3
