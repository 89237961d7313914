"""The paper's experiment as data: its six tasks, their data (Table I and Table II's footnote) and the results of
Table II (real robot, 24 ID and 12 OOD trials per cell), to size our plans and to stand beside our figures."""

from __future__ import annotations

from dataclasses import dataclass

from human2locoman.contract import Mode


@dataclass(frozen=True)
class PaperTask:
    """One of the paper's tasks: its short name (``TC-Uni``), our task and mode, its human trajectories, its
    smaller and larger robot training sets, and our rollouts' time limit ``rollout_s`` (s): about 1.25 times our
    longest scripted LocoMan demonstration of it (``benchmarks/RESULTS.md``, "Scripted demonstrators")."""

    short: str
    task: str
    mode: Mode
    human_episodes: int
    robot_sets: tuple[int, int]
    rollout_s: float


PAPER_TASKS = (
    PaperTask("TC-Uni", "toy_collection", "unimanual-right", 300, (20, 40), 12.0),
    PaperTask("TC-Bi", "toy_collection", "bimanual", 315, (30, 60), 12.0),
    PaperTask("SO-Uni", "shoe_rack", "unimanual-right", 240, (40, 80), 50.0),
    PaperTask("SO-Bi", "shoe_rack", "bimanual", 200, (40, 80), 26.0),
    PaperTask("Scoop-Uni", "scooping", "unimanual-right", 340, (30, 60), 22.0),
    PaperTask("Pour-Bi", "pouring", "bimanual", 210, (30, 60), 30.0),
)
"""Table II's column order. The paper's unimanual tasks use the right hand; either hand takes their sizes."""


def paper_task(task: str, mode: str) -> PaperTask | None:
    """The paper's task for ``task`` in ``mode`` (either hand of a unimanual mode); None for a pair it did not run."""
    bimanual = mode == "bimanual"
    for entry in PAPER_TASKS:
        if entry.task == task and (entry.mode == "bimanual") == bimanual:
            return entry
    return None


@dataclass(frozen=True)
class PaperCell:
    """One method on one robot set of one task in Table II: success rate (%) and task score (summed over the
    trials), in (ID, 24 trials) and out of distribution (OOD, 12 trials)."""

    id_sr: float
    id_ts: int
    ood_sr: float
    ood_ts: int


def _cells(*values: float) -> dict[str, PaperCell]:
    """Table II's 24 numbers of one row (SR, TS, SR, TS per task, in :data:`PAPER_TASKS` order) by short name."""
    rows = [values[i : i + 4] for i in range(0, len(values), 4)]
    cells = [PaperCell(float(a), int(b), float(c), int(d)) for a, b, c, d in rows]
    return {t.short: cell for t, cell in zip(PAPER_TASKS, cells, strict=True)}


PAPER_TABLE_II: dict[tuple[str, str], dict[str, PaperCell]] = {
    ("hit", "smaller"): _cells(54.2, 42, 41.6, 15, 45.8, 37, 41.6, 16, 87.5, 112, 75.0, 50,
                               66.7, 52, 25.0, 14, 58.3, 96, 16.7, 30, 58.3, 62, 16.7, 17),
    ("hit", "larger"): _cells(79.2, 57, 58.3, 23, 58.3, 47, 58.3, 21, 79.2, 107, 83.3, 52,
                              83.3, 63, 33.3, 15, 66.7, 106, 33.3, 34, 70.8, 72, 8.33, 7),
    ("mxt-scratch", "smaller"): _cells(70.8, 56, 33.3, 20, 66.7, 54, 41.7, 15, 87.5, 109, 16.7, 10,
                                       66.7, 52, 33.3, 14, 62.5, 105, 16.7, 30, 75.0, 75, 33.3, 24),
    ("mxt-scratch", "larger"): _cells(87.5, 67, 83.3, 31, 70.8, 53, 41.7, 16, 83.3, 107, 50.0, 37,
                                      75.0, 60, 58.3, 23, 62.5, 98, 41.7, 38, 79.2, 76, 33.3, 22),
    ("mxt-pretrained", "smaller"): _cells(91.7, 66, 83.3, 30, 83.3, 62, 83.3, 31, 83.3, 103, 75.0, 47,
                                          79.2, 61, 58.3, 24, 87.5, 129, 25.0, 35, 83.3, 83, 58.3, 33),
    ("mxt-pretrained", "larger"): _cells(95.8, 67, 91.7, 34, 91.7, 67, 100, 36, 95.8, 116, 83.3, 52,
                                         83.3, 63, 75.0, 29, 87.5, 129, 66.7, 52, 91.7, 88, 83.3, 42),
}  # fmt: skip
"""``(method key, "smaller" | "larger")`` -> ``{task short name: PaperCell}``: the paper's Table II."""


def paper_cell(method: str, size: int, entry: PaperTask) -> PaperCell | None:
    """The paper's figures for ``method`` (a method key) trained on ``size`` robot trajectories of ``entry``; None
    where the paper has none (another size, or a method not in Table II)."""
    if size not in entry.robot_sets:
        return None
    row = PAPER_TABLE_II.get((method, "smaller" if size == entry.robot_sets[0] else "larger"))
    return None if row is None else row[entry.short]
