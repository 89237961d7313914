"""LocoMan's scripted pouring demonstrator: the rolling rig turns the gripper about a world axis through eq. 1,
``h2l collect`` dispatches it, it needs cups with a handle, whole demonstrations pick up, pour and put down on
most seeds, and a demonstration is recorded as an episode that passes the checker and repeats with its seed."""

from __future__ import annotations

import os

import h5py
import mujoco
import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.data.schema import ACTION_KEYS, OTHER_KEYS, PROPRIO_KEYS
from human2locoman.data.validate import check_episode
from human2locoman.errors import ConfigError
from human2locoman.sim.scene import object_body_name
from human2locoman.tasks.collect import CollectConfig, Demonstrator
from human2locoman.tasks.operators import make_operator
from human2locoman.tasks.operators.pouring import TiltPath
from human2locoman.tasks.operators.pouring_robot import PouringOperator, RollingRig
from human2locoman.tasks.registry import make_task
from human2locoman.teleop.mapping import scaled_relative_rotation

POURING_SEED = 0
"""The seed of the tests that plan, record and repeat one demonstration (none needs it to pour)."""
POUR_SEEDS, POUR_AT_LEAST = range(4), 3
"""The robot's demonstrations must pour on at least 3 of seeds 0-3. Measured with this loop on AMD (EPYC): 20/20
(seeds 0-19); on Intel (benchmarks/RESULTS.md): 100/100 (0-99)."""


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> Demonstrator:
    config = CollectConfig(task="pouring", body="locoman", mode="bimanual", keep_failures=True, progress=False)
    demonstrator = Demonstrator(config, stage_dir=tmp_path_factory.mktemp("stage"))
    yield demonstrator
    demonstrator.close()


def test_the_rolling_rig_turns_the_gripper_about_a_world_axis_and_keeps_its_grasp_point(robot: Demonstrator) -> None:
    env = robot.env
    env.reset(seed=0)
    rig = RollingRig(env)
    axis = np.array([1.0, 0.0, 0.0])
    rig.tilts = {"left": TiltPath(axis).add(0.0, 0.0).add(1.0, 1.7)}
    reset_gripper = geometry.rpy_to_matrix(env.default_command()[15:18])
    grasp = rig.rest("left") + np.array([0.0, -0.1, 0.02])
    upright, rolled = RollingRig(env).wrist("left", grasp, 1.0), rig.wrist("left", grasp, 1.0)
    np.testing.assert_allclose(rolled[:3, 3], upright[:3, 3], atol=1e-12)
    gripper = reset_gripper @ scaled_relative_rotation(rig.idle("left")[:3, :3], rolled[:3, :3], 1.0)
    np.testing.assert_allclose(gripper, geometry.rot_x(1.7) @ reset_gripper, atol=1e-9)
    assert rig.pinch(True) > rig.pinch(False)


def test_locoman_pours_only_from_cups_with_a_handle(robot: Demonstrator) -> None:
    plan = robot.task.sample_episode(POURING_SEED)
    operator = make_operator(robot.task, plan, robot.env)
    assert operator.duration_s > 10.0 and set(operator.paths) == {"right", "left"}
    handleless = make_task("pouring", "locoman", "bimanual", object_set="ood")
    with pytest.raises(ConfigError, match="handle"):
        make_operator(handleless, handleless.sample_episode(0), robot.env)


def test_the_pour_is_planned_from_where_the_receiver_actually_stands(robot: Demonstrator) -> None:
    task, env = robot.task, robot.env
    plan = task.sample_episode(POURING_SEED)
    receiver = plan.targets["receiver"].name

    def pour_keyframes(offset: np.ndarray) -> np.ndarray:
        """The source's keyframes from the replan on, with the receiver moved by ``offset (3,)`` beforehand."""
        env.reset(seed=POURING_SEED, options={"object_poses": plan.object_poses})
        operator = make_operator(task, plan, env)
        assert isinstance(operator, PouringOperator)
        path = operator.paths[operator.pour.hand]
        nominal = [p.copy() for p in path.positions]
        operator.wrist_pose(operator.pour.hand, operator.replan_s - 0.01)
        assert all(np.array_equal(a, b) for a, b in zip(nominal, path.positions, strict=True)), "not before"
        joint = env.model.joint(f"{object_body_name(receiver)}/free")
        env.data.qpos[env.model.jnt_qposadr[joint.id] : env.model.jnt_qposadr[joint.id] + 3] += offset
        mujoco.mj_forward(env.model, env.data)
        operator.wrist_pose(operator.pour.hand, operator.replan_s)
        assert len(path.positions) == len(nominal) and len(path.times) == len(path.positions)
        return np.array(path.positions[operator._keyframes[0] :])

    offset = np.array([0.01, 0.02, 0.0])
    here, there = pour_keyframes(np.zeros(3)), pour_keyframes(offset)
    over_receiver = 3  # the source over the receiver, before it rolls
    np.testing.assert_allclose(there[over_receiver] - here[over_receiver], offset, atol=1e-5)
    np.testing.assert_allclose(there[-1], here[-1], atol=1e-9, err_msg="it puts the source back at its own spot")


def test_robot_demonstrations_pick_up_pour_and_put_down(scenes, demonstrate, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("pouring", "locoman", "bimanual")
    demonstrations = {seed: demonstrate(task, env, seed) for seed in POUR_SEEDS}
    for seed in succeed_at_least({seed: d.result for seed, d in demonstrations.items()}, POUR_AT_LEAST):
        flags = demonstrations[seed].result.flags
        firsts = [int(np.argmax(flags[:, i])) for i in range(3)]
        assert firsts[0] < firsts[1] < firsts[2], f"seed {seed}: picked up, then poured, then put down"


def test_robot_demonstration_records_a_valid_episode_and_repeats_with_its_seed(robot: Demonstrator) -> None:
    outcome = robot.run(POURING_SEED)  # kept whether or not it pours: the episode is checked, not the pour
    assert outcome.path is not None and check_episode(outcome.path) == []
    again = robot.run(POURING_SEED)  # the pour is re-planned from the simulator's state: it must repeat too
    assert again.path is not None and again.path != outcome.path
    assert np.array_equal(again.result.flags, outcome.result.flags)
    with h5py.File(outcome.path) as a, h5py.File(again.path) as b:
        for key in (ACTION_KEYS["eef"], ACTION_KEYS["gripper"], PROPRIO_KEYS["eef"], OTHER_KEYS["joint_pos"]):
            assert np.array_equal(a[key][()], b[key][()]), key
