"""The scripted pouring demonstrator: wrist roll keyframes, the rig keeps the fingertips on the rim while the wrist
turns, and whole demonstrations through the teleoperation path pour the ball and put both cups down."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from human2locoman import geometry
from human2locoman.data.validate import check_episode
from human2locoman.tasks.collect import CollectConfig, Demonstrator, collect
from human2locoman.tasks.operators import make_operator
from human2locoman.tasks.operators.pouring import HumanPourRig, TiltPath

POUR_SEEDS = range(10)
POUR_AT_LEAST = 8
"""The human demonstrations must pour on at least 8 of seeds 0-9. Measured with the loop of ``h2l collect`` without
images on AMD (EPYC): 387/400 (seeds 0-399; 12 of the 13 misses from a low mug); on Intel, before tall cups rolled
slower: 39/40 (0-39, benchmarks/RESULTS.md)."""
MUG_SEEDS, MUG_AT_LEAST = 4, 3
"""Of the first 4 seeds that draw two mugs (the robot's cups) at least 3 must pour. Measured on AMD: 37/39 of the
seeds in 0-399 that draw two mugs."""


@pytest.fixture(scope="module")
def human() -> Demonstrator:
    demonstrator = Demonstrator(CollectConfig(task="pouring", body="human", mode="bimanual", progress=False))
    yield demonstrator
    demonstrator.close()


def test_tilt_path_eases_between_keyframes_about_its_axis() -> None:
    axis = np.array([1.0, 0.0, 0.0])
    tilt = TiltPath(axis).add(1.0, 0.0).add(2.0, 1.5).add(1.0, 1.5).add(1.0, 0.0)
    assert tilt.at(0.5) == 0.0 and tilt.at(3.5) == pytest.approx(1.5) and tilt.at(10.0) == pytest.approx(0.0)
    assert tilt.at(2.0) == pytest.approx(0.75), "halfway in time is halfway in angle"
    assert 0.0 < tilt.at(1.2) < 0.2 * 1.5, "it starts slowly"
    rotation = tilt.rotation(3.5)
    np.testing.assert_allclose(rotation @ axis, axis, atol=1e-12)
    assert geometry.rotation_angle(rotation, np.eye(3)) == pytest.approx(1.5)


def test_the_tilted_wrist_keeps_the_pinch_point_on_the_grasp_point(human: Demonstrator) -> None:
    env = human.env
    env.reset(seed=0)
    width = 0.066
    rig = HumanPourRig(env, {"right": (0.0, width), "left": (0.0, width)})
    rig.tilts = {"right": TiltPath(np.array([-1.0, 0.0, 0.0])).add(0.0, 0.0).add(1.0, 1.9)}
    grasp = np.array([0.5, -0.15, -0.7])
    offset = env.agent.pinch_point("right", width)
    for t in (1.0, 1.5, 2.5):
        upright = HumanPourRig(env, {"right": (0.0, width), "left": (0.0, width)}).wrist("right", grasp, t)
        tilted = rig.wrist("right", grasp, t)
        for pose in (upright, tilted):
            np.testing.assert_allclose(pose[:3, :3] @ offset + pose[:3, 3], grasp, atol=1e-9)
        assert geometry.rotation_angle(upright[:3, :3], tilted[:3, :3]) == pytest.approx(rig.tilts["right"].at(t))


def test_human_demonstrations_pour_the_ball_and_put_both_cups_down(human: Demonstrator, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    outcomes = {seed: human.run(seed) for seed in POUR_SEEDS}
    poured = succeed_at_least({seed: o.result for seed, o in outcomes.items()}, POUR_AT_LEAST)
    for seed in poured:
        flags = outcomes[seed].result.flags
        firsts = [int(np.argmax(flags[:, i])) for i in range(3)]
        assert firsts[0] < firsts[1] < firsts[2], f"seed {seed}: pick up, then pour, then put down"
    plans = [human.task.sample_episode(seed) for seed in poured]
    sources = {next(h for h in ("right", "left") if p.targets[h].name == p.targets["source"].name) for p in plans}
    assert sources == {"right", "left"}, "both hands pour"
    receivers = {p.targets["receiver"].name in human.task.handles for p in plans}
    assert receivers == {True, False}, "into a cup and into a low mug"


def test_the_same_seed_gives_the_same_frames_and_seeds_differ(human: Demonstrator) -> None:
    env, task = human.env, human.task

    def frames(seed: int) -> np.ndarray:
        plan = task.sample_episode(seed)
        env.reset(seed=seed, options={"object_poses": plan.object_poses})
        operator = make_operator(task, plan, env)
        return np.array(
            [operator.frame(t).wrist(hand) for t in np.linspace(0.0, 9.0, 19) for hand in ("right", "left")]
        )

    first, again, other = frames(4), frames(4), frames(5)
    np.testing.assert_array_equal(first, again)
    assert np.abs(first - other).max() > 0.01


def test_collect_writes_pouring_episodes_that_pass_the_checker(tmp_path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "pour"
    entries = collect(
        CollectConfig(task="pouring", body="human", mode="bimanual", episodes=1, seed=2, out=out, progress=False)
    )
    assert entries[-1]["success"] and entries[-1]["task_score"] == 4
    files = sorted(out.glob("episode_*.hdf5"))
    assert len(files) == 1 and check_episode(files[0]) == []


def test_human_pours_with_the_robot_mugs_and_the_small_ball(human: Demonstrator, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    task = human.task
    mug_seeds = [
        seed
        for seed in range(100)
        if {task.sample_episode(seed).targets[hand].name for hand in ("right", "left")} <= set(task.handles)
    ][:MUG_SEEDS]
    assert all(task.sample_episode(seed).targets["ball"].name == "small_ball" for seed in mug_seeds), (
        "the big balls do not fit a mug"
    )
    succeed_at_least({seed: human.run(seed).result for seed in mug_seeds}, MUG_AT_LEAST)
