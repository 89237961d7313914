"""Task framework: placements for every seed, the substep monitor and the paper's task score, configs."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from human2locoman.errors import ConfigError
from human2locoman.tasks.base import Area, SubstepMonitor, body_position, chosen, sample_positions
from human2locoman.tasks.registry import load_config, make_task
from human2locoman.tasks.toy_collection import ToyCollection

CASES = list(itertools.product(("human", "locoman"), ("unimanual-right", "unimanual-left", "bimanual")))


@pytest.mark.parametrize(("body", "mode"), CASES)
def test_every_seed_places_toys_inside_their_areas_without_overlap(body: str, mode: str) -> None:
    task = make_task("toy_collection", body, mode)
    assert isinstance(task, ToyCollection)
    fixtures = {spec.name for spec in task.objects() if spec.fixed}
    for seed in range(200):
        plan = task.sample_episode(seed)
        assert set(plan.targets) == set(task.hands)
        placed = [
            (plan.object_poses[toy.name], toy, area)
            for toy, area in zip(plan.targets.values(), task.layout.areas, strict=True)
        ]
        for pose, toy, area in placed:
            assert area.contains(pose[:2], margin=0.0 if area.centres else toy.radius - 1e-9)
            assert task.layout.yaw[0] <= pose[5] <= task.layout.yaw[1]
            assert pose[2] == pytest.approx(area.z + toy.half_height)
            assert not task.layout.basket.contains(pose[:3])
        for (a, ta, _), (b, tb, _) in itertools.combinations(placed, 2):
            assert np.linalg.norm(a[:2] - b[:2]) >= ta.radius + tb.radius
        assert not fixtures & set(plan.object_poses)
        again = task.sample_episode(seed)
        assert all(np.array_equal(again.object_poses[k], v) for k, v in plan.object_poses.items())


def test_unimanual_left_mirrors_the_right_layout() -> None:
    right = make_task("toy_collection", "human", "unimanual-right").layout
    left = make_task("toy_collection", "human", "unimanual-left").layout
    assert left.areas[0].center == (right.areas[0].center[0], -right.areas[0].center[1])
    assert left.basket.center == (right.basket.center[0], -right.basket.center[1])


def test_object_sets_follow_the_paper_protocol() -> None:
    robot = make_task("toy_collection", "locoman", "unimanual-right")
    human = make_task("toy_collection", "human", "unimanual-right")
    ood = make_task("toy_collection", "human", "unimanual-right", object_set="ood")
    names = [{t.name for t in task.toys} for task in (robot, human, ood)]  # type: ignore[attr-defined]
    assert len(names[0]) == 10 and names[0] < names[1] and len(names[1]) == 20
    assert not names[2] & names[1]
    shapes = lambda task: {(t.shape, t.size, t.rgba) for t in task.toys}  # noqa: E731
    assert not shapes(ood) & shapes(human)


def test_sampler_refuses_an_area_too_small_and_avoids_keepouts() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ConfigError, match="does not fit"):
        sample_positions(rng, [0.05], [Area((0.0, 0.0), (0.01, 0.01))])
    keep = (np.zeros(2), 0.05)
    xy = sample_positions(rng, [0.01] * 20, [Area((0.0, 0.0), (0.2, 0.2))] * 20, [keep])
    distances = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(20)
    assert distances.min() >= 0.02 + 0.01 - 1e-12
    assert np.linalg.norm(xy, axis=1).min() >= 0.06


def test_substeps_latch_in_order_and_score_as_the_paper() -> None:
    monitor = SubstepMonitor(("grasp", "release"))
    monitor.update({"grasp": False, "release": True}, {"grasp": "not lifted"})  # release before grasp: no point
    result = monitor.result()
    assert result.score == 0 and not result.success and "grasp" in result.explanation
    monitor.update({"grasp": True, "release": False}, {"release": "outside"})
    assert monitor.result().score == 1 and "release" in monitor.result().explanation
    monitor.update({"grasp": False, "release": True}, {})
    result = monitor.result()
    assert result.success and result.score == 3 == result.max_score
    assert result.flags.tolist() == [[False, False], [True, False], [True, True]]


def test_a_substep_with_parts_needs_each_part_once() -> None:
    monitor = SubstepMonitor(("grasp", "release"))
    monitor.update({"grasp": {"a": True, "b": False}, "release": {"a": True, "b": False}}, {})
    assert monitor.result().score == 0  # toy b not grasped yet; a's release does not count before the grasp
    monitor.update({"grasp": {"a": False, "b": True}, "release": {"a": False, "b": True}}, {})
    assert monitor.result().done.tolist() == [True, False]  # grasp complete; only b is released now
    monitor.update({"grasp": {"a": False, "b": False}, "release": {"a": True, "b": False}}, {})
    result = monitor.result()
    assert result.success and result.flags.sum(axis=0).tolist() == [2, 1]


def test_bad_task_configs_name_what_is_wrong(tmp_path) -> None:
    with pytest.raises(ConfigError, match="unknown task"):
        make_task("juggling", "human", "bimanual")
    with pytest.raises(ConfigError, match="object set"):
        make_task("toy_collection", "human", "bimanual", object_set="kitchen")
    bad = tmp_path / "tc.yaml"
    bad.write_text("toys: [{name: a, shape: box, size: [0.1]}]\nsets: {human: [a]}\n")
    with pytest.raises(ConfigError, match="box needs 3"):
        make_task("toy_collection", "human", "bimanual", config_path=bad)
    bad.write_text(": : :")
    with pytest.raises(ConfigError, match="YAML"):
        load_config("toy_collection", bad)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config("toy_collection", tmp_path / "missing.yaml")


@pytest.mark.parametrize(("body", "mode"), CASES)
def test_placed_toys_rest_where_they_were_put_while_the_embodiment_holds_still(body: str, mode: str) -> None:
    from human2locoman.sim.cameras import RenderConfig
    from human2locoman.sim.env import EnvConfig, H2LEnv

    task = make_task("toy_collection", body, mode)
    tiny = RenderConfig(main=(8, 16), wrist=(8, 8), third_person=(8, 8))
    env = H2LEnv(EnvConfig.quick(body, mode, objects=task.objects(), render=tiny), render_mode=None)  # type: ignore[arg-type]
    try:
        for seed in (0, 1):
            plan = task.sample_episode(seed)
            env.reset(seed=seed, options={"object_poses": plan.object_poses})
            for _ in range(10):
                env.step(env.default_command())
            for toy in plan.targets.values():
                placed = plan.object_poses[toy.name]
                assert np.linalg.norm(body_position(env, toy.name) - placed[:3]) < 0.01, (seed, toy.name)
    finally:
        env.close()


def test_chosen_picks_named_items_in_order_and_names_the_faults() -> None:
    items = {"a": 1, "b": 2, "c": 3}
    assert chosen(items, ["c", "a"], "sets.robot") == (3, 1)
    with pytest.raises(ConfigError, match=r"sets\.robot names unknown objects \['z'\]"):
        chosen(items, ["a", "z"], "sets.robot")
    with pytest.raises(ConfigError, match=r"sets\.robot needs at least 2"):
        chosen(items, ["a"], "sets.robot", least=2)
    with pytest.raises(ConfigError, match="needs at least 1"):
        chosen(items, None, "sets.robot")
