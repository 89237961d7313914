"""PolicyRunner with fake policies: chunk order, re-planning, holding, masks, ensembling, background inference."""

from __future__ import annotations

import threading
from collections.abc import Mapping

import numpy as np
import pytest

from human2locoman.deploy.ensembling import Chunk, ChunkQueue, blend_commands, ensemble_weights
from human2locoman.deploy.runner import PolicyRunner, RunnerConfig, assemble_commands
from human2locoman.embodiments import default_registry
from human2locoman.errors import ConfigError, DataError
from human2locoman.teleop.robots import STANDING_RESET, KinematicRobot

UNI = "locoman_unimanual_right"
BI = "locoman_bimanual"


def chunk_value(call: int, index: int) -> float:
    """The value every dim of a fake chunk holds: identifies the chunk and the position in it."""
    return 0.1 * call + 0.01 * index


class FakePolicy:
    """``predict_chunk`` returns ``h`` steps whose every dim is ``chunk_value(call, i)``; records calls."""

    def __init__(self, horizon: int) -> None:
        self.horizon = horizon
        self.calls = 0
        self.observations: list[Mapping] = []

    def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
        self.observations.append(observation)
        values = np.array([chunk_value(self.calls, i) for i in range(self.horizon)])[:, None]
        self.calls += 1
        return {"body": np.repeat(values, 6, 1), "eef": np.repeat(values, 12, 1), "gripper": np.repeat(values, 2, 1)}


class BlockingPolicy(FakePolicy):
    """A fake policy that does not return until the test releases it."""

    def __init__(self, horizon: int) -> None:
        super().__init__(horizon)
        self.started = threading.Event()
        self.release = threading.Event()

    def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
        self.started.set()
        assert self.release.wait(10.0), "never released"
        return super().predict_chunk(observation)


def make_runner(policy: FakePolicy, name: str = UNI, **config: object) -> PolicyRunner:
    embodiment = default_registry()[name]
    runner = PolicyRunner(policy, KinematicRobot(embodiment), embodiment, RunnerConfig(**config))  # type: ignore[arg-type]
    runner.reset(0)
    return runner


