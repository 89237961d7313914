"""The trainer's AdamW (training/optim.py): the same update as torch's on channels_last weights, same state."""

from __future__ import annotations

import copy

import pytest
import torch
from torch import nn

from human2locoman.training import checkpoint as ckpt
from human2locoman.training.optim import ChannelsLastAdamW, adamw

CPU = torch.device("cpu")


def _conv_net(channels_last: bool) -> nn.Module:
    torch.manual_seed(0)
    net = nn.Sequential(nn.Conv2d(3, 8, 3), nn.ReLU(), nn.Conv2d(8, 4, 1), nn.Flatten(), nn.Linear(4 * 4 * 4, 2))
    return net.to(memory_format=torch.channels_last) if channels_last else net


def _train(net: nn.Module, optimizer: torch.optim.Optimizer, steps: int = 4) -> None:
    torch.manual_seed(1)
    for _ in range(steps):
        optimizer.zero_grad(set_to_none=True)
        images = torch.randn(2, 3, 6, 6).contiguous(memory_format=torch.channels_last)
        net(images).square().mean().backward()
        optimizer.step()


@pytest.mark.parametrize("amsgrad", [False, True])
def test_same_parameters_and_state_as_torch_adamw_on_channels_last_weights(amsgrad: bool) -> None:
    reference, net = _conv_net(channels_last=True), _conv_net(channels_last=True)
    assert not reference[0].weight.is_contiguous()  # the case the class exists for
    options = {"lr": 1e-2, "weight_decay": 0.1, "amsgrad": amsgrad, "fused": True}
    torch_adamw = torch.optim.AdamW(reference.parameters(), **options)
    ours = ChannelsLastAdamW(net.parameters(), **options)
    _train(reference, torch_adamw)
    _train(net, ours)
    for (name, expected), actual in zip(reference.named_parameters(), net.parameters(), strict=True):
        torch.testing.assert_close(actual, expected, rtol=0, atol=0, msg=name)
        assert actual.stride() == expected.stride(), f"{name}: layout changed"
        for key, value in torch_adamw.state[expected].items():
            torch.testing.assert_close(ours.state[actual][key], value, rtol=0, atol=0, msg=f"{name}/{key}")


def test_a_gradient_in_another_layout_gets_the_same_update() -> None:
    reference, net = _conv_net(channels_last=True), _conv_net(channels_last=True)
    torch_adamw = torch.optim.AdamW(reference.parameters(), lr=1e-2, fused=True)
    ours = adamw(net.parameters(), lr=1e-2, weight_decay=1e-2, device=CPU)
    for model in (reference, net):
        for parameter in model.parameters():
            parameter.grad = torch.arange(parameter.numel(), dtype=torch.float32).view(parameter.shape) / 100
    assert not net[0].weight.grad.is_contiguous(memory_format=torch.channels_last)
    torch_adamw.step()
    ours.step()
    for expected, actual in zip(reference.parameters(), net.parameters(), strict=True):
        torch.testing.assert_close(actual, expected, rtol=0, atol=0)


def test_state_is_keyed_by_the_model_parameters_for_checkpoints() -> None:
    net = _conv_net(channels_last=True)
    optimizer = adamw(net.parameters(), lr=1e-2, weight_decay=1e-4, device=CPU)
    _train(net, optimizer)
    assert set(optimizer.state) == set(net.parameters())
    flat = ckpt.flatten_optimizer_state(optimizer, net)
    assert flat["0.weight/exp_avg"].shape == net[0].weight.shape
    other = copy.deepcopy(net)
    fresh = adamw(other.parameters(), lr=1e-2, weight_decay=1e-4, device=CPU)
    ckpt.load_optimizer_state(fresh, other, flat, "memory")
    for parameter, loaded in zip(net.parameters(), other.parameters(), strict=True):
        assert torch.equal(fresh.state[loaded]["exp_avg_sq"], optimizer.state[parameter]["exp_avg_sq"])
        assert fresh.state[loaded]["exp_avg"].stride() == loaded.stride()  # the layout comes back too
