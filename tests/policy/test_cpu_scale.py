"""The CPU scale's small image encoder: shapes, every policy builds with it, inference folds its BatchNorm."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import torch
from conftest import POLICIES

from human2locoman.errors import ConfigError
from human2locoman.policy.layers import ConvFeatures, ResNet18Features
from human2locoman.policy.optimize import inference_copy


@pytest.mark.parametrize(("height", "width"), [(60, 160), (17, 33)])
def test_conv_features_have_output_stride_8(height: int, width: int) -> None:
    net = ConvFeatures((8, 8, 16, 16), "batch")
    out = net(torch.zeros(2, 3, height, width))
    expected = (2, 16, height, width)
    for _ in range(3):
        expected = (*expected[:2], (expected[2] + 1) // 2, (expected[3] + 1) // 2)
    assert out.shape == expected


@pytest.mark.parametrize("name", POLICIES)
def test_every_policy_builds_and_runs_with_the_small_cnn(
    name: str, make_policy: Callable, make_batch: Callable
) -> None:
    policy = make_policy(name, ["locoman_unimanual_right"], backbone="conv", conv_widths=[8, 8, 16])
    assert any(isinstance(m, ConvFeatures) for m in policy.modules())
    assert not any(isinstance(m, ResNet18Features) for m in policy.modules())
    loss, info = policy(make_batch(["locoman_unimanual_right"]))
    assert torch.isfinite(loss) and info["loss"] > 0


def test_folded_batchnorm_computes_the_same(make_policy: Callable, make_batch: Callable) -> None:
    policy = make_policy("mxt", ["locoman_unimanual_right"], backbone="conv", conv_widths=[8, 8, 16])
    batches = make_batch(["locoman_unimanual_right"], batch_size=4)
    policy.train()
    policy(batches)  # moves the running statistics away from their initial values
    policy.eval()
    batch = batches["locoman_unimanual_right"]
    fast = inference_copy(policy)
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in fast.modules())
    with torch.no_grad():
        expected = policy.predict("locoman_unimanual_right", batch)
        got = fast.predict("locoman_unimanual_right", batch)
    for modality, value in expected.items():
        np.testing.assert_allclose(got[modality].numpy(), value.numpy(), atol=1e-4)


def test_small_cnn_config_errors(make_policy: Callable) -> None:
    with pytest.raises(ConfigError, match="backbone"):
        make_policy("mxt", ["locoman_unimanual_right"], backbone="vit")
    with pytest.raises(ConfigError, match="conv_widths"):
        make_policy("mxt", ["locoman_unimanual_right"], backbone="conv", conv_widths=[8, 8])
    with pytest.raises(ConfigError, match="pretrained_backbone"):
        make_policy("mxt", ["locoman_unimanual_right"], backbone="conv", pretrained_backbone="r18.pth")


def test_hit_token_grid_pools_each_view_to_that_many_tokens(make_policy: Callable, make_batch: Callable) -> None:
    body = "locoman_unimanual_right"
    batch = make_batch([body])[body]
    images = [batch[f"obs.{view}"] for view in ("main", "wrist")]
    counts = {}
    for grid in (None, [1, 2]):
        policy = make_policy("hit", [body], backbone="conv", conv_widths=[8, 8, 16], token_grid=grid)
        tokens, positions = policy.tokenizers[body]["image"](images)
        assert tokens.shape[1] == positions.shape[0]
        counts[str(grid)] = tokens.shape[1]
        loss, _ = policy({body: batch})
        assert torch.isfinite(loss)
    assert counts["[1, 2]"] == 2 * 2
    assert counts["None"] > counts["[1, 2]"]
    for bad in ([2], [0, 4], [2.5, 4], 3):
        with pytest.raises(ConfigError, match="token_grid"):
            make_policy("hit", [body], token_grid=bad)
