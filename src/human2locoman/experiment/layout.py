"""The folder an experiment runs in (``experiment.run`` writes it, ``experiment.report`` reads it).

Layout of ``out``::

    plan.json                 the plan, task, mode and seed (a rerun must match its data settings)
    stages.jsonl              one line per stage and run: ``{"stage", "status": "ran" | "skipped", "seconds"}``
    data/human/               scripted human demonstrations (``tasks.collect``; resumes by its own log)
    data/human-<pct>/         with ``human_shares``: hard links to the first pct % of the human set
    data/robot/               the largest robot set; ``data/robot-<n>/`` hard links to its first n episodes
    runs/<model>-pretrain/    pretraining on the human data (one per model, shared by every robot set);
                              ``runs/<model>-pretrain-h<pct>/`` on a share of it (``human_shares``)
    runs/<method>-<n>/        each method on each robot set: checkpoints, TensorBoard, ``result.json``, with
                              ``select_rollouts`` the checkpoint chosen by rollouts (``selection.json``)
    eval/                     ``eval.json``, ``summary.md``, ``substeps.png``, ``videos/`` (``evaluation``)
    report.md, *.png          the Table II report and its plots (``experiment.report``)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

PLAN_FILE = "plan.json"
STAGE_LOG = "stages.jsonl"
RESULT_FILE = "result.json"
EVAL_DIR = "eval"


def read_stage_log(out: Path) -> list[dict[str, Any]]:
    """The entries of ``out/stages.jsonl`` (empty when there is none)."""
    path = out / STAGE_LOG
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
