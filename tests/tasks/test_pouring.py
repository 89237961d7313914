"""Pouring: placements for many seeds, the ball-in-cup test and the success detector on teleported states."""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import Scenes, Teleport

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman.errors import ConfigError
from human2locoman.sim.scene import object_body_name
from human2locoman.tasks import pouring
from human2locoman.tasks.base import FALLEN_M, grasp_point
from human2locoman.tasks.pouring import Pouring
from human2locoman.tasks.registry import load_config, make_task


def inside(task: Pouring, plan, cup) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``(3,)`` where the ball rests on the bottom of ``cup`` standing at its episode pose."""
    pose = plan.object_poses[cup.name]
    return np.array([pose[0], pose[1], pose[2] + task.cavities[cup.name].floor_z + plan.targets["ball"].radius])


@pytest.mark.parametrize("body", ["human", "locoman"])
def test_every_seed_places_two_cups_apart_with_the_ball_in_the_source(body: str) -> None:
    task = make_task("pouring", body, "bimanual")
    assert isinstance(task, Pouring)
    for seed in range(200):
        plan = task.sample_episode(seed)
        right, left, source, receiver = (plan.targets[k] for k in ("right", "left", "source", "receiver"))
        assert {source.name, receiver.name} == {right.name, left.name} and right.name != left.name
        for cup, area in ((right, task.areas[0]), (left, task.areas[1])):
            pose = plan.object_poses[cup.name]
            margin = 0.0 if area.centres else cup.radius - 1e-9
            assert area.contains(pose[:2], margin=margin) and pose[2] == pytest.approx(area.z + cup.half_height)
        gap = np.linalg.norm(plan.object_poses[right.name][:2] - plan.object_poses[left.name][:2])
        assert gap >= right.radius + left.radius
        assert np.allclose(plan.object_poses[plan.targets["ball"].name][:3], inside(task, plan, source))
        assert all(task.cavities[cup.name].fits(plan.targets["ball"].radius) for cup in (source, receiver))
        again = task.sample_episode(seed)
        assert all(np.array_equal(again.object_poses[k], v) for k, v in plan.object_poses.items())


def test_object_sets_and_config_errors(set_names) -> None:  # type: ignore[no-untyped-def]
    robot, human, ood = set_names("pouring", "bimanual")
    assert robot < human and not ood & human
    with pytest.raises(ConfigError, match="bimanual"):
        make_task("pouring", "human", "unimanual-right")
    config = load_config("pouring")
    with pytest.raises(ConfigError, match="at least 2"):
        Pouring(
            {**config, "sets": {"robot": {"cups": ["red_cup"], "balls": ["orange_ball"]}}}, "human", "bimanual", "robot"
        )
    for cup, match in (
        ({"shape": "box", "size": [0.1, 0.1, 0.1]}, "must be a cylinder"),
        ({"size": [0.03, 0.04], "wall": 0.02}, r"cups\[0\]: hollow cylinder"),
        ({"size": [0.03, 0.04], "wall": "thin"}, r"cups\[0\]: wall and bottom"),
        ({"size": [0.03, 0.04], "parts": []}, r"cups\[0\]: a cup is a mapping"),
        ({"size": [0.03, 0.04], "handle": [0.02, 0.01]}, r"cups\[0\].handle: expected 3 half sizes"),
        ({"size": [0.03, 0.04], "handle": [0.02, 0.01, 0.05]}, r"cups\[0\]: a handle 0.1 m high"),
    ):
        with pytest.raises(ConfigError, match=match):
            Pouring({**config, "cups": [{"name": "red_cup", **cup}]}, "human", "bimanual", "robot")


@pytest.mark.parametrize("body", ["human", "locoman"])
def test_detector_scores_a_teleported_pour_and_not_a_spill(scenes, teleport, body: str) -> None:  # type: ignore[no-untyped-def]
    task, env = scenes("pouring", body, "bimanual")
    assert isinstance(task, Pouring)
    plan = task.sample_episode(11)
    ball, source, receiver = (plan.targets[k] for k in ("ball", "source", "receiver"))
    env.reset(seed=0, options={"object_poses": plan.object_poses})
    idle = env.default_command()
    monitor = task.monitor()
    for _ in range(15):
        env.step(idle)
        monitor.update(*task.conditions(env, plan))
    assert monitor.result().score == 0 and task.ball_in(env, source, ball) and not task.ball_in(env, receiver, ball)
    resting = env.data.xpos[env.model.body(object_body_name(ball.name)).id]
    offset = resting - inside(task, plan, source)
    cavity = task.cavities[source.name]
    assert abs(offset[2]) <= 0.003, "the ball rests on the source's bottom ..."
    assert np.hypot(*offset[:2]) <= cavity.radius - cavity.wall - ball.radius + 0.001, "... inside its wall"

    def held() -> None:
        for hand in ("right", "left"):
            teleport(env, plan.targets[hand].name, grasp_point(env, hand))

    held()
    teleport(env, ball.name, inside(task, plan, source) + np.array([0.0, 0.0, 0.3]))
    spilled = task.monitor()
    spilled.update(*task.conditions(env, plan))
    assert spilled.result().score == 1 and "pour" in spilled.result().explanation

    monitor = task.monitor()
    held()
    monitor.update(*task.conditions(env, plan))
    for cup in (source, receiver):
        teleport(env, cup.name, plan.object_poses[cup.name][:3])
    teleport(env, ball.name, inside(task, plan, receiver))
    clear = idle.copy()
    if body == "locoman":  # its resting grippers are right over the cups: they let go and rise clear of them
        clear[[8, 14]] += 0.07
    for _ in range(40):
        env.step(clear)
        monitor.update(*task.conditions(env, plan))
    result = monitor.result()
    assert result.success and result.score == 4 and result.flags.shape == (41, 3), result.explanation

    tipped = task.monitor()
    held()
    tipped.update(*task.conditions(env, plan))
    teleport(env, receiver.name, plan.object_poses[receiver.name][:3])
    teleport(env, ball.name, inside(task, plan, receiver))
    tipped.update(*task.conditions(env, plan))
    teleport(
        env,
        source.name,
        plan.object_poses[source.name][:3] + np.array([0.0, 0.0, source.radius - source.half_height + 0.01]),
        (1.57, 0.0, 0.0),
    )
    tipped.update(*task.conditions(env, plan))
    assert tipped.result().done.tolist() == [True, True, False] and tipped.result().score == 2


def test_the_cavity_is_the_inside_of_the_hollow_cup() -> None:
    task = make_task("pouring", "human", "bimanual", object_set="human")
    assert isinstance(task, Pouring)
    for cup in task.cups:
        cavity = task.cavities[cup.name]
        assert len(cup.parts) > 2 and cup.spec((0.0, 0.0, 0.0)).geoms == cup.parts
        inner = cup.radius - cavity.wall
        assert cavity.contains(np.array([0.0, 0.0, cavity.floor_z + 0.001]))
        assert cavity.contains(np.array([0.98 * inner, 0.0, 0.0]))
        assert not cavity.contains(np.array([0.5 * (inner + cup.radius), 0.0, 0.0])), "inside the wall is not in"
        assert not cavity.contains(np.array([0.0, 0.0, cup.half_height + 0.001])), "above the rim is not in"
        assert not cavity.contains(np.array([0.0, 0.0, cavity.floor_z - 0.001])), "in the bottom is not in"


def test_the_drawn_ball_fits_both_cups_and_a_set_needs_a_ball_for_every_pair() -> None:
    config = load_config("pouring")
    small = {"name": "narrow", "size": [0.012, 0.03]}  # inner radius 9 mm: only balls up to 4.5 mm fit
    balls = [{"name": "big", "size": [0.014]}, {"name": "tiny", "size": [0.004]}]
    sets = {"human": {"cups": ["red_cup", "blue_cup", "narrow"], "balls": ["big", "tiny"]}}
    task = Pouring(
        {**config, "cups": [*config["cups"], small], "balls": balls, "sets": sets}, "human", "bimanual", "human"
    )
    drawn: dict[bool, set[str]] = {True: set(), False: set()}
    for seed in range(60):
        plan = task.sample_episode(seed)
        with_narrow = "narrow" in {plan.targets["right"].name, plan.targets["left"].name}
        drawn[with_narrow].add(plan.targets["ball"].name)
    assert drawn[True] == {"tiny"} and drawn[False] == {"big", "tiny"}
    cavity = task.cavities["narrow"]
    assert cavity.fits(0.0045) and not cavity.fits(0.0046)
    only_big = {"human": {"cups": ["red_cup", "narrow"], "balls": ["big"]}}
    with pytest.raises(ConfigError, match="no ball fits both red_cup and narrow"):
        Pouring(
            {**config, "cups": [*config["cups"], small], "balls": balls, "sets": only_big}, "human", "bimanual", "human"
        )


def test_a_handle_is_a_box_on_the_cup_back_standing_on_its_base() -> None:
    task = make_task("pouring", "locoman", "bimanual")
    assert isinstance(task, Pouring)
    assert task.cups and all(cup.name in task.handles for cup in task.cups), "the robot's cups all have a handle"
    for cup in task.cups:
        handle, cavity = task.handles[cup.name], task.cavities[cup.name]
        assert cup.parts[-1] == handle and handle.shape == "box"
        assert handle.pos[2] - handle.size[2] == pytest.approx(-cup.half_height), "it stands on the cup's base"
        front = handle.pos[0] + handle.size[0]
        assert -cup.radius < front < -(cup.radius - cavity.wall), "it reaches into the back wall, not the cavity"


@pytest.mark.parametrize("body", ["human", "locoman"])
def test_a_cup_or_the_ball_off_the_table_loses_the_episode(
    scenes: Scenes, teleport: Teleport, monkeypatch: pytest.MonkeyPatch, body: str
) -> None:
    task, env = scenes("pouring", body, "bimanual")
    assert isinstance(task, Pouring)
    plan = task.sample_episode(5)
    env.reset(seed=5, options={"object_poses": plan.object_poses})
    assert task.lost(env, plan) is None, "at rest on the table, the ball in the source cup"
    ball, cup = plan.targets["ball"], plan.targets["right"]
    beside_the_table = np.array([0.5, 1.0, 0.05])
    teleport(env, ball.name, beside_the_table)
    reason = task.lost(env, plan)
    assert reason is not None and ball.name in reason and "out of both cups" in reason
    teleport(env, ball.name, np.asarray(plan.object_poses[ball.name][:3]))
    rest = np.asarray(plan.object_poses[cup.name][:3])
    teleport(env, cup.name, rest - np.array([0.0, 0.0, FALLEN_M / 2]))
    assert task.lost(env, plan) is None, "less than FALLEN_M below where it rested"
    teleport(env, cup.name, beside_the_table)
    reason = task.lost(env, plan)
    assert reason is not None and cup.name in reason and "off the table" in reason
    monkeypatch.setattr(pouring, "grasp_point", lambda env, hand: beside_the_table)
    assert task.lost(env, plan) is None, "low, but in its hand"
    teleport(env, ball.name, beside_the_table)
    assert task.ball_in(env, cup, ball) and task.lost(env, plan) is None, "low, but in a cup in its hand"
