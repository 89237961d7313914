"""Shoe rack organisation: placements for many seeds, the success detector on teleported states, task score."""

from __future__ import annotations

import itertools
import os

import numpy as np
import pytest
from conftest import teleport_object

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.errors import ConfigError
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.sim.scene import object_body_name
from human2locoman.tasks.base import FALLEN_M
from human2locoman.tasks.registry import load_config, make_task
from human2locoman.tasks.shoe_rack import ShoeRack, footprint_extents

CASES = list(itertools.product(("human", "locoman"), ("unimanual-right", "unimanual-left", "bimanual")))


def teleport(env: H2LEnv, name: str, pose: np.ndarray) -> None:
    """Put free object ``name`` at world ``pose (6,)`` at rest."""
    joint = env.model.joint(f"{object_body_name(name)}/free")
    address, dof = env.model.jnt_qposadr[joint.id], env.model.jnt_dofadr[joint.id]
    env.data.qpos[address : address + 3] = pose[:3]
    env.data.qpos[address + 3 : address + 7] = geometry.rpy_to_quat(pose[3:])
    env.data.qvel[dof : dof + 6] = 0.0


def rollout(task: ShoeRack, env: H2LEnv, plan, command: np.ndarray, steps: int, poses=None):  # type: ignore[no-untyped-def]
    """Reset to ``plan``, teleport ``poses``, hold ``command`` for ``steps`` while the monitor scores."""
    env.reset(seed=plan.seed, options={"object_poses": plan.object_poses})
    for name, pose in (poses or {}).items():
        teleport(env, name, pose)
    monitor = task.monitor()
    for _ in range(steps):
        env.step(command)
        monitor.update(*task.conditions(env, plan))
    return monitor.result()


def in_line(task: ShoeRack, plan, index: int, dx: float = 0.0, yaw: float = 0.0) -> dict[str, np.ndarray]:  # type: ignore[no-untyped-def]
    shoe = plan.targets["shoes"][index]
    pose = plan.object_poses[shoe.name].copy()
    pose[0], pose[5] = plan.targets["line_x"][index] + dx, yaw
    return {shoe.name: pose}


@pytest.mark.parametrize(("body", "mode"), CASES)
def test_every_seed_places_the_shoes_on_their_levels_out_of_line_and_apart(body: str, mode: str) -> None:
    task = make_task("shoe_rack", body, mode)
    assert isinstance(task, ShoeRack)
    rack = task.rack
    for seed in range(150):
        plan = task.sample_episode(seed)
        shoes = plan.targets["shoes"]
        assert {s.name for s in shoes} <= set(plan.object_poses) and len({s.name[:-5] for s in shoes}) <= 2
        boxes = []
        for index, (shoe, line, level, (low_y, high_y)) in enumerate(
            zip(shoes, plan.targets["line_x"], itertools.cycle(task.levels), itertools.cycle(task.y_ranges))
        ):
            pose = plan.object_poses[shoe.name]
            extents = footprint_extents(shoe, pose[5])
            assert pose[2] == pytest.approx(level + shoe.half_height)
            assert rack.front_x < pose[0] < rack.front_x + rack.depth
            assert low_y - 1e-9 <= pose[1] - extents[1] and pose[1] + extents[1] <= high_y + 1e-9
            if index == 0:
                assert line - pose[0] > task.alignment.push and abs(pose[5]) > task.alignment.yaw
            elif mode != "bimanual":
                assert line - pose[0] > task.alignment.distance and abs(pose[5]) > task.alignment.yaw
            boxes.append((pose[:2], extents))
        if mode == "bimanual":
            (a, ea), (b, eb) = boxes
            assert abs(a[1] - b[1]) >= ea[1] + eb[1]
        again = task.sample_episode(seed)
        assert all(np.array_equal(again.object_poses[k], v) for k, v in plan.object_poses.items())
    if mode == "unimanual-left":
        right = make_task("shoe_rack", body, "unimanual-right")
        assert task.rack.center_y == pytest.approx(-right.rack.center_y)  # type: ignore[attr-defined]
        for (low, high), (right_low, right_high) in zip(task.y_ranges, right.y_ranges, strict=True):  # type: ignore[attr-defined]
            assert (low, high) == pytest.approx((-right_high, -right_low))


def test_object_sets_follow_the_paper_protocol() -> None:
    robot, human, ood = (make_task("shoe_rack", "human", "bimanual", object_set=s) for s in ("robot", "human", "ood"))
    names = [{shoe.name for shoe in t.shoes} for t in (robot, human, ood)]  # type: ignore[attr-defined]
    assert names[0] < names[1] and not names[2] & names[1]
    assert len(robot.pairs) + len(ood.pairs) == 3  # type: ignore[attr-defined]  # the paper's three pairs
    looks = lambda t: {(s.size, s.rgba) for s in t.shoes}  # noqa: E731
    assert not looks(ood) & looks(human)


def test_bad_configs_are_config_errors() -> None:
    config = load_config("shoe_rack")
    with pytest.raises(ConfigError, match="unknown object set"):
        ShoeRack(config, "human", "bimanual", "nope")
    broken = {**config, "sets": {**config["sets"], "robot": ["glass_slipper"]}}
    with pytest.raises(ConfigError, match="glass_slipper"):
        ShoeRack(broken, "human", "bimanual", "robot")
    with pytest.raises(ConfigError, match="out_range"):
        ShoeRack({**config, "out_range": [0.01, 0.02]}, "human", "bimanual", "robot")
    scenes = {"human": {"bimanual": {**config["scenes"]["human"]["bimanual"], "level": 7}}}
    with pytest.raises(ConfigError, match="level 7"):
        ShoeRack({**config, "scenes": scenes}, "human", "bimanual", "robot")


