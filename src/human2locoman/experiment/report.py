"""The experiment's report, from the files of a finished run only (``plan.json``, ``runs/*/result.json``,
``eval/eval.json``): ``report.md`` in the layout of the paper's Table II (rows = method x robot-set size,
columns = SR / TS in- and out-of-distribution), the pretraining verdict, and the plots of Figures 6-8:
per-substep success (``eval/substeps.png``, from ``evaluation``), validation-loss curves
(``validation_loss.png``), best validation loss against robot-set size (``best_validation_loss.png``) and,
where checkpoints were chosen by rollouts (``runs/*/selection.json``), success against training steps
(``learning_curve.png``), and with data-scaling runs (``human_shares``) success against the share of the human set
(``human_scaling.png``)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from human2locoman import atomic
from human2locoman.errors import DataError
from human2locoman.evaluation.metrics import format_rate
from human2locoman.evaluation.selection import read_selection
from human2locoman.experiment.layout import EVAL_DIR, PLAN_FILE, RESULT_FILE, read_stage_log
from human2locoman.experiment.plan import Method, plan_runs, share_episodes

REPORT_FILE = "report.md"
CURVES_FILE = "validation_loss.png"
BEST_FILE = "best_validation_loss.png"
LEARNING_FILE = "learning_curve.png"
SCALING_FILE = "human_scaling.png"


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise DataError(path, "missing; run the experiment's earlier stages first") from None
    except json.JSONDecodeError as exc:
        raise DataError(path, f"not JSON ({exc.msg}, line {exc.lineno})") from None


def _rate(split: dict[str, Any]) -> str:
    return format_rate(split["successes"], split["rollouts"])


def _score(split: dict[str, Any]) -> str:
    return f"{split['task_score']}/{split['max_task_score']}" if split["rollouts"] else "-"


def pooled_rate(splits: list[dict[str, Any]]) -> float:
    """The success rate of ``splits`` (metrics of one or more splits) pooled: successes over rollouts, 0 for none."""
    rollouts = sum(s["rollouts"] for s in splits)
    return sum(s["successes"] for s in splits) / rollouts if rollouts else 0.0


def planned_runs(plan: dict[str, Any]) -> list[tuple[str, int]]:
    """``(method key, robot-set size)`` of every run of a ``plan.json`` plan, in :func:`.plan.plan_runs` order."""
    methods = [Method.from_key(key) for key in plan["methods"]]
    return [(m.key, size) for m, size in plan_runs(methods, plan["robot_sets"], plan.get("human_shares", []))]


def collect_rows(out: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The experiment's settings and one row per (method, robot-set size): metrics, best val loss, curve."""
    setup = _read_json(out / PLAN_FILE)
    evaluation = {c["label"]: c for c in _read_json(out / EVAL_DIR / "eval.json")["checkpoints"]}
    rows = []
    for key, size in planned_runs(setup["plan"]):
        label = f"{key}-{size}"
        if label not in evaluation:
            raise DataError(out / EVAL_DIR / "eval.json", f"no evaluation of {label}", key="checkpoints")
        result = _read_json(out / "runs" / label / RESULT_FILE)
        method = Method.from_key(key)
        rows.append({
            "method": method.label, "key": key, "size": size, "human_share": method.human_share,
            "metrics": evaluation[label]["metrics"], "best_val_loss": result["best_val_loss"],
            "curve": {int(step): loss for step, loss in result["val_losses"].items()},
            "selection": read_selection(out / "runs" / label),
        })  # fmt: skip
    return setup, rows


def verdict(rows: list[dict[str, Any]], pretrained: str, scratch: str) -> list[str]:
    """One line per robot-set size: does ``pretrained`` beat ``scratch`` in SR overall and out of distribution?"""
    lines = []
    by_key = {(r["key"], r["size"]): r for r in rows}
    for size in sorted({r["size"] for r in rows}):
        if (pretrained, size) not in by_key or (scratch, size) not in by_key:
            continue
        p, s = by_key[(pretrained, size)]["metrics"], by_key[(scratch, size)]["metrics"]
        overall = (pooled_rate([p["id"], p["ood"]]), pooled_rate([s["id"], s["ood"]]))
        ood = (p["ood"]["success_rate"], s["ood"]["success_rate"])
        line = (
            f"- {size} robot trajectories: SR overall {100 * overall[0]:.0f}% vs {100 * overall[1]:.0f}% "
            f"({_compare(*overall)}), OOD {100 * ood[0]:.0f}% vs {100 * ood[1]:.0f}% ({_compare(*ood)})"
        )
        mine, theirs = by_key[(pretrained, size)].get("best_val_loss"), by_key[(scratch, size)].get("best_val_loss")
        if mine is not None and theirs is not None:
            lower = "pretraining lower" if mine < theirs else "equal" if mine == theirs else "scratch lower"
            line += f"; best robot validation loss {mine:.4f} vs {theirs:.4f} ({lower})"
        lines.append(line + ".")
    return lines


def _compare(pretrained: float, scratch: float) -> str:
    return "pretraining higher" if pretrained > scratch else "equal" if pretrained == scratch else "scratch higher"


