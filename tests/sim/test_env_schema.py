"""The env's observations against the official schema (Table I), determinism, eef_to_body, commands."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from human2locoman import geometry
from human2locoman.data.schema import OTHER_BY_BODY, OTHER_DIMS, PROPRIO_DIMS
from human2locoman.embodiments import default_registry
from human2locoman.errors import ConfigError, UserError
from human2locoman.sim.cameras import RenderConfig
from human2locoman.sim.env import CommandError, EnvConfig, H2LEnv

TINY = RenderConfig(main=(24, 64), wrist=(24, 32), third_person=(24, 32))


def robot_available() -> bool:
    try:
        from human2locoman.sim.robot import LocoManRobot  # noqa: F401
    except ImportError:
        return False
    return True


def embodiment_names(body: str | None = None) -> list[str]:
    registry = default_registry()
    return [n for n in registry.names() if body is None or registry[n].body == body]


def make_env(name: str, **overrides: object) -> H2LEnv:
    spec = default_registry()[name]
    if spec.body == "locoman" and not robot_available():
        pytest.skip("the LocoMan robot (sim/robot.py) is not available")
    return H2LEnv(EnvConfig(embodiment=spec.body, mode=spec.mode, render=TINY, **overrides))  # type: ignore[arg-type]


def wiggle(env: H2LEnv, step: int) -> np.ndarray:
    """The default command with a small, step-dependent motion of every pose."""
    command = env.default_command()
    command[:18] += 0.01 * np.sin(0.3 * step + np.arange(18))
    return command


@pytest.mark.parametrize("name", embodiment_names())
def test_observations_match_the_schema(name: str) -> None:
    env = make_env(name)
    spec = env.embodiment
    obs, info = env.reset(seed=0)
    for k in range(2):
        obs, reward, terminated, truncated, info = env.step(wiggle(env, k))
    assert info["embodiment"] == name
    assert set(obs) == {"images", "proprio", "other"}
    assert set(obs["images"]) == set(spec.images)
    assert obs["images"]["main"].shape == (*TINY.main, 3)
    if spec.has_image("wrist"):
        assert obs["images"]["wrist"].shape == (*TINY.wrist, 3)
    for image in obs["images"].values():
        assert image.dtype == np.uint8
    assert {k: v.shape for k, v in obs["proprio"].items()} == {k: (d,) for k, d in PROPRIO_DIMS.items()}
    assert set(obs["other"]) == set(OTHER_BY_BODY[spec.body])
    for key, value in obs["other"].items():
        assert value.shape == (OTHER_DIMS[key],)
    for group in ("proprio", "other"):
        for value in obs[group].values():
            assert value.dtype == np.float64
            assert np.all(np.isfinite(value))
    assert env.observation_space.contains(obs)
    assert (reward, terminated, truncated) == (0.0, False, False)
    env.close()


@pytest.mark.parametrize("name", ["human_bimanual", "locoman_unimanual_right"])
def test_the_same_seed_gives_the_same_rollout(name: str) -> None:
    def rollout(seed: int) -> list[dict]:
        env = make_env(name)
        obs, _ = env.reset(seed=seed)
        frames = [obs]
        for k in range(4):
            frames.append(env.step(wiggle(env, k))[0])
        env.close()
        return frames

    first, second, other = rollout(3), rollout(3), rollout(4)
    for a, b in zip(first, second, strict=True):
        for group in ("images", "proprio", "other"):
            for key in a[group]:
                assert np.array_equal(a[group][key], b[group][key]), f"{group}/{key} differs for the same seed"
    assert not np.array_equal(first[0]["proprio"]["body"], other[0]["proprio"]["body"]), "reset is not randomised"


def test_a_step_without_images_renders_nothing_and_changes_no_physics() -> None:
    def rollout(images: bool) -> tuple[list[dict], dict]:
        env = make_env("locoman_unimanual_right")
        env.reset(seed=5)
        observations = [env.step(wiggle(env, k), images=images)[0] for k in range(3)]
        last = env.step(wiggle(env, 3))[0]
        env.close()
        return observations, last

    blind, blind_last = rollout(images=False)
    seeing, seeing_last = rollout(images=True)
    assert all(obs["images"] == {} for obs in blind) and all(set(obs["images"]) == {"main", "wrist"} for obs in seeing)
    for a, b in zip(blind, seeing, strict=True):
        for key in a["proprio"]:
            assert np.array_equal(a["proprio"][key], b["proprio"][key]), f"proprio/{key} depends on rendering"
    for view in ("main", "wrist"):
        assert np.array_equal(blind_last["images"][view], seeing_last["images"][view])


@pytest.mark.parametrize("name", ["human_unimanual_left", "locoman_bimanual"])
def test_eef_to_body_is_consistent_with_body_and_eef(name: str) -> None:
    env = make_env(name)
    env.reset(seed=1)
    for k in range(3):
        obs = env.step(wiggle(env, k))[0]
    body, eef, relative = (obs["proprio"][k] for k in ("body", "eef", "eef_to_body"))
    body_pose = geometry.xyzrpy_to_pose(body)
    for arm in range(2):
        arm_eef = geometry.xyzrpy_to_pose(eef[6 * arm : 6 * arm + 6])
        arm_rel = relative[6 * arm : 6 * arm + 6]
        np.testing.assert_allclose(arm_rel[:3], arm_eef[:3, 3] - body_pose[:3, 3], atol=1e-9)
        expected = body_pose[:3, :3].T @ arm_eef[:3, :3]
        assert geometry.rotation_angle(geometry.rpy_to_matrix(arm_rel[3:]), expected) < 1e-6
    env.close()


def test_the_human_follows_the_command_in_the_unified_frame() -> None:
    env = make_env("human_bimanual")
    obs, _ = env.reset(seed=2)
    np.testing.assert_allclose(obs["proprio"]["body"][:3], 0.0, atol=1e-9)
    assert abs(obs["proprio"]["body"][5]) < 1e-9, "the unified frame takes the reset heading out"
    command = env.default_command()
    command[0:6] += [0.02, -0.01, 0.03, 0.0, 0.1, 0.2]
    command[6:9] += [0.05, 0.0, 0.05]
    command[15:18] = [0.1, 0.0, 0.3]
    for _ in range(15):
        obs = env.step(command)[0]
    np.testing.assert_allclose(obs["proprio"]["body"], command[0:6], atol=1e-6)
    np.testing.assert_allclose(obs["proprio"]["eef"][:3], command[6:9], atol=3e-3)
    left_rotation = geometry.xyzrpy_to_pose(obs["proprio"]["eef"][6:])[:3, :3]
    assert geometry.rotation_angle(left_rotation, geometry.rpy_to_matrix(command[15:18])) < 0.02
    env.close()


def test_passes_the_gymnasium_env_checker() -> None:
    env = make_env("human_unimanual_left")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # advice on unbounded proprio boxes and unnormalised actions
        check_env(env)
    env.close()


def test_physics_substeps_spread_the_rate_exactly() -> None:
    env = make_env("human_bimanual", fps=30.0, physics_hz=400.0)
    env.reset(seed=0)
    steps = [env.step(env.default_command())[-1]["physics_steps"] for _ in range(6)]
    assert sum(steps[:3]) == 40 and sum(steps) == 80
    assert set(steps) == {13, 14}
    assert env.data.time == pytest.approx(6 / 30.0, abs=1e-9)
    env.close()


def test_bad_commands_and_configs_are_user_errors() -> None:
    env = make_env("human_unimanual_right", max_episode_steps=2)
    env.reset(seed=0)
    with pytest.raises(CommandError):
        env.step(np.zeros(19))
    bad = env.default_command()
    bad[3] = np.nan
    with pytest.raises(UserError):
        env.step(bad)
    with pytest.raises(ConfigError):
        env.reset(seed=0, options={"teleport": True})
    with pytest.raises(ConfigError):
        env.object_pose("no_such_object")
    assert env.step(env.default_command())[3] is False
    assert env.step(env.default_command())[3] is True, "max_episode_steps truncates"
    env.close()
    with pytest.raises(ConfigError):
        EnvConfig(mode="trimanual")  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        EnvConfig(fps=0.0)
    with pytest.raises(ConfigError):
        RenderConfig(main=(24, 63))
