"""Scripted toy-collection demonstrations: success detection, dataset generation, resumption, determinism."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from human2locoman.data.validate import check_episode
from human2locoman.tasks.collect import LOG_FILE, CollectConfig, Demonstrator, collect
from human2locoman.tasks.operators.toy_collection import toy_collection_operator
from human2locoman.tasks.toy_collection import ToyCollection


@pytest.fixture(scope="module")
def human() -> Demonstrator:
    demonstrator = Demonstrator(CollectConfig(body="human", mode="unimanual-right"))
    yield demonstrator
    demonstrator.close()


def _rollout(demonstrator: Demonstrator, seed: int, policy) -> object:
    """Score a policy ``policy(t) -> (20,) command`` on episode ``seed``."""
    env, task = demonstrator.env, demonstrator.task
    plan = task.sample_episode(seed)
    env.reset(seed=seed, options={"object_poses": plan.object_poses})
    monitor = task.monitor()
    for k in range(150):
        env.step(policy(env, k / 30.0))
        monitor.update(*task.conditions(env, plan))
    return monitor.result()


def test_scripted_operator_succeeds_on_a_sample_of_seeds(human: Demonstrator) -> None:
    outcomes = [human.run(seed) for seed in range(3)]
    assert all(o.result.success for o in outcomes), [o.result.explanation for o in outcomes]
    assert all(o.result.score == 3 for o in outcomes)
    flags = outcomes[0].result.flags
    assert flags.shape == (outcomes[0].steps, 2) and not flags[0].any() and flags[-1].all()
    assert np.argmax(flags[:, 0]) < np.argmax(flags[:, 1])  # grasp before release


@pytest.mark.parametrize(("mode", "seeds"), [("unimanual-right", (0, 1)), ("bimanual", (2,))])
def test_robot_operator_succeeds_through_the_teleop_mapping_and_controller(mode: str, seeds: tuple[int, ...]) -> None:
    demonstrator = Demonstrator(CollectConfig(body="locoman", mode=mode))
    try:
        outcomes = [demonstrator.run(seed) for seed in seeds]
    finally:
        demonstrator.close()
    assert all(o.result.success for o in outcomes), [o.result.explanation for o in outcomes]


def test_doing_nothing_scores_zero(human: Demonstrator) -> None:
    result = _rollout(human, 0, lambda env, t: env.default_command())
    assert result.score == 0 and not result.success and "grasp" in result.explanation


def test_releasing_into_the_wrong_place_is_not_a_success(human: Demonstrator) -> None:
    config = json.loads(json.dumps(human.task.config))
    config["scenes"]["human"]["unimanual"]["basket"]["center"] = [0.62, -0.36]
    wrong = ToyCollection(config, "human", "unimanual-right", "human")
    env, task = human.env, human.task
    plan = task.sample_episode(1)
    env.reset(seed=1, options={"object_poses": plan.object_poses})
    operator = toy_collection_operator(wrong, plan, env)
    from human2locoman.teleop.mapping import HumanMapper

    mapper = HumanMapper()
    mapper.reset(env.default_command(), operator.frame(0.0))
    monitor = task.monitor()
    for k in range(int(operator.duration_s * 30)):
        env.step(mapper(operator.frame(k / 30.0)))
        monitor.update(*task.conditions(env, plan))
    result = monitor.result()
    assert result.done.tolist() == [True, False] and result.score == 1
    assert "outside the basket" in result.explanation


def test_collect_writes_valid_loadable_episodes_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "tc"
    config = CollectConfig(body="human", mode="unimanual-right", episodes=2, out=out, seed=3, progress=False)
    first = collect(config)
    files = sorted(out.glob("episode_*.hdf5"))
    assert [f.name for f in files] == ["episode_0.hdf5", "episode_1.hdf5"]
    assert all(check_episode(f) == [] for f in files)
    with h5py.File(files[0]) as f:
        assert f.attrs["embodiment"] == "human" and int(f.attrs["seed"]) == first[0]["seed"] == 3
        assert int(f.attrs["success"]) == 1 and int(f.attrs["task_score"]) == 3
    more = collect(CollectConfig(body="human", mode="unimanual-right", episodes=3, out=out, seed=3, progress=False))
    assert [e["seed"] for e in more] == [first[-1]["seed"] + 1]
    assert sorted(f.name for f in out.glob("episode_*.hdf5"))[-1] == "episode_2.hdf5"
    assert len((out / LOG_FILE).read_text().splitlines()) == 3
    assert collect(CollectConfig(body="human", mode="unimanual-right", episodes=3, out=out, progress=False)) == []

    from human2locoman.data.dataset import DataConfig
    from human2locoman.data.loader import build_loaders
    from human2locoman.training.config import from_dict

    data = from_dict(DataConfig, {"chunk_size": 4, "image_sizes": {"main": [16, 32]}, "val_fraction": 0.0})
    loaders = build_loaders([out], data, 2, 0, 0, progress=False)
    batch = next(iter(loaders.train))
    assert list(batch) == ["human_unimanual_right"]
    assert batch["human_unimanual_right"]["action.eef"].shape == (2, 4, 18)


def test_same_seed_gives_the_same_episode(tmp_path: Path) -> None:
    paths = []
    for name in ("a", "b"):
        demonstrator = Demonstrator(CollectConfig(body="human", mode="bimanual"), tmp_path / name)
        outcome = demonstrator.run(5)
        demonstrator.close()
        assert outcome.result.success, outcome.result.explanation
        paths.append(outcome.path)
    with h5py.File(paths[0]) as a, h5py.File(paths[1]) as b:
        for key in ("actions/eef", "actions/gripper", "observations/proprioceptions/other/right_hand_joints"):
            assert np.array_equal(a[key][()], b[key][()])


def test_collect_scripted_joins_the_collect_group_of_teleop() -> None:
    from human2locoman.tasks.cli import collect_scripted_command, register
    from human2locoman.teleop.cli import register as register_teleop

    parser = argparse.ArgumentParser()
    subparsers = parser.add_subparsers(dest="command")
    register_teleop(subparsers)
    register(subparsers)
    args = parser.parse_args(["collect", "scripted", "--episodes", "4", "--out", "x", "--embodiment", "locoman"])
    assert args.func is collect_scripted_command and args.episodes == 4 and args.embodiment == "locoman"
    assert (
        parser.parse_args(
            ["collect", "human", "--source", "scripted", "--task", "t", "--mode", "bimanual", "--out", "y"]
        ).collect_command
        == "human"
    )