def test_chunks_execute_in_order_and_replan_every_k() -> None:
    policy = FakePolicy(horizon=5)
    runner = make_runner(policy, replan_every=3, background=False)
    grippers = [runner.tick()[18] for _ in range(9)]
    expected = [chunk_value(t // 3, t % 3) for t in range(9)]
    np.testing.assert_allclose(grippers, expected)
    assert policy.calls == 3 and runner.stats.requests == 3 and runner.stats.held_ticks == 0
    # each request saw the observation of its step: the kinematic robot reports the command it was sent
    np.testing.assert_allclose(policy.observations[1]["proprio"]["gripper"][0], chunk_value(0, 2))


def test_images_are_asked_for_only_before_a_replanning_tick() -> None:
    embodiment = default_registry()[UNI]

    class Recording(KinematicRobot):
        def __init__(self) -> None:
            super().__init__(embodiment)
            self.asked: list[bool] = []

        def step(self, command: np.ndarray, *, images: bool = True) -> dict:
            self.asked.append(images)
            return super().step(command, images=images)

    robot = Recording()
    runner = PolicyRunner(FakePolicy(horizon=4), robot, embodiment, RunnerConfig(replan_every=3, background=False))
    runner.reset(0)
    for _ in range(9):
        runner.tick()
    # tick t's observation feeds the request of tick t + 1, made when (t + 1) % 3 == 0
    assert robot.asked == [(t + 1) % 3 == 0 for t in range(9)]


def test_a_chunk_that_runs_out_holds_the_last_target() -> None:
    policy = FakePolicy(horizon=3)
    runner = make_runner(policy, replan_every=5, background=False)
    targets = [runner.tick() for _ in range(7)]
    np.testing.assert_array_equal(targets[3], targets[2])
    np.testing.assert_array_equal(targets[4], targets[2])
    assert targets[5][18] == pytest.approx(chunk_value(1, 0))
    assert runner.stats.held_ticks == 2


@pytest.mark.parametrize("name", [UNI, BI])
def test_command_assembly_respects_the_action_masks(name: str) -> None:
    embodiment = default_registry()[name]
    held = np.arange(20, dtype=np.float64)
    chunk = {"body": np.full((4, 6), -1.0), "eef": np.full((4, 12), -1.0), "gripper": np.full((4, 2), -1.0)}
    commands = assemble_commands(chunk, embodiment, held)
    assert commands.shape == (4, 20)
    used = np.concatenate([embodiment.action_masks[m] for m in ("body", "eef", "gripper")])
    assert (commands[:, used] == -1.0).all()
    np.testing.assert_array_equal(commands[:, ~used], np.tile(held[~used], (4, 1)))
    if name == UNI:  # body rpy, right arm and right gripper only
        assert np.flatnonzero(used).tolist() == [3, 4, 5, *range(6, 12), 18]
    else:  # no body action, both arms and grippers
        assert np.flatnonzero(used).tolist() == [*range(6, 20)]


def test_unused_dims_keep_the_reset_command_in_a_run() -> None:
    runner = make_runner(FakePolicy(horizon=4), name=UNI, replan_every=4, background=False)
    for _ in range(6):
        target = runner.tick()
    np.testing.assert_array_equal(target[0:3], STANDING_RESET[0:3])  # body xyz of a unimanual robot
    np.testing.assert_array_equal(target[12:18], STANDING_RESET[12:18])  # the idle left arm
    assert target[19] == STANDING_RESET[19]


def test_non_finite_chunks_are_rejected_and_the_target_held() -> None:
    class NaNPolicy(FakePolicy):
        def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
            chunk = super().predict_chunk(observation)
            chunk["eef"][1, 2] = np.nan
            return chunk

    runner = make_runner(NaNPolicy(horizon=3), replan_every=3, background=False)
    targets = [runner.tick() for _ in range(2)]
    assert runner.stats.rejected_chunks == 1 and runner.stats.held_ticks == 2
    np.testing.assert_array_equal(targets[1], STANDING_RESET)


def test_policy_errors_reach_the_caller() -> None:
    class Broken(FakePolicy):
        def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
            raise DataError("observation", "missing", "images/main")

    runner = make_runner(Broken(horizon=3), replan_every=3, background=True)
    runner.tick()
    runner.wait_for_inference(10.0)
    with pytest.raises(DataError, match="images/main"):
        runner.tick()
    runner.close()


def test_ensemble_weights_are_normalised_exponentials() -> None:
    weights = ensemble_weights(4, 0.3)
    assert weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(weights / weights[0], np.exp(-0.3 * np.arange(4)))


class YawPolicy(FakePolicy):
    """Rotations about one axis: body yaw only, end effectors unrotated (their blend is then exact)."""

    def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
        chunk = super().predict_chunk(observation)
        chunk["body"][:, 3:5] = 0.0
        chunk["eef"][:, 3:6] = chunk["eef"][:, 9:12] = 0.0
        return chunk


def test_ensembling_averages_all_chunks_of_the_step_as_specified() -> None:
    decay = 0.5
    runner = make_runner(YawPolicy(horizon=4), replan_every=1, ensemble_decay=decay, background=False)
    targets = [runner.tick() for _ in range(3)]
    # step 2 is covered by the chunks of steps 0, 1, 2 at positions 2, 1, 0; the oldest weighs most
    values = np.array([chunk_value(0, 2), chunk_value(1, 1), chunk_value(2, 0)])
    weights = np.exp(-decay * np.arange(3))
    expected = float((weights * values).sum() / weights.sum())
    assert targets[2][18] == pytest.approx(expected)  # a gripper: linear
    assert targets[2][6] == pytest.approx(expected)  # a position: linear
    assert targets[2][5] == pytest.approx(expected)  # body yaw: exact for rotations about one axis
    np.testing.assert_allclose(targets[2][3:5], 0.0, atol=1e-12)
    assert targets[1][18] == pytest.approx(
        (chunk_value(0, 1) + np.exp(-decay) * chunk_value(1, 0)) / (1 + np.exp(-decay))
    )


def test_rotations_blend_across_the_wrap_around() -> None:
    commands = np.zeros((2, 20))
    commands[:, 5] = (3.1, -3.1)  # body yaw either side of +-pi: 0.083 rad apart, not 6.2
    blended = blend_commands(commands, np.array([0.5, 0.5]))
    assert abs(blended[5]) == pytest.approx(np.pi)
    assert blended[18] == 0.0


def test_queue_without_ensembling_takes_the_newest_chunk() -> None:
    queue = ChunkQueue()
    queue.add(Chunk(0, np.zeros((5, 20))))
    queue.add(Chunk(2, np.ones((5, 20))))
    assert queue.target(1)[0] == 0.0 and queue.target(2)[0] == 1.0
    assert queue.target(7) is None and len(queue) == 0
    with pytest.raises(ConfigError):
        ChunkQueue(decay=-1.0)


def test_background_inference_never_blocks_the_control_tick() -> None:
    policy = BlockingPolicy(horizon=12)
    runner = make_runner(policy, replan_every=12, background=True)
    runner.tick()  # step 0 requests a chunk; the policy blocks
    assert policy.started.wait(10.0)
    targets = [runner.tick() for _ in range(8)]  # ticks go on while the network is busy
    assert runner.stats.ticks == 9 and runner.stats.held_ticks == 9 and policy.calls == 0
    for target in targets:
        np.testing.assert_array_equal(target, STANDING_RESET)
    policy.release.set()
    assert runner.wait_for_inference(10.0)
    target = runner.tick()  # step 9: the chunk of step 0 is time-aligned, its first 9 steps have passed
    assert target[18] == pytest.approx(chunk_value(0, 9))
    assert runner.stats.chunks == 1
    runner.close()


def test_a_chunk_that_arrives_after_its_end_is_dropped() -> None:
    policy = BlockingPolicy(horizon=3)
    runner = make_runner(policy, replan_every=10, background=True)
    runner.tick()
    assert policy.started.wait(10.0)
    for _ in range(4):
        runner.tick()
    policy.release.set()
    assert runner.wait_for_inference(10.0)
    runner.tick()
    assert runner.stats.stale_chunks == 1 and runner.stats.chunks == 0
    runner.close()


def test_a_slow_policy_spans_several_control_ticks_in_a_run() -> None:
    """The policy returns only after the control loop advanced 3 ticks: a blocking loop would never get there."""

    class TickCounting(FakePolicy):
        def __init__(self) -> None:
            super().__init__(horizon=20)
            self.spans: list[int] = []
            self.runner: PolicyRunner | None = None
            self.stopped = threading.Event()

        def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
            assert self.runner is not None
            start = self.runner.step
            while self.runner.step < start + 3 and not self.stopped.wait(0.002):
                pass
            if not self.stopped.is_set():
                self.spans.append(self.runner.step - start)
            return super().predict_chunk(observation)

    policy = TickCounting()
    runner = make_runner(policy, fps=200.0, replan_every=10, background=True)
    policy.runner = runner
    stats = runner.run(40)
    policy.stopped.set()
    runner.close()
    assert stats.ticks == 40 and len(stats.tick_times) == 40
    assert len(policy.spans) >= 2 and min(policy.spans) >= 3
    assert stats.chunks >= 2


def test_run_paces_ticks_on_the_clock() -> None:
    now = [0.0]

    def clock() -> float:
        return now[0]

    def sleep(seconds: float) -> None:
        now[0] += seconds

    class Slow(FakePolicy):
        def predict_chunk(self, observation: Mapping) -> dict[str, np.ndarray]:
            now[0] += 0.35  # a synchronous inference that overruns three periods
            return super().predict_chunk(observation)

    runner = make_runner(Slow(horizon=8), fps=10.0, replan_every=8, background=False)
    stats = runner.run(10, clock=clock, sleep=sleep)
    times = np.array(stats.tick_times)
    # tick 0 runs at 0 and overruns: the schedule restarts at 0.35 instead of bursting three ticks at once
    np.testing.assert_allclose(times[:3], [0.0, 0.35, 0.45])
    np.testing.assert_allclose(np.diff(times[1:8]), 0.1)
    assert stats.p99_period_deviation(10.0) == pytest.approx(0.25, abs=0.01)


def test_warmup_runs_one_discarded_inference_at_reset() -> None:
    policy = FakePolicy(horizon=4)
    runner = make_runner(policy, replan_every=4, background=False, warmup=True)
    assert policy.calls == 1 and runner.stats.requests == 0
    assert runner.tick()[18] == pytest.approx(chunk_value(1, 0))


def test_runner_config_is_validated() -> None:
    with pytest.raises(ConfigError, match="replan_every"):
        RunnerConfig(replan_every=0)
    with pytest.raises(ConfigError, match="fps"):
        RunnerConfig(fps=0.0)
    with pytest.raises(ConfigError, match="ensemble_decay"):
        RunnerConfig(ensemble_decay=float("nan"))
