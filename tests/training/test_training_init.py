"""Finetuning transfer on MXT: only the trunk (optionally the tokenizers' cross-attention) is copied."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from human2locoman.embodiments import get_embodiment
from human2locoman.errors import ConfigError
from human2locoman.policy.pretrained import load_pretrained
from human2locoman.policy.registry import build_policy
from human2locoman.training import checkpoint as ckpt
from human2locoman.training.presets import load_preset

SIZES = {"main": (32, 64), "wrist": (32, 32)}


def _mxt(embodiments: list[str], seed: int, **changes: object) -> torch.nn.Module:
    config = load_preset("mxt-pretrain-smoke").model.config.to_dict()
    config.update(changes)
    torch.manual_seed(seed)
    return build_policy(
        "mxt", config, embodiments=[get_embodiment(e) for e in embodiments], image_sizes=SIZES, chunk_size=8
    )


def _save(policy: torch.nn.Module, directory: Path, embodiments: list[str]) -> Path:
    meta = ckpt.CheckpointMeta(
        model_name="mxt",
        model_config=policy.config.to_dict(),  # type: ignore[operator]
        train_config={},
        embodiments=ckpt.embodiment_specs([get_embodiment(e) for e in embodiments]),
        statistics={},
        image_sizes={k: list(v) for k, v in SIZES.items()},
        chunk_size=8,
        step=1,
        seed=0,
    )
    return ckpt.save_checkpoint(directory, policy, meta)


HUMAN = ["human_unimanual_right", "human_bimanual"]
ROBOT = ["locoman_unimanual_right"]


@pytest.fixture(scope="module")
def pretrained(tmp_path_factory: pytest.TempPathFactory) -> tuple[torch.nn.Module, Path]:
    policy = _mxt(HUMAN, seed=1)
    return policy, _save(policy, tmp_path_factory.mktemp("pre") / "last", HUMAN)


def test_trunk_only_transfer(pretrained: tuple[torch.nn.Module, Path]) -> None:
    source, directory = pretrained
    target = _mxt(ROBOT, seed=2)
    fresh = {k: v.clone() for k, v in target.state_dict().items()}
    copied = ckpt.initialize_from(target, directory, "trunk")
    assert copied and all(k.startswith("trunk.") for k in copied)
    theirs = source.state_dict()
    for key, value in target.state_dict().items():
        if key.startswith("trunk."):
            assert torch.equal(value, theirs[key]), key
        else:
            assert torch.equal(value, fresh[key]), key  # tokenizers / detokenizers keep their fresh init
    main = [k for k in fresh if k.startswith("tokenizers.locoman_unimanual_right.main.")]
    human = [k.replace("locoman_unimanual_right", "human_unimanual_right") for k in main]
    assert main and not all(torch.equal(fresh[a], theirs[b]) for a, b in zip(main, human, strict=True))


def test_transfer_of_tokenizer_attention(pretrained: tuple[torch.nn.Module, Path]) -> None:
    source, directory = pretrained
    target = _mxt(ROBOT, seed=3)
    fresh = {k: v.clone() for k, v in target.state_dict().items()}
    copied = set(ckpt.initialize_from(target, directory, "trunk+tokenizer_attention"))
    theirs, mine = source.state_dict(), target.state_dict()
    attention = [k for k in copied if k.startswith("tokenizers.")]
    assert attention and all(".cross_attn." in k for k in attention)
    for key in attention:  # the same-mode human embodiment (unimanual right) is the source
        assert torch.equal(mine[key], theirs[key.replace("locoman_unimanual_right", "human_unimanual_right")])
    wrist = [k for k in mine if k.startswith("tokenizers.locoman_unimanual_right.wrist.")]
    assert wrist and all(k not in copied and torch.equal(mine[k], fresh[k]) for k in wrist)  # humans have no wrist view
    features = [k for k in mine if ".main.features." in k]
    assert features and all(torch.equal(mine[k], fresh[k]) for k in features)


def test_incompatible_init_is_one_line_config_error(pretrained: tuple[torch.nn.Module, Path]) -> None:
    _, directory = pretrained
    wider = _mxt(ROBOT, seed=0, hidden_dim=48, trunk_heads=4)
    with pytest.raises(ConfigError, match="--init") as info:
        ckpt.initialize_from(wider, directory, "trunk")
    assert "\n" not in str(info.value)
    deeper = _mxt(ROBOT, seed=0, trunk_encoder_layers=3)
    with pytest.raises(ConfigError, match="does not fit"):
        ckpt.initialize_from(deeper, directory, "trunk")


@pytest.mark.parametrize("held", [2, 1])
def test_freeze_trunk_steps_hold_the_copied_trunk_that_long(
    pretrained: tuple[torch.nn.Module, Path], tmp_path: Path, held: int
) -> None:
    from human2locoman.data.synthetic import write_dataset
    from human2locoman.training.trainer import Trainer

    source, directory = pretrained
    write_dataset(tmp_path / "robot", ROBOT[0], 2, 12, image_size=(32, 64), seed=0)
    overrides = ["steps=2", f"init.checkpoint={directory}", f"init.freeze_trunk_steps={held}", "optimizer.lr=1e-2"]
    Trainer(load_preset("mxt-finetune-smoke", overrides), [tmp_path / "robot"], tmp_path / "run", progress=False).fit()
    policy, _ = load_pretrained(tmp_path / "run" / "checkpoints" / "last")
    theirs, mine = source.state_dict(), policy.state_dict()
    trunk = [k for k in mine if k.startswith("trunk.") and k.endswith("weight")]
    kept = [torch.equal(mine[k], theirs[k]) for k in trunk]
    assert all(kept) if held == 2 else not any(kept)


def test_freeze_trunk_steps_must_not_be_negative() -> None:
    with pytest.raises(ConfigError, match="freeze_trunk_steps"):
        load_preset("mxt-finetune-smoke", ["init.freeze_trunk_steps=-1"])
