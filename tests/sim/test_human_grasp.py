"""The human hands grasp physically: pinch a small box, lift it, carry it, release it."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from human2locoman import geometry
from human2locoman.sim.cameras import RenderConfig
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.sim.human import HumanConfig, HumanDemonstrator
from human2locoman.sim.scene import ObjectSpec, build_model

TINY = RenderConfig(main=(16, 32), wrist=(16, 16), third_person=(16, 16))
CUBE_HALF = 0.02
LIFT = np.array([0.0, 0.0, 0.1])
CARRY = np.array([0.06, -0.05, 0.1])
TABLE = ObjectSpec("table", "box", (0.3, 0.4, 0.375), (0.6, 0.0, 0.375), fixed=True)


def cube_at(y: float) -> ObjectSpec:
    return ObjectSpec("cube", "box", (CUBE_HALF,) * 3, (0.45, y, 0.75 + CUBE_HALF), mass=0.05)


@pytest.mark.parametrize(("hand", "mode", "y"), [("right", "unimanual-right", -0.17), ("left", "bimanual", 0.17)])
def test_pinch_lift_carry_release(hand: str, mode: str, y: float) -> None:
    env = H2LEnv(EnvConfig(embodiment="human", mode=mode, render=TINY, objects=(TABLE, cube_at(y))))
    env.reset(seed=5)
    human = env.agent
    assert isinstance(human, HumanDemonstrator)

    def cube_position() -> np.ndarray:
        return env.object_pose("cube")[:3]

    start = cube_position()
    to_unified = geometry.pose_inverse(human.unified_frame)
    np.testing.assert_allclose(start, geometry.transform_points(to_unified, np.array([[0.45, y, 0.77]]))[0], atol=1e-3)
    grasp_wrist = start - human.pinch_point(hand, 2 * CUBE_HALF)
    arm = slice(6, 12) if hand == "right" else slice(12, 18)
    grip = 18 if hand == "right" else 19
    wrist_xyz = slice(0, 3) if hand == "right" else slice(6, 9)
    command = env.default_command()

    def hold(wrist: np.ndarray, grasp: float, steps: int) -> dict:
        command[arm] = [*wrist, 0.0, 0.0, 0.0]
        command[grip] = grasp
        for _ in range(steps):
            obs = env.step(command)[0]
        return obs

    hold(grasp_wrist + LIFT, 1.8, 20)
    hold(grasp_wrist, 1.8, 20)
    np.testing.assert_allclose(cube_position(), start, atol=0.005)  # the open hand went around the box
    closed = hold(grasp_wrist, 0.01, 15)
    assert human.tip_distance()[grip - 18] == pytest.approx(2 * CUBE_HALF, abs=0.01)
    assert 0.2 < closed["proprio"]["gripper"][grip - 18] < 0.6, "the grasp state reads the box between the fingers"

    lifted = hold(grasp_wrist + LIFT, 0.01, 25)
    assert cube_position()[2] - start[2] == pytest.approx(0.1, abs=0.015)
    offset_lifted = cube_position() - lifted["proprio"]["eef"][wrist_xyz]
    carried = hold(grasp_wrist + CARRY, 0.01, 25)
    offset_carried = cube_position() - carried["proprio"]["eef"][wrist_xyz]
    np.testing.assert_allclose(offset_carried, offset_lifted, atol=0.01)  # the box follows the hand

    hold(grasp_wrist + CARRY, 1.8, 25)
    assert cube_position()[2] == pytest.approx(start[2], abs=0.005), "released, the box falls back on the table"
    env.close()


def test_the_grasp_command_sets_the_free_hand_fingertip_distance() -> None:
    model = build_model("human")
    data = mujoco.MjData(model)
    human = HumanDemonstrator(model, data, HumanConfig())
    human.reset("bimanual", np.random.default_rng(0))
    pinch = human.config.pinch
    measured = []
    for grasp in (0.3, 0.9, 1.4):
        command = human.default_command()
        command[18:20] = grasp
        human.set_target(command)
        for _ in range(200):
            human.step()
        measured.append(human.state().gripper)
        np.testing.assert_allclose(human.state().gripper, grasp, atol=0.05)
    assert pinch.gripper_angle(float(human.tip_distance()[0])) == pytest.approx(measured[-1][0])
    assert np.all(np.diff(np.array(measured)[:, 0]) > 0), "a larger grasp value opens the hand"


def test_hand_landmarks_follow_the_wrist_and_the_pinch() -> None:
    model = build_model("human")
    data = mujoco.MjData(model)
    human = HumanDemonstrator(model, data)
    human.reset("bimanual", np.random.default_rng(1))
    gaps = []
    for grasp in (1.8, 0.01):
        command = human.default_command()
        command[18:20] = grasp
        human.set_target(command)
        for _ in range(200):
            human.step()
        state = human.state()
        for arm, joints in enumerate((state.right_hand_joints, state.left_hand_joints)):
            landmarks = joints.reshape(25, 3)
            np.testing.assert_allclose(landmarks[0], state.eef[6 * arm : 6 * arm + 3], atol=1e-9)  # 0 = wrist
            assert np.all(np.linalg.norm(landmarks[1:] - landmarks[0], axis=-1) < 0.2), "landmarks lie on the hand"
        gaps.append(np.linalg.norm(state.landmarks[:, 4] - state.landmarks[:, 9], axis=-1))  # thumb, index tips
    assert np.all(gaps[1] < gaps[0] - 0.05), "closing the pinch brings the thumb and index tips together"
