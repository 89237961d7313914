"""``h2l demo --preset smoke``: the main job end to end in the simulation, through its CLI handler."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import pytest

from human2locoman.demo import register


def test_demo_smoke_runs_the_loop_and_says_where_everything_is(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["demo", "--preset", "smoke", "--out", str(tmp_path), "--no-progress"])
    with caplog.at_level(logging.INFO):
        assert args.func(args) == 0
    report = (tmp_path / "report.md").read_text()
    assert "| MXT-Pretrained | 2 |" in report and "MXT-Scratch" not in report
    videos = sorted((tmp_path / "eval" / "videos").glob("*.mp4"))
    assert videos and all(v.stat().st_size > 0 for v in videos)
    written = caplog.text
    assert f"report:  {tmp_path / 'report.md'}" in written and str(videos[0]) in written
    assert "saved " not in written  # no line per recorded demonstration
    meta = json.loads((tmp_path / "runs" / "mxt-pretrained-2" / "checkpoints" / "last" / "checkpoint.json").read_text())
    pretrained = Path(meta["train_config"]["init"]["checkpoint"])
    assert meta["step"] == 2 and pretrained.parent.parent == tmp_path / "runs" / "mxt-pretrain"
    assert len(list((tmp_path / "data" / "human").glob("*.hdf5"))) == 2  # pretrained on the human demonstrations
