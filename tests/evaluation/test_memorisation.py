"""Memorisation: MXT at the CPU scale, trained briefly on a few scripted robot demonstrations, does the task in
closed loop on the seeds it was trained on. The whole learning path is exercised: the scripted operator through
the teleoperation mapping (with DART noise), episode files, the dataset, the CPU recipe's training, the checkpoint,
inference and the evaluation's rollouts.

A rollout is chaotic (which seeds succeed differs between CPUs), so the test asks for a rate with a margin: at
least ``AT_LEAST`` of the ``EPISODES`` training seeds. Measured on AMD EPYC (benchmarks/RESULTS.md): this test
10/12 (10 min with its 12 demonstrations); with 8 demonstrations 5/8 after 2,000 steps and 0/8 after 1,000. A
pipeline that does not learn gets 0.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
import torch

from human2locoman.evaluation.rollout import RolloutConfig, closed_loop, load_inference
from human2locoman.sim.env import EnvConfig, H2LEnv
from human2locoman.tasks.collect import CollectConfig, collect, tried_seeds
from human2locoman.tasks.registry import make_task
from human2locoman.training.presets import load_preset
from human2locoman.training.trainer import Trainer

LOG = logging.getLogger(__name__)
TASK, MODE = "toy_collection", "unimanual-right"
EPISODES, STEPS, AT_LEAST = 12, 2000, 4
FIRST_SEED = 200000
"""Demonstration seeds from here (tried in order, failures discarded); never used for tuning anything."""


@pytest.mark.timeout(1800)
def test_a_briefly_trained_policy_succeeds_on_its_training_seeds(tmp_path: Path) -> None:
    data = tmp_path / "episodes"
    collect(CollectConfig(task=TASK, body="locoman", mode=MODE, episodes=EPISODES, out=data, seed=FIRST_SEED,
                          workers=2, action_noise=0.01, progress=False))  # fmt: skip
    seeds = sorted(seed for seed, entry in tried_seeds(data).items() if entry["success"])
    assert len(seeds) == EPISODES
    overrides = [f"steps={STEPS}", "optimizer.lr=3e-4", f"checkpoint_every={STEPS}", f"eval_every={STEPS}",
                 "data.val_fraction=0.0", "num_workers=0"]  # fmt: skip
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        Trainer(load_preset("mxt-scratch-quick", overrides), [data], tmp_path / "run", progress=False).fit()
    finally:
        torch.set_num_threads(before)
    policy, embodiment, replan = load_inference(tmp_path / "run" / "checkpoints" / "last", MODE)
    task = make_task(TASK, "locoman", MODE, "robot")
    env = H2LEnv(EnvConfig.quick("locoman", MODE, objects=task.objects()))
    try:
        rollout = RolloutConfig(task=TASK, mode=MODE, max_steps=360)
        results = {seed: closed_loop(task, env, policy, embodiment, seed, rollout, replan).result for seed in seeds}
    finally:
        env.close()
    won = [seed for seed, result in results.items() if result.success]
    LOG.info("memorisation: %d/%d training seeds succeeded", len(won), len(results))
    failed = {seed: result.explanation for seed, result in results.items() if not result.success}
    assert len(won) >= AT_LEAST, f"{len(won)}/{len(results)} training seeds succeeded, {AT_LEAST} expected: {failed}"
