"""The training loop on a tiny policy: overfitting, resume equivalence, NaN stop, validation and logs."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from h2l_train_helpers import TinyPolicy, make_dataset, tiny_config

from human2locoman.errors import ConfigError
from human2locoman.policy import pretrained
from human2locoman.training import checkpoint as ckpt
from human2locoman.training.trainer import CoTrainBatches, Trainer, TrainingDivergedError, select_embodiments

NO_VAL = {"chunk_size": 4, "image_sizes": {"main": [16, 32], "wrist": [16, 16]}, "val_fraction": 0.0}


pytestmark = pytest.mark.usefixtures("one_thread")


def _weights(run: Path, name: str = "last") -> dict[str, torch.Tensor]:
    return ckpt.read_tensors(run / "checkpoints" / name)


def test_tiny_run_overfits_a_few_episodes(tmp_path: Path) -> None:
    data = make_dataset(tmp_path, "locoman_unimanual_right", episodes=2, length=8)
    config = tiny_config(steps=150, data=NO_VAL, eval_every=1000, checkpoint_every=1000, log_every=50)
    result = Trainer(config, [data], tmp_path / "run", progress=False).fit()
    first, last = sum(result.losses[:5]) / 5, sum(result.losses[-10:]) / 10
    assert len(result.losses) == 150
    assert last < first / 8, (first, last)


def test_resume_repeats_the_uninterrupted_run(tmp_path: Path) -> None:
    data = make_dataset(tmp_path, "locoman_unimanual_right", episodes=3, length=10)
    # dropout > 0 so the RNG state matters; 10 steps span several sampler epochs
    full = Trainer(tiny_config(steps=10, trunk_dropout=0.3), [data], tmp_path / "full", progress=False).fit()
    half = Trainer(tiny_config(steps=4, trunk_dropout=0.3), [data], tmp_path / "split", progress=False).fit()
    rest = Trainer(tiny_config(steps=10, trunk_dropout=0.3), [data], tmp_path / "split", resume=True, progress=False)
    resumed = rest.fit()
    assert resumed.start_step == 4
    assert half.losses + resumed.losses == pytest.approx(full.losses, rel=1e-6, abs=1e-7)
    a, b = _weights(tmp_path / "full"), _weights(tmp_path / "split")
    assert a.keys() == b.keys()
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=1e-6, atol=1e-7)
    assert ckpt.read_meta(tmp_path / "split" / "checkpoints" / "last").step == 10


def test_resume_refuses_a_config_change_that_breaks_the_exact_resume(tmp_path: Path) -> None:
    data = make_dataset(tmp_path, "locoman_unimanual_right", episodes=3, length=10)
    Trainer(tiny_config(steps=2), [data], tmp_path / "run", progress=False).fit()
    changed = tiny_config(steps=4, batch_size=2, optimizer={"lr": 1e-3, "weight_decay": 1e-4}, log_every=1)
    with pytest.raises(ConfigError) as info:
        Trainer(changed, [data], tmp_path / "run", resume=True, progress=False).fit()
    message = str(info.value)
    assert "batch_size 4 -> 2" in message and "optimizer.lr 0.003 -> 0.001" in message and "\n" not in message
    assert "steps 2 -> 4" not in message and "log_every" not in message, "resumable keys pass"
    assert ckpt.read_meta(tmp_path / "run" / "checkpoints" / "last").step == 2
    resumed = Trainer(changed, [data], tmp_path / "run", resume=True, accept_changes=True, progress=False).fit()
    assert resumed.start_step == 2 and ckpt.read_meta(tmp_path / "run" / "checkpoints" / "last").step == 4


def test_resume_refuses_other_data(tmp_path: Path) -> None:
    data = make_dataset(tmp_path, "locoman_unimanual_right", episodes=3, length=10)
    other = make_dataset(tmp_path / "other", "locoman_unimanual_right", episodes=3, length=10, seed=5)
    Trainer(tiny_config(steps=2), [data], tmp_path / "run", progress=False).fit()
    assert ckpt.read_meta(tmp_path / "run" / "checkpoints" / "last").data_dirs == [str(data.resolve())]
    with pytest.raises(ConfigError, match=r"--data .* -> .*other"):
        Trainer(tiny_config(steps=4), [other], tmp_path / "run", resume=True, progress=False).fit()
    assert Trainer(tiny_config(steps=4), [data], tmp_path / "run", resume=True, progress=False).fit().start_step == 2


def test_resume_without_checkpoint_is_a_config_error(tmp_path: Path) -> None:
    data = make_dataset(tmp_path, "human_unimanual_left", episodes=2, length=6)
    with pytest.raises(Exception, match="--resume") as info:
        Trainer(tiny_config(), [data], tmp_path / "none", resume=True, progress=False).fit()
    assert type(info.value).__name__ == "ConfigError"


def test_nan_loss_stops_and_keeps_the_last_good_checkpoint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    data = make_dataset(tmp_path, "locoman_bimanual", episodes=3, length=10)
    calls = {"n": 0}
    original = TinyPolicy.forward

    def poisoned(self: TinyPolicy, batch: object) -> tuple[torch.Tensor, dict[str, float]]:
        loss, info = original(self, batch)  # type: ignore[arg-type]
        calls["n"] += self.training
        return (loss * math.nan if calls["n"] == 6 and self.training else loss), info

    monkeypatch.setattr(TinyPolicy, "forward", poisoned)
    run = tmp_path / "run"
    with pytest.raises(TrainingDivergedError, match="NaN/Inf at step 6") as info:
        Trainer(tiny_config(steps=10, checkpoint_every=4), [data], run, progress=False).fit()
    assert "\n" not in str(info.value) and "step 4" in str(info.value)
    assert info.value.exit_code != 0
    assert ckpt.read_meta(run / "checkpoints" / "last").step == 4
    assert all(torch.isfinite(t).all() for t in _weights(run).values())


def test_validation_best_checkpoint_and_tensorboard(tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    data = make_dataset(tmp_path, "locoman_unimanual_left", episodes=4, length=8)
    run = tmp_path / "run"
    result = Trainer(tiny_config(steps=8, eval_every=2), [data], run, progress=False).fit()
    assert sorted(result.val_losses) == [2, 4, 6, 8]
    assert result.best_val_loss == min(result.val_losses.values())
    best = ckpt.read_meta(run / "checkpoints" / "best")
    assert best.val_loss == result.best_val_loss
    assert not (run / "checkpoints" / "best" / ckpt.OPTIMIZER_FILE).exists()
    events = EventAccumulator(str(run / "tensorboard"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    expected = {"val/loss", "train/loss", "train/lr", "train/samples_per_s"}
    assert expected | {f"train/loss/locoman_unimanual_left/{m}" for m in ("body", "eef", "gripper")} <= tags


@pytest.mark.parametrize("cotrain", [False, True])
def test_co_training_on_human_and_robot_data(tmp_path: Path, cotrain: bool) -> None:
    human = make_dataset(tmp_path, "human_bimanual", episodes=3, length=8)
    robot = make_dataset(tmp_path, "locoman_bimanual", episodes=3, length=8, seed=1)
    run = tmp_path / "run"
    Trainer(tiny_config(steps=6, embodiments=None, cotrain=cotrain), [human, robot], run, progress=False).fit()
    meta = ckpt.read_meta(run / "checkpoints" / "last")
    assert sorted(meta.embodiments) == ["human_bimanual", "locoman_bimanual"]
    assert sorted(meta.statistics["embodiments"]) == ["human_bimanual", "locoman_bimanual"]
    policy, _ = pretrained.load_pretrained(run / "checkpoints" / "last")
    assert sorted(policy.tokenizers) == ["human_bimanual", "locoman_bimanual"]


def test_cotrain_batches_mix_embodiments_and_split_evenly_over_ranks(tmp_path: Path) -> None:
    from human2locoman.config import from_dict
    from human2locoman.data.dataset import DataConfig
    from human2locoman.data.loader import build_loaders
    from human2locoman.training.distributed import DistContext

    dirs = [make_dataset(tmp_path, "human_unimanual_left", 2, 6), make_dataset(tmp_path, "locoman_bimanual", 2, 6)]
    dataset = build_loaders(dirs, from_dict(DataConfig, NO_VAL), 4, 0, 0, progress=False).train_dataset
    owner = np.array([r.embodiment for r in dataset.records])[dataset.sample_episodes()]

    def take(start: int, count: int, rank: int = 0, world: int = 1) -> list[list[int]]:
        batches = iter(CoTrainBatches(dataset, 8, seed=5, start_step=start, context=DistContext(rank, world)))
        return [[key.index for key in next(batches)] for _ in range(count)]

    full = take(0, 4)
    assert all(sorted(owner[b]) == ["human_unimanual_left"] * 4 + ["locoman_bimanual"] * 4 for b in full)
    assert take(2, 2) == full[2:]  # a pure function of (seed, step): resumable anywhere
    for step, batch in enumerate(full):
        halves = take(step, 1, 0, 2)[0], take(step, 1, 1, 2)[0]
        assert sorted(halves[0] + halves[1]) == sorted(batch)
        assert sorted(owner[halves[0]]) == sorted(owner[halves[1]])  # same mix on every rank


def test_body_selectors_pick_the_embodiments_present(tmp_path: Path) -> None:
    from human2locoman.embodiments import default_registry

    human = make_dataset(tmp_path, "human_unimanual_right", episodes=1, length=4)
    robot = make_dataset(tmp_path, "locoman_bimanual", episodes=1, length=4)
    registry = default_registry()
    assert select_embodiments(["human"], [human, robot], registry) == ["human_unimanual_right"]
    assert select_embodiments(["locoman", "human_bimanual"], [robot], registry) == [
        "human_bimanual",
        "locoman_bimanual",
    ]
    assert select_embodiments(None, [robot], registry) is None
    with pytest.raises(Exception, match="unknown selector 'robot'"):
        select_embodiments(["robot"], [robot], registry)


class _Steep(torch.nn.Module):
    """Loss ``100 |w|^2`` at ``w = (3, -4)``: its gradient ``200 w`` has norm 1000."""

    def __init__(self) -> None:
        super().__init__()
        self.weight = torch.nn.Parameter(torch.tensor([3.0, -4.0]))

    def forward(self, batch: object) -> tuple[torch.Tensor, dict[str, float]]:
        loss = 100.0 * (self.weight**2).sum()
        return loss, {"loss": float(loss.detach())}


@pytest.mark.parametrize(("clip", "norm"), [(None, 1000.0), (0.5, 0.5), (2000.0, 1000.0)])
def test_grad_clip_bounds_the_global_gradient_norm(tmp_path: Path, clip: float | None, norm: float) -> None:
    config = tiny_config(optimizer={"lr": 1e-3, "grad_clip": clip})
    trainer = Trainer(config, [tmp_path], tmp_path / "run", progress=False)
    model = _Steep()
    start = model.weight.detach().clone()
    optimizer = torch.optim.SGD(model.parameters(), lr=0.1)
    trainer._train_step(model, optimizer, {})
    assert model.weight.grad is not None
    assert float(model.weight.grad.norm()) == pytest.approx(norm, rel=1e-5)
    torch.testing.assert_close(model.weight.detach(), start - 0.1 * model.weight.grad)


def test_warmup_and_cosine_schedule() -> None:
    from human2locoman.training.config import OptimizerConfig

    cosine = OptimizerConfig(lr=1e-3, schedule="cosine", warmup_steps=10)
    rates = [cosine.lr_at(step, 110) for step in range(110)]
    assert rates[0] == pytest.approx(1e-4) and rates[9] == pytest.approx(1e-3)
    assert all(a <= b for a, b in itertools.pairwise(rates[:10]))
    assert all(a >= b for a, b in itertools.pairwise(rates[10:]))
    assert rates[60] == pytest.approx(0.5e-3) and rates[-1] < 1e-6
    constant = OptimizerConfig(lr=1e-3)
    assert {constant.lr_at(step, 50) for step in range(50)} == {1e-3}


def test_schedule_reaches_the_optimizer_and_resume_keeps_it(tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    data = make_dataset(tmp_path, "locoman_unimanual_right", episodes=2, length=8)
    schedule = {"lr": 1e-3, "schedule": "cosine", "warmup_steps": 2}
    config = tiny_config(steps=8, optimizer=schedule, log_every=1, checkpoint_every=2, keep_checkpoints=True)
    Trainer(config, [data], tmp_path / "run", progress=False).fit()
    events = EventAccumulator(str(tmp_path / "run" / "tensorboard"))
    events.Reload()
    logged = [e.value for e in events.Scalars("train/lr")]
    assert logged == pytest.approx([config.optimizer.lr_at(s, 8) for s in range(8)])
    kept = sorted(p.name for p in (tmp_path / "run" / "checkpoints").glob("step_*"))
    assert kept == ["step_000002", "step_000004", "step_000006", "step_000008"]
    assert ckpt.read_meta(tmp_path / "run" / "checkpoints" / "step_000004").step == 4
