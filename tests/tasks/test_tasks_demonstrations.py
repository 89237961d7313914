"""Scripted toy-collection demonstrations: success detection, dataset generation, resumption, determinism."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from human2locoman.data.validate import check_episode
from human2locoman.tasks.collect import FAILED_DIR, LOG_FILE, MAX_TRIES_FACTOR, CollectConfig, Demonstrator, collect
from human2locoman.tasks.operators.rigs import RobotRig
from human2locoman.tasks.operators.toy_collection import toy_collection_operator
from human2locoman.tasks.registry import load_config
from human2locoman.tasks.toy_collection import ToyCollection

HUMAN_SEEDS, HUMAN_AT_LEAST = range(6), 5
"""The human toy-collection operator must succeed on at least 5 of seeds 0-5 in each mode tested. Measured without
images on AMD (EPYC): unimanual-right 30/30 (seeds 0-29), bimanual 20/20 (0-19); on Intel (benchmarks/RESULTS.md):
20/20 in every mode (0-19)."""
ROBOT_SEEDS, ROBOT_AT_LEAST = range(4), 3
"""LocoMan's on at least 3 of seeds 0-3. Measured on AMD: unimanual-right 20/20, bimanual 20/20 (seeds 0-19) and,
with the right hand always first, 20 of 21 (seeds 300000-300020); on Intel: 20/20 in every mode."""
MISS_M, MISS_AT_LEAST = 0.01, 3
"""LocoMan's toy grasp, centred between its jaws, takes a 1 cm lateral reach error either way on at least 3 of
seeds 0-3. Measured on AMD (seeds 5000-5011, unimanual-right): 11/12 at -1 cm and 12/12 at +1 cm; with the toy
against the fixed pad instead, 0/12 at -1 cm (docs/cpu-recipe.md)."""
WRONG_PLACE_SEEDS = (1, 2, 3)
"""Seeds released into the wrong place: none may succeed, and at least all but one grasp their toy first."""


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


@pytest.mark.parametrize("mode", ["unimanual-right", "bimanual"])
def test_scripted_operator_succeeds_on_a_sample_of_seeds(mode: str, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    demonstrator = Demonstrator(CollectConfig(body="human", mode=mode))
    try:
        outcomes = {seed: demonstrator.run(seed) for seed in HUMAN_SEEDS}
    finally:
        demonstrator.close()
    for seed in succeed_at_least({seed: o.result for seed, o in outcomes.items()}, HUMAN_AT_LEAST):
        outcome = outcomes[seed]
        flags = outcome.result.flags
        assert outcome.result.score == 3 and flags.shape == (outcome.steps, 2), seed
        assert not flags[0].any() and flags[-1].all() and np.argmax(flags[:, 0]) < np.argmax(flags[:, 1]), seed


@pytest.mark.parametrize("mode", ["unimanual-right", "bimanual"])
def test_robot_operator_succeeds_through_the_teleop_mapping_and_controller(mode: str, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    demonstrator = Demonstrator(CollectConfig(body="locoman", mode=mode))
    try:
        results = {seed: demonstrator.run(seed).result for seed in ROBOT_SEEDS}
    finally:
        demonstrator.close()
    succeed_at_least(results, ROBOT_AT_LEAST)


@pytest.mark.parametrize("miss_m", [-MISS_M, MISS_M])
def test_robot_grasp_takes_a_lateral_reach_error_either_way(miss_m: float, monkeypatch, succeed_at_least) -> None:  # type: ignore[no-untyped-def]
    aimed = RobotRig.grasp_target
    monkeypatch.setattr(RobotRig, "grasp_target", lambda *args: aimed(*args) + np.array([0.0, miss_m, 0.0]))
    demonstrator = Demonstrator(CollectConfig(body="locoman", mode="unimanual-right"))
    try:
        succeed_at_least({seed: demonstrator.run(seed).result for seed in ROBOT_SEEDS}, MISS_AT_LEAST)
    finally:
        demonstrator.close()


def test_doing_nothing_scores_zero(human: Demonstrator) -> None:
    result = _rollout(human, 0, lambda env, t: env.default_command())
    assert result.score == 0 and not result.success and "grasp" in result.explanation


def test_releasing_into_the_wrong_place_is_not_a_success(human: Demonstrator) -> None:
    config = json.loads(json.dumps(human.task.config))
    config["scenes"]["human"]["unimanual"]["basket"]["center"] = [0.62, -0.36]
    wrong = ToyCollection(config, "human", "unimanual-right", "human")
    env, task = human.env, human.task
    from human2locoman.teleop.mapping import HumanMapper

    grasped = []
    for seed in WRONG_PLACE_SEEDS:
        plan = task.sample_episode(seed)
        env.reset(seed=seed, options={"object_poses": plan.object_poses})
        operator = toy_collection_operator(wrong, plan, env)
        mapper = HumanMapper()
        mapper.reset(env.default_command(), operator.frame(0.0))
        monitor = task.monitor()
        for k in range(int(operator.duration_s * 30)):
            env.step(mapper(operator.frame(k / 30.0)))
            monitor.update(*task.conditions(env, plan))
        result = monitor.result()
        assert not result.success and result.score <= 1, (seed, result.explanation)
        if result.done.tolist() == [True, False]:
            assert "outside the basket" in result.explanation, (seed, result.explanation)
            grasped.append(seed)
    assert len(grasped) >= len(WRONG_PLACE_SEEDS) - 1, f"grasped and released only on seeds {grasped}"


def test_collect_writes_valid_loadable_episodes_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "tc"
    config = CollectConfig(body="human", mode="unimanual-right", episodes=2, out=out, seed=3, progress=False)
    first = collect(config)
    won = [e["seed"] for e in first if e["success"]]
    assert first[0]["seed"] == 3 and len(won) == 2 and first[-1]["success"], "from seed 3 on until two succeed"
    files = sorted(out.glob("episode_*.hdf5"))
    assert [f.name for f in files] == ["episode_0.hdf5", "episode_1.hdf5"]
    assert all(check_episode(f) == [] for f in files)
    with h5py.File(files[0]) as f:
        assert f.attrs["embodiment"] == "human" and int(f.attrs["seed"]) == won[0]
        assert int(f.attrs["success"]) == 1 and int(f.attrs["task_score"]) == 3
    more = collect(CollectConfig(body="human", mode="unimanual-right", episodes=3, out=out, seed=3, progress=False))
    assert more[0]["seed"] == first[-1]["seed"] + 1 and [e["success"] for e in more].count(True) == 1
    assert more[-1]["success"], "it stops at the third success"
    assert sorted(f.name for f in out.glob("episode_*.hdf5"))[-1] == "episode_2.hdf5"
    assert len((out / LOG_FILE).read_text().splitlines()) == len(first) + len(more)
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
    paths, flags = [], []
    for name in ("a", "b", None):  # the last records nothing and so renders no camera
        # failures kept: the episode is written whatever the seed's outcome (success is another test's business)
        config = CollectConfig(body="human", mode="bimanual", keep_failures=True)
        demonstrator = Demonstrator(config, name and tmp_path / name)
        outcome = demonstrator.run(5)
        demonstrator.close()
        paths.append(outcome.path)
        flags.append(outcome.result.flags)
    assert paths[2] is None and np.array_equal(flags[0], flags[1]) and np.array_equal(flags[0], flags[2])
    with h5py.File(paths[0]) as a, h5py.File(paths[1]) as b:
        for key in ("actions/eef", "actions/gripper", "observations/proprioceptions/other/right_hand_joints"):
            assert np.array_equal(a[key][()], b[key][()])


def _parser() -> argparse.ArgumentParser:
    from human2locoman.tasks.cli import register
    from human2locoman.teleop.cli import register as register_teleop

    parser = argparse.ArgumentParser()
    subparsers = parser.add_subparsers(dest="command")
    register_teleop(subparsers)
    register(subparsers)
    return parser


def test_collect_scripted_joins_the_collect_group_of_teleop() -> None:
    from human2locoman.tasks.cli import collect_scripted_command

    parser = _parser()
    args = parser.parse_args(["collect", "scripted", "--episodes", "4", "--out", "x", "--embodiment", "locoman"])
    assert args.func is collect_scripted_command and args.episodes == 4 and args.embodiment == "locoman"
    human = ["collect", "human", "--source", "scripted", "--task", "t", "--mode", "bimanual", "--out", "y"]
    assert parser.parse_args(human).collect_command == "human"


def test_cli_runs_workers_in_parallel_with_the_serial_result(tmp_path: Path) -> None:
    parser = _parser()
    runs = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        command = ["collect", "scripted", "--episodes", "2", "--out", str(out), "--seed", "7", "--no-progress"]
        args = parser.parse_args([*command, "--workers", str(workers), "--mode", "unimanual-left"])
        assert args.func(args) == 0
        runs[workers] = sorted(out.glob("episode_*.hdf5"))
    assert len(runs[1]) == len(runs[2]) == 2
    for serial, parallel in zip(runs[1], runs[2], strict=True):
        with h5py.File(serial) as a, h5py.File(parallel) as b:
            assert int(a.attrs["seed"]) == int(b.attrs["seed"])
            assert np.array_equal(a["actions/eef"][()], b["actions/eef"][()])


def test_cli_presets_follow_the_paper_data_table_and_bad_options_name_themselves(tmp_path: Path) -> None:
    from human2locoman.errors import ConfigError
    from human2locoman.tasks.collect import dataset_presets

    presets = dataset_presets()
    table = {"tc-uni": (300, 150), "tc-bi": (315, 70), "so-uni": (240, 90), "so-bi": (200, 92)}
    table |= {"scoop-uni": (340, 66), "pour-bi": (210, 64)}
    for name, (human_count, robot_count) in table.items():
        assert presets[f"{name}-human"]["episodes"] == human_count
        assert presets[f"{name}-robot"]["episodes"] == robot_count
        assert presets[f"{name}-robot"]["embodiment"] == "locoman"
    assert presets["tc-uni-robot-small"]["episodes"] == 20 and presets["tc-bi-robot-large"]["episodes"] == 60
    parser = _parser()
    for extra, message in ((["--preset", "nope"], "--preset"), ([], "--episodes"), (["--episodes", "0"], "episodes")):
        args = parser.parse_args(["collect", "scripted", "--out", str(tmp_path / "x"), *extra])
        with pytest.raises(ConfigError, match=message):
            args.func(args)


def test_failures_are_discarded_unless_kept(tmp_path: Path) -> None:
    config_path = tmp_path / "unreachable.yaml"
    config = json.loads(json.dumps(load_config("toy_collection")))
    config["grasp_lift"] = 1.0  # no demonstration lifts a toy a metre: every one fails
    config_path.write_text(yaml.safe_dump(config))
    out = tmp_path / "kept"
    base = {"episodes": 1, "out": out, "task_config": config_path, "progress": False}
    entries = collect(CollectConfig(**base, keep_failures=True))  # type: ignore[arg-type]
    assert len(entries) == MAX_TRIES_FACTOR and not any(e["success"] for e in entries)
    assert "grasp" in entries[0]["explanation"] and entries[0]["task_score"] == 0
    assert not list(out.glob("episode_*.hdf5"))
    kept = sorted((out / FAILED_DIR).glob("episode_*.hdf5"))
    assert len(kept) == MAX_TRIES_FACTOR and all(check_episode(f) == [] for f in kept)
    with h5py.File(kept[0]) as f:
        assert int(f.attrs["success"]) == 0
    assert collect(CollectConfig(**base)) == []  # every seed in range was tried already: nothing to rerun
