"""``h2l experiment --all``: the paper's six tasks one after another, each a resumable experiment in its own
folder (``<out>/<short name>/``, ``experiment.layout``), and one summary, ``<out>/table2.md``, in the layout of
Table II with the paper's figures beside ours and the difference."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from human2locoman import atomic, outdir
from human2locoman.experiment.layout import EVAL_DIR, PLAN_FILE
from human2locoman.experiment.paper import PAPER_TASKS, PaperCell, PaperTask, paper_cell
from human2locoman.experiment.plan import get_plan
from human2locoman.experiment.report import REPORT_FILE, collect_rows, pooled_rate
from human2locoman.experiment.run import Experiment, run_experiment

LOG = logging.getLogger(__name__)
SUMMARY_FILE = "table2.md"


def suite(preset: str, out: Path, **options: Any) -> list[Experiment]:
    """One :class:`Experiment` per paper task, each sized for its task (``get_plan``) in ``out/<short name>``;
    ``options``: ``ablation`` and the other fields of :class:`Experiment` (seed, progress, overwrite, rerun)."""
    ablation = bool(options.pop("ablation", False))
    experiments = []
    for entry in PAPER_TASKS:
        plan = get_plan(preset, task=entry.task, mode=entry.mode, ablation=ablation)
        experiments.append(Experiment(plan, entry.task, entry.mode, out / entry.short, **options))
    return experiments


def run_suite(experiments: list[Experiment], out: Path) -> Path:
    """Every experiment in turn (each skips its finished stages), then the summary; returns its path."""
    for index, experiment in enumerate(experiments, start=1):
        LOG.info("=== task %d/%d: %s, %s -> %s", index, len(experiments), experiment.task, experiment.mode,
                 experiment.out)  # fmt: skip
        with outdir.claim(experiment.out):  # one writer per task folder, as ``h2l experiment --out`` there
            run_experiment(experiment)
    return write_summary(out)


def _percent(successes: int, rollouts: int) -> float:
    return 100.0 * successes / rollouts


def _ours(split: dict[str, Any]) -> str:
    return f"{_percent(split['successes'], split['rollouts']):.1f} ({split['successes']}/{split['rollouts']})"


def _difference(split: dict[str, Any], paper: float | None) -> str:
    if paper is None or not split["rollouts"]:
        return "-"
    return f"{_percent(split['successes'], split['rollouts']) - paper:+.1f}"


def task_lines(entry: PaperTask, folder: Path) -> list[str]:
    """Table II's rows for one task: ours (SR %, successes, TS) beside the paper's and the difference in points."""
    title = f"### {entry.short} ({entry.task}, {entry.mode})"
    if not (folder / EVAL_DIR / "eval.json").exists() or not (folder / PLAN_FILE).exists():
        return [title, "", f"Not evaluated yet (`{folder}`)."]
    _, rows = collect_rows(folder)
    lines = [
        title,
        "",
        f"[report]({folder.name}/{REPORT_FILE}).",
        "",
        "| method | robot traj. | ID SR ours | paper | diff | ID TS ours | paper | OOD SR ours | paper | diff "
        "| OOD TS ours | paper |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        m, cell = row["metrics"], paper_cell(row["key"], row["size"], entry)
        paper = ("-",) * 4 if cell is None else (f"{cell.id_sr:g}", cell.id_ts, f"{cell.ood_sr:g}", cell.ood_ts)
        lines.append(
            f"| {row['method']} | {row['size']} | {_ours(m['id'])} | {paper[0]} "
            f"| {_difference(m['id'], None if cell is None else cell.id_sr)} | {m['id']['task_score']} | {paper[1]} "
            f"| {_ours(m['ood'])} | {paper[2]} | {_difference(m['ood'], None if cell is None else cell.ood_sr)} "
            f"| {m['ood']['task_score']} | {paper[3]} |"
        )
    return [*lines, "", *direction_lines(entry, rows)]


def direction_lines(entry: PaperTask, rows: list[dict[str, Any]]) -> list[str]:
    """Per robot set: does pretraining raise MXT's success here, overall and OOD, and did it in the paper?"""
    by_key = {(r["key"], r["size"]): r["metrics"] for r in rows}
    lines = []
    for size in sorted({r["size"] for r in rows}):
        pretrained, scratch = by_key.get(("mxt-pretrained", size)), by_key.get(("mxt-scratch", size))
        if pretrained is None or scratch is None:
            continue
        ours = _direction(_rates(pretrained), _rates(scratch))
        line = f"- {size} robot trajectories, pretraining vs scratch: overall {ours[0]}, OOD {ours[1]}"
        cells = paper_cell("mxt-pretrained", size, entry), paper_cell("mxt-scratch", size, entry)
        if cells[0] is not None and cells[1] is not None:
            paper = _direction(_paper_rates(cells[0]), _paper_rates(cells[1]))
            line += f" (paper: overall {paper[0]}, OOD {paper[1]}; {'agrees' if ours == paper else 'differs'})"
        lines.append(line + ".")
    return lines


def _rates(metrics: dict[str, Any]) -> tuple[float, float]:
    """``(overall, OOD)`` success rates of one evaluated policy."""
    return pooled_rate([metrics["id"], metrics["ood"]]), pooled_rate([metrics["ood"]])


def _paper_rates(cell: PaperCell) -> tuple[float, float]:
    """``(overall, OOD)`` of a Table II cell: 24 ID and 12 OOD trials."""
    return (24 * cell.id_sr + 12 * cell.ood_sr) / 36, cell.ood_sr


def _direction(pretrained: tuple[float, float], scratch: tuple[float, float]) -> tuple[str, str]:
    """``"higher" | "equal" | "lower"`` of the pretrained rates against the scratch ones, element by element."""
    signs = ["higher" if p > s else "equal" if p == s else "lower" for p, s in zip(pretrained, scratch, strict=True)]
    return signs[0], signs[1]


def write_summary(out: Path) -> Path:
    """``out/table2.md`` from whatever task folders of ``out`` are evaluated; returns its path."""
    lines = [
        "# Table II in simulation: every task of the paper",
        "",
        "Ours: scripted demonstrations in the bundled simulation, each task's own experiment (its `report.md` has "
        "the settings, seeds, per-substep success, learning curves and videos). Paper: Table II of the paper "
        "(real LocoMan, 24 ID and 12 OOD trials). SR in %, successes/rollouts in brackets; TS summed over the "
        "rollouts; diff: our SR minus the paper's, in points. Pretraining's direction compares MXT-Pretrained "
        "with MXT-Scratch on the same robot set.",
        "",
    ]
    for entry in PAPER_TASKS:
        lines += [*task_lines(entry, out / entry.short), ""]
    path = out / SUMMARY_FILE
    atomic.write_text(path, "\n".join(lines))
    return path
