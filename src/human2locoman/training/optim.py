"""The trainer's optimizer: AdamW (fused kernel where the device has one), fast on channels_last weights.

torch's fused CPU AdamW ran ~1.7x slower on channels_last tensors than on contiguous ones (the 3x3 and
7x7 convolution weights of the ResNet-18s once ``channels_last`` is on: 52 vs 31 ms per step over MXT's
24.7M parameters, 1 thread). AdamW is elementwise, so :class:`ChannelsLastAdamW` hands its kernel each
such parameter, gradient and moment as the contiguous view of its storage: the same update, the same
state (keyed by the model's parameters, in their shapes), hence the same checkpoints.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import torch
from torch import Tensor, nn


def _channels_last_only(tensor: Tensor) -> bool:
    """A 4D tensor dense in channels_last order but not in the default one."""
    return tensor.dim() == 4 and not tensor.is_contiguous() and tensor.is_contiguous(memory_format=torch.channels_last)


class ChannelsLastAdamW(torch.optim.AdamW):
    """``torch.optim.AdamW`` whose kernel sees channels_last tensors as contiguous ``(O, H, W, I)`` views.

    A channels_last parameter is passed with its gradient and moments permuted alike, so the kernel pairs
    the same elements whatever their layouts (they are channels_last too: autograd and AdamW's state
    follow the parameter's layout, and then every view is contiguous). It overrides torch's private
    ``Adam._init_group`` (the lists it fills); tests/training/test_training_optim.py compares every update
    and state with ``torch.optim.AdamW``'s, so a change there fails loudly.
    """

    def _init_group(self, group: dict[str, Any], *lists: list[Tensor]) -> Any:
        # lists: params with grad, grads, exp_avgs, exp_avg_sqs, max_exp_avg_sqs, state steps (torch.optim.Adam)
        result = super()._init_group(group, *lists)
        params, grads, exp_avgs, exp_avg_sqs, max_exp_avg_sqs = lists[:5]
        elementwise = [params, grads, exp_avgs, exp_avg_sqs] + ([max_exp_avg_sqs] if group["amsgrad"] else [])
        for i in range(len(params)):
            if _channels_last_only(params[i]):
                for tensors in elementwise:
                    tensors[i] = tensors[i].permute(0, 2, 3, 1)
        return result


def adamw(
    parameters: Iterable[nn.Parameter] | Iterable[dict[str, Any]], lr: float, weight_decay: float, device: torch.device
) -> ChannelsLastAdamW:
    """The training optimizer over ``parameters`` (or parameter groups): fused on CPU and CUDA (one kernel per
    step)."""
    return ChannelsLastAdamW(parameters, lr=lr, weight_decay=weight_decay, fused=device.type in ("cpu", "cuda"))