@pytest.fixture(scope="module")
def human_unimanual() -> tuple[ShoeRack, H2LEnv]:
    task = make_task("shoe_rack", "human", "unimanual-right")
    env = H2LEnv(EnvConfig.quick("human", "unimanual-right", objects=task.objects()), render_mode=None)
    yield task, env  # type: ignore[misc]
    env.close()


def lowered_hand(env: H2LEnv, task: ShoeRack) -> np.ndarray:
    """The default command with the right wrist down at the lower level (the grasp point hangs ~6 cm below)."""
    command = env.default_command()
    command[8] = task.levels[1] + 0.1 - env.agent.unified_frame[2, 3]
    return command


def test_unimanual_scores_substeps_in_order(human_unimanual: tuple[ShoeRack, H2LEnv]) -> None:
    task, env = human_unimanual
    plan = task.sample_episode(3)
    idle = env.default_command()
    nothing = rollout(task, env, plan, idle, 10)
    assert not nothing.success and nothing.score == 0 and "push" in nothing.explanation
    too_deep = rollout(task, env, plan, idle, 10, in_line(task, plan, 0, dx=0.04))
    assert too_deep.done.tolist() == [True, False, False, False] and too_deep.score == 1
    assert "tap_high" in too_deep.explanation
    high_only = rollout(task, env, plan, idle, 10, in_line(task, plan, 0))
    assert high_only.done.tolist() == [True, True, False, False] and "transfer" in high_only.explanation
    solved = rollout(task, env, plan, lowered_hand(env, task), 40, {**in_line(task, plan, 0), **in_line(task, plan, 1)})
    assert solved.success and solved.score == 5 and solved.explanation == "all substeps done"
    assert solved.flags.shape == (40, 4) and np.all(np.diff(solved.flags.astype(int), axis=0) >= 0)
    wrong_low = rollout(
        task, env, plan, lowered_hand(env, task), 40, {**in_line(task, plan, 0), **in_line(task, plan, 1, yaw=0.5)}
    )
    assert wrong_low.done.tolist() == [True, True, True, False] and wrong_low.score == 3


def test_bimanual_taps_into_line_with_the_partner() -> None:
    task = make_task("shoe_rack", "locoman", "bimanual")
    assert isinstance(task, ShoeRack) and task.substeps == ("push", "tap")
    env = H2LEnv(EnvConfig.quick("locoman", "bimanual", objects=task.objects()), render_mode=None)
    plan = task.sample_episode(5)
    env.reset(seed=0)
    idle = env.default_command()
    assert rollout(task, env, plan, idle, 8).score == 0
    turned = rollout(task, env, plan, idle, 8, in_line(task, plan, 0, dx=0.005, yaw=0.4))
    assert turned.done.tolist() == [True, False] and turned.score == 1
    solved = rollout(task, env, plan, idle, 8, in_line(task, plan, 0, dx=0.005))
    assert solved.success and solved.score == 3
    env.close()


@pytest.mark.parametrize("mode", ["unimanual-right", "unimanual-left"])
def test_robot_scene_leaves_the_resting_gripper_clear_of_the_shoes(mode: str) -> None:
    """The three-legged robot's gripper rests in front of the rack, beside the low shoe that sticks out."""
    task = make_task("shoe_rack", "locoman", mode)
    env = H2LEnv(EnvConfig.quick("locoman", mode, objects=task.objects()), render_mode=None)
    for seed in range(8):
        plan = task.sample_episode(seed)
        env.reset(seed=seed, options={"object_poses": plan.object_poses})
        for _ in range(10):
            env.step(env.default_command(), images=False)
        for shoe in plan.targets["shoes"]:
            moved = np.linalg.norm(
                env.data.xpos[env.model.body(object_body_name(shoe.name)).id] - plan.object_poses[shoe.name][:3]
            )
            assert moved < 0.003, (seed, shoe.name, moved)
    env.close()


@pytest.mark.parametrize(("body", "mode"), [(b, m) for b, m in CASES if m != "unimanual-left"])
def test_a_shoe_off_its_level_loses_the_episode(scenes, body: str, mode: str) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("shoe_rack", body, mode)
    assert isinstance(task, ShoeRack)
    plan = task.sample_episode(3)
    env.reset(seed=3, options={"object_poses": plan.object_poses})
    assert task.lost(env, plan) is None, "at rest on their levels"
    for shoe in plan.targets["shoes"]:
        rest = plan.object_poses[shoe.name]
        teleport_object(env, shoe.name, rest[:3] - np.array([0.0, 0.0, FALLEN_M / 2]))
        assert task.lost(env, plan) is None, "less than FALLEN_M below where it rested"
        teleport_object(env, shoe.name, np.array([0.2, 1.0, 0.03]))
        reason = task.lost(env, plan)
        assert reason is not None and shoe.name in reason and "off its level" in reason
        teleport_object(env, shoe.name, rest[:3], tuple(rest[3:]))