def plot_validation(rows: list[dict[str, Any]], curves: Path, best: Path) -> None:
    """Validation-loss curves per robot-set size (Fig. 7) and the best loss against set size (Fig. 8)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({r["size"] for r in rows})
    figure, axes = plt.subplots(1, len(sizes), figsize=(4.5 * len(sizes), 3.4), squeeze=False)
    for ax, size in zip(axes[0], sizes, strict=True):
        for row in (r for r in rows if r["size"] == size and r["curve"]):
            steps = sorted(row["curve"])
            ax.plot(steps, [row["curve"][s] for s in steps], marker="o", label=row["method"])
        ax.set_title(f"{size} robot trajectories")
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("validation loss")
    axes[0][-1].legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(curves, dpi=100)
    plt.close(figure)

    figure, ax = plt.subplots(figsize=(4.8, 3.4))
    for method in dict.fromkeys(r["method"] for r in rows):
        points = [(r["size"], r["best_val_loss"]) for r in rows if r["method"] == method and r["best_val_loss"]]
        if points:
            ax.plot(*zip(*points, strict=True), marker="o", label=method)
    ax.set_xticks(sizes)
    ax.set_xlabel("robot trajectories")
    ax.set_ylabel("best validation loss")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(best, dpi=100)
    plt.close(figure)


def plot_learning(rows: list[dict[str, Any]], path: Path) -> None:
    """Success on the ``select`` rollouts against training steps, per robot-set size (rows with a selection)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({r["size"] for r in rows})
    figure, axes = plt.subplots(1, len(sizes), figsize=(4.5 * len(sizes), 3.4), squeeze=False)
    for ax, size in zip(axes[0], sizes, strict=True):
        for row in (r for r in rows if r["size"] == size and r["selection"] is not None):
            selection = row["selection"]
            steps = sorted(selection.successes)
            rates = [100 * selection.successes[s] / selection.rollouts for s in steps]
            ax.plot(steps, rates, marker="o", label=row["method"])
        ax.set_title(f"{size} robot trajectories")
        ax.set_xlabel("step")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success on the selection rollouts (%)")
    axes[0][-1].legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def learning_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The report's learning-curve section: successes by step of every run chosen by rollouts."""
    chosen = [r for r in rows if r["selection"] is not None]
    if not chosen:
        return []
    first = chosen[0]["selection"]
    lines = [
        "",
        "## Learning curve and checkpoint choice",
        "",
        f"Each run kept a checkpoint every few steps; each was rolled out {first.rollouts} times on the `select` "
        f"split (in distribution, base seed {first.seed}, seeds disjoint from the evaluation's), and the latest "
        f"within {first.margin} success(es) of the most successful is the one evaluated above.",
        "",
        "| method | robot trajectories | successes by step | chosen step |",
        "|---|---|---|---|",
    ]
    for row in chosen:
        selection = row["selection"]
        steps = ", ".join(f"{s}: {selection.successes[s]}/{selection.rollouts}" for s in sorted(selection.successes))
        lines.append(f"| {row['method']} | {row['size']} | {steps} | {selection.step} |")
    return [*lines, "", f"![learning curve]({LEARNING_FILE})"]


def scaling_points(rows: list[dict[str, Any]]) -> dict[str, list[tuple[int, dict[str, Any]]]]:
    """Per pretrained method with data-scaling runs: ``[(percent of the human set, metrics)]`` on the largest robot
    set, from 0 % (the same model from scratch, where the plan has it) to 100 % (the full pretraining)."""
    largest = max(r["size"] for r in rows)
    on_largest = {r["key"]: r for r in rows if r["size"] == largest}
    points: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    for row in on_largest.values():
        method = Method.from_key(row["key"])
        if not method.pretrained or method.human_share == 1.0:
            continue
        full = replace(method, human_share=1.0)
        if full.label not in points:
            scratch = on_largest.get(replace(full, pretrained=False).key)
            points[full.label] = [(0, scratch["metrics"])] if scratch else []
            points[full.label].append((100, on_largest[full.key]["metrics"]))
        points[full.label].append((method.percent, row["metrics"]))
    return {label: sorted(found, key=lambda p: p[0]) for label, found in points.items()}


def scaling_lines(setup: dict[str, Any], rows: list[dict[str, Any]]) -> list[str]:
    """The report's data-scaling section (the paper's human-data figure), empty without scaling runs."""
    points = scaling_points(rows)
    if not points:
        return []
    human = setup["plan"]["human_episodes"]
    lines = [
        "",
        "## Human data: success against the share of the human set used for pretraining",
        "",
        f"Each pretraining saw the first share of the {human} human demonstrations; each policy was then finetuned on "
        f"the largest robot set ({max(r['size'] for r in rows)} trajectories). 0 % is the model from scratch.",
        "",
        "| method | human data | human demonstrations | ID SR | OOD SR |",
        "|---|---|---|---|---|",
    ]
    for label, found in points.items():
        for percent, metrics in found:
            count = 0 if percent == 0 else share_episodes(percent / 100, human)
            lines.append(f"| {label} | {percent} % | {count} | {_rate(metrics['id'])} | {_rate(metrics['ood'])} |")
    return [*lines, "", f"![human data scaling]({SCALING_FILE})"]


