"""``h2l demo``: the smallest complete loop on the bundled simulation, end to end.

A tiny experiment (``experiment.plan`` presets ``demo``, and ``demo-smoke`` for the tests): scripted human and
robot demonstrations of unimanual toy collection (the robot's with DART noise), MXT pretrained on the human ones
and finetuned on the robot ones at the CPU scale (docs/cpu-recipe.md), rollouts on in- and out-of-distribution
toys with a video, and the report (``experiment.report``). A rerun into the same folder skips finished stages.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from human2locoman import outdir

PRESETS = {"quick": "demo", "smoke": "demo-smoke"}
"""``h2l demo --preset`` -> the experiment plan it runs."""
TASK, MODE = "toy_collection", "unimanual-right"


def _handler(args: argparse.Namespace) -> int:
    from human2locoman.experiment.cli import log_outputs, quiet_logs

    quiet_logs()
    from human2locoman.experiment.plan import get_plan
    from human2locoman.experiment.run import Experiment, run_experiment

    out = Path(args.out)
    with outdir.claim(out):
        experiment = Experiment(get_plan(PRESETS[args.preset]), TASK, MODE, out, args.seed, not args.no_progress)
        log_outputs(out, run_experiment(experiment))
    return 0


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "demo", help="run the main job end to end in the simulation: demonstrations, pretraining, finetuning, eval"
    )
    parser.add_argument("--preset", choices=sorted(PRESETS), default="quick", help="size of the run (default: quick)")
    parser.add_argument("--out", default="runs/demo", help="output folder (default: runs/demo)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.set_defaults(func=_handler)
