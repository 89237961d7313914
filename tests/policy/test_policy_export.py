"""Export: the traced inference graph of one embodiment matches eager mode."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
import torch
from conftest import POLICIES

from human2locoman.errors import UserError
from human2locoman.policy.export import ExportMismatchError, check_export, export_policy, load_exported


@pytest.mark.parametrize("name", POLICIES)
def test_exported_graph_matches_eager_mode(
    name: str, tmp_path: Path, make_policy: Callable, make_batch: Callable
) -> None:
    embodiment = "locoman_unimanual_right"
    policy = make_policy(name, [embodiment]).eval()
    traced_on = make_batch([embodiment], seed=1)[embodiment]
    module, metadata = load_exported(export_policy(policy, embodiment, traced_on, tmp_path / "graph.pt2"))
    assert metadata["embodiment"] == embodiment
    assert metadata["outputs"] == policy.used_actions(embodiment)
    other = make_batch([embodiment], seed=2)[embodiment]
    assert check_export(module, policy, embodiment, other) <= 1e-5


def test_masked_embodiment_exports_and_a_mismatch_is_reported(
    tmp_path: Path, make_policy: Callable, make_batch: Callable
) -> None:
    policy = make_policy("mxt", ["human_bimanual"]).eval()
    batch = make_batch(["human_bimanual"])["human_bimanual"]
    module, _ = load_exported(export_policy(policy, "human_bimanual", batch, tmp_path / "graph.pt2"))
    assert (
        check_export(module, policy, "human_bimanual", make_batch(["human_bimanual"], seed=3)["human_bimanual"]) <= 1e-5
    )
    with torch.no_grad():
        policy.trunk.output_queries.add_(torch.randn_like(policy.trunk.output_queries))
    with pytest.raises(ExportMismatchError, match="human_bimanual"):
        check_export(module, policy, "human_bimanual", batch)
    (tmp_path / "junk.pt").write_bytes(b"not a model")
    with pytest.raises(UserError, match=r"junk\.pt"):
        load_exported(tmp_path / "junk.pt")
