"""Export one embodiment's inference graph (``torch.export``, a ``.pt2`` file) and check it against eager mode.

The exported program takes the sample-format tensors of a batch, positionally in ``input_names``
order (views, then proprio modalities), with the example's shapes (batch size and image sizes are
fixed), and returns one ``(B, h, D)`` tensor per ``output_names``. The names are stored in the file
(``extra_files``) and returned by :func:`load_exported`. (TorchScript is deprecated in this torch.)
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn

from human2locoman.errors import UserError
from human2locoman.policy.base import Policy

METADATA = "h2l_export.json"


class ExportMismatchError(UserError):
    """The exported graph's outputs differ from eager mode beyond the tolerance."""


class EmbodimentGraph(nn.Module):
    """``policy.predict`` for one embodiment with positional tensor inputs and a tuple output."""

    def __init__(self, policy: Policy, embodiment: str) -> None:
        super().__init__()
        policy.check_embodiment(embodiment)
        e = policy.embodiments[embodiment]
        self.policy, self.embodiment = policy, embodiment
        self.input_names = [f"obs.{v}" for v in e.images] + [f"obs.{m.name}" for m in e.modalities.proprio]
        self.output_names = policy.used_actions(embodiment)

    def forward(self, *inputs: Tensor) -> tuple[Tensor, ...]:
        predictions = self.policy.predict(self.embodiment, dict(zip(self.input_names, inputs, strict=True)))
        return tuple(predictions[name] for name in self.output_names)


def export_policy(policy: Policy, embodiment: str, example: Mapping[str, Tensor], path: str | Path) -> Path:
    """Export ``policy`` (in eval mode) for ``embodiment``, shaped like the example batch, to ``path``."""
    graph = EmbodimentGraph(policy.eval(), embodiment)
    inputs = tuple(example[name] for name in graph.input_names)
    with torch.no_grad():
        program = torch.export.export(graph, inputs)
    metadata = {"embodiment": embodiment, "inputs": graph.input_names, "outputs": graph.output_names}
    path = Path(path)
    torch.export.save(program, path, extra_files={METADATA: json.dumps(metadata)})
    return path


def load_exported(path: str | Path) -> tuple[nn.Module, dict[str, Any]]:
    """The exported graph as a callable module and its metadata (``embodiment``, ``inputs``, ``outputs``)."""
    extra = {METADATA: ""}
    if not Path(path).is_file():
        raise UserError(f"{path}: exported policy not found")
    try:
        program = torch.export.load(path, extra_files=extra)
    except Exception as exc:
        raise UserError(f"{path}: not an exported policy ({type(exc).__name__})") from None
    return program.module(), json.loads(extra[METADATA])


@torch.no_grad()
def check_export(
    exported: nn.Module, policy: Policy, embodiment: str, example: Mapping[str, Tensor], atol: float = 1e-5
) -> float:
    """Largest absolute difference between exported and eager outputs; ExportMismatchError above ``atol``."""
    graph = EmbodimentGraph(policy.eval(), embodiment)
    inputs = tuple(example[name] for name in graph.input_names)
    eager, traced = graph(*inputs), exported(*inputs)
    error = max(float((a - b).abs().max()) for a, b in zip(eager, traced, strict=True))
    if error > atol:
        raise ExportMismatchError(f"exported graph for '{embodiment}' differs from eager mode by {error:.3g} > {atol}")
    return error