def plot_scaling(rows: list[dict[str, Any]], path: Path) -> None:
    """ID and OOD success against the share of the human set, per pretrained method (rows with scaling runs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, ax = plt.subplots(figsize=(4.8, 3.4))
    for label, found in scaling_points(rows).items():
        percents = [p for p, _ in found]
        for split, style in (("id", "-o"), ("ood", "--s")):
            rates = [100 * pooled_rate([m[split]]) for _, m in found]
            ax.plot(percents, rates, style, label=f"{label} {split.upper()}")
    ax.set_xlabel("human data used for pretraining (%)")
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def stage_seconds(out: Path) -> dict[str, float]:
    """``{stage: seconds}`` of the last run of each stage that ran (``stages.jsonl``), in order."""
    return {e["stage"]: float(e["seconds"]) for e in read_stage_log(out) if e["status"] == "ran"}


def markdown(
    setup: dict[str, Any], rows: list[dict[str, Any]], videos: list[str], seconds: dict[str, float] | None = None
) -> str:
    """The report's text: settings and how to reproduce, Table II, the verdicts, the plots, videos and the
    wall time of each stage (``seconds``)."""
    plan = setup["plan"]
    lines = [
        f"# Experiment: {setup['task']}, {setup['mode']} (preset {plan['name']})",
        "",
        f"Scripted demonstrations in the bundled simulation: {plan['human_episodes']} human, robot sets of "
        f"{', '.join(map(str, plan['robot_sets']))} trajectories (nested: each is the first N of the largest). "
        f"Training presets: `{plan['training']}`"
        + (f", {plan['train_steps']} steps per run" if plan["train_steps"] else "")
        + f". Evaluation: {plan['rollouts']} in-distribution (ID) and {plan['ood_rollouts']} out-of-distribution "
        f"(OOD) rollouts per policy, at most {plan['max_steps']} steps at {plan['fps']:g} Hz, "
        f"base seed {setup['seed']}.",
        "",
        f"Reproduce: `h2l experiment --task {setup['task']} --mode {setup['mode']} --preset {plan['name']} "
        f"--seed {setup['seed']}" + (" --ablation" if any(k.startswith("hpt") for k in plan["methods"]) else "") + "`",
        "",
        "SR: success rate (successes/rollouts). TS: task score summed over rollouts (one point per substep, one "
        "for the whole task) out of its maximum.",
        "",
        "| method | robot trajectories | ID SR | ID TS | OOD SR | OOD TS | best val loss |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        m = row["metrics"]
        loss = "-" if row["best_val_loss"] is None else f"{row['best_val_loss']:.4f}"
        lines.append(
            f"| {row['method']} | {row['size']} | {_rate(m['id'])} | {_score(m['id'])} | {_rate(m['ood'])} "
            f"| {_score(m['ood'])} | {loss} |"
        )
    for model, name in (("mxt", "MXT"), ("hpt", "HPT"), ("mxt_agg", "MXT-Agg")):
        found = verdict(rows, f"{model}-pretrained", f"{model}-scratch")
        if found:
            lines += ["", f"Does pretraining on human data raise {name}'s success over training from scratch?", *found]
    lines += [
        "",
        "## Plots",
        "",
        f"![per-substep success]({EVAL_DIR}/substeps.png)",
        "",
        f"![validation loss]({CURVES_FILE})",
        "",
        f"![best validation loss]({BEST_FILE})",
        "",
        f"Rollout details: [{EVAL_DIR}/summary.md]({EVAL_DIR}/summary.md).",
    ]
    lines += learning_lines(rows)
    lines += scaling_lines(setup, rows)
    if videos:
        lines += ["", "## Videos", "", *(f"- [{v}]({v})" for v in videos)]
    if seconds:
        lines += ["", "## Wall time per stage", "", "| stage | seconds |", "|---|---|"]
        lines += [f"| {stage} | {value:.0f} |" for stage, value in seconds.items() if stage != "report"]
        lines += [f"| total | {sum(v for k, v in seconds.items() if k != 'report'):.0f} |"]
    return "\n".join(lines) + "\n"


def write_report(out: Path) -> Path:
    """Write ``report.md`` and its plots into ``out`` (a finished experiment folder); returns the report."""
    setup, rows = collect_rows(out)
    plot_validation(rows, out / CURVES_FILE, out / BEST_FILE)
    if any(row["selection"] is not None for row in rows):
        plot_learning(rows, out / LEARNING_FILE)
    if scaling_points(rows):
        plot_scaling(rows, out / SCALING_FILE)
    videos = sorted(str(p.relative_to(out)) for p in (out / EVAL_DIR).glob("videos/*.mp4"))
    report = out / REPORT_FILE
    atomic.write_text(report, markdown(setup, rows, videos, stage_seconds(out)))
    return report
