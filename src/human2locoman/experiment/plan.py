"""Typed experiment presets: how much data, which methods, which training presets, how many rollouts.

An experiment (the paper's Table II) trains every :class:`Method` on every robot-set size and evaluates
each on in- and out-of-distribution objects. ``smoke`` runs in seconds (tests), ``demo`` is the smallest
complete loop (``h2l demo``; ``demo-smoke`` for its tests), ``quick`` is the CPU recipe
(``docs/cpu-recipe.md``) at each task's robot-set sizes from the paper and a third of its human data, ``full`` is
the paper's sizes for a GPU.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

from human2locoman.contract import MODES
from human2locoman.errors import ConfigError
from human2locoman.experiment.paper import PAPER_TASKS, paper_task

Training = Literal["smoke", "quick", "full"]


def share_percent(share: float) -> int:
    """A share of the human set in whole percent (its name in keys, folders and labels)."""
    return round(100 * share)


def share_episodes(share: float, human_episodes: int) -> int:
    """How many of ``human_episodes`` demonstrations a ``share`` of the set is (at least 2: a training and a
    validation one)."""
    return max(2, round(share * human_episodes))


@dataclass(frozen=True)
class Method:
    """One row group of the table: ``model`` (a policy registry name) from scratch or pretrained on human data;
    ``human_share``: the fraction of the human set its pretraining saw (the data-scaling runs; 1 = all)."""

    model: str
    pretrained: bool = False
    human_share: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 < self.human_share <= 1.0 or (self.human_share < 1.0 and not self.pretrained):
            raise ConfigError(f"method {self.model}: human_share must be in (0, 1], and below 1 only pretrained")

    @property
    def percent(self) -> int:
        """``human_share`` in whole percent."""
        return share_percent(self.human_share)

    @property
    def label(self) -> str:
        names = {"mxt": "MXT", "hit": "HIT", "hpt": "HPT", "mxt_agg": "MXT-Agg"}
        if self.model == "hit":
            return "HIT"
        label = f"{names[self.model]}-{'Pretrained' if self.pretrained else 'Scratch'}"
        return label if self.human_share == 1.0 else f"{label} ({self.percent} % human)"

    @property
    def key(self) -> str:
        """A file-system name: ``hit``, ``mxt-scratch``, ``mxt-pretrained``, ``mxt-pretrained-h25``, ..."""
        if self.model == "hit":
            return "hit"
        key = f"{self.model}-{'pretrained' if self.pretrained else 'scratch'}"
        return key if self.human_share == 1.0 else f"{key}-h{self.percent}"

    @classmethod
    def from_key(cls, key: str) -> Method:
        """The method whose :attr:`key` is ``key``."""
        model, _, kind = key.partition("-")
        kind, _, share = kind.partition("-h")
        if key == "hit":
            return cls("hit")
        return cls(model, pretrained=kind == "pretrained", human_share=int(share) / 100 if share else 1.0)


MAIN_METHODS = (Method("hit"), Method("mxt"), Method("mxt", pretrained=True))
ABLATION_METHODS = (
    Method("hpt"),
    Method("hpt", pretrained=True),
    Method("mxt_agg"),
    Method("mxt_agg", pretrained=True),
)


def plan_runs(
    methods: Sequence[Method], robot_sets: Sequence[int], human_shares: Sequence[float]
) -> list[tuple[Method, int]]:
    """``(method, robot set size)`` of every training run, in the order they are trained and evaluated: every
    method on every set, then each pretrained method again for each of ``human_shares`` on the largest set."""
    main = [(m, n) for n in robot_sets for m in methods]
    return main + [(replace(m, human_share=s), robot_sets[-1]) for m in methods if m.pretrained for s in human_shares]


@dataclass(frozen=True)
class ExperimentPlan:
    """Sizes of one experiment.

    ``robot_sets``: robot trajectories per training set (smaller first; each is the first N of the largest);
    ``training``: the training preset family (``<model>-smoke``, ``<model>-quick`` or the task's paper preset);
    ``train_steps``: None keeps the preset's steps; ``rollouts`` / ``ood_rollouts`` per checkpoint;
    ``max_steps``: control steps per rollout at ``fps``; ``videos``: filmed in-distribution rollouts per
    checkpoint; ``workers``: processes for collection and evaluation; ``lr_scale``: every training preset's
    learning rate times this (the paper's ratios between methods and stages kept; a short run needs a larger
    step than the paper's 60k); ``train_overrides``: ``key=value`` settings of every training run;
    ``pretrain_steps``: steps of the pretraining runs (None: ``train_steps``); ``robot_action_noise``: the
    robot demonstrations' DART noise, metres (``tasks.collect.CommandNoise``; 0 = none); ``replan_every``: the
    rollouts' re-planning interval in steps (None: each checkpoint's own, ``replan_every_of``);
    ``select_rollouts``: each robot-data run keeps a checkpoint every ``checkpoint_every`` steps and the one
    evaluated is the most successful in that many rollouts of the ``select`` split (``evaluation.selection``;
    0: the last checkpoint), or the latest within ``select_margin`` successes of the most successful
    (:func:`human2locoman.evaluation.selection.choose_step`); ``paper_human_fraction``: None keeps
    ``human_episodes``, ``robot_sets`` and ``max_steps`` for every task, a fraction takes a task's robot-set
    sizes from the paper, that fraction of its human trajectories and the task's rollout time limit
    (:data:`.paper.PAPER_TASKS`, :meth:`for_task`);
    ``human_shares``: fractions of the human set on which each pretrained method is pretrained again and
    finetuned on the largest robot set (:attr:`runs`); ``bimanual_steps_scale``: where the plan is sized for a
    bimanual task of the paper, its ``train_steps`` and ``pretrain_steps`` times this (two arms' actions and
    longer episodes: MXT-Scratch on TC-Bi made 3/16 at 2,000 steps and 10/16 at 4,000, docs/cpu-recipe.md);
    ``task_action_noise``: ``(task, metres)`` pairs, the DART noise of a task whose scripted operator keeps too few
    demonstrations under ``robot_action_noise``, where the plan is sized for a task of the paper.
    """

    name: str
    human_episodes: int
    robot_sets: tuple[int, ...]
    training: Training
    methods: tuple[Method, ...] = MAIN_METHODS
    train_steps: int | None = None
    rollouts: int = 24
    ood_rollouts: int = 12
    max_steps: int = 360
    fps: float = 30.0
    videos: int = 1
    workers: int = 1
    full_resolution: bool = False
    lr_scale: float = 1.0
    train_overrides: tuple[str, ...] = ()
    pretrain_steps: int | None = None
    robot_action_noise: float = 0.0
    replan_every: int | None = None
    select_rollouts: int = 0
    select_margin: int = 0
    paper_human_fraction: float | None = None
    human_shares: tuple[float, ...] = ()
    bimanual_steps_scale: int = 1
    task_action_noise: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if self.human_episodes < 2:
            raise ConfigError(f"experiment plan {self.name}: human_episodes must be >= 2 (train + val)")
        if not self.robot_sets or min(self.robot_sets) < 2:
            raise ConfigError(f"experiment plan {self.name}: robot_sets must be sizes >= 2, got {self.robot_sets}")
        if list(self.robot_sets) != sorted(set(self.robot_sets)):
            raise ConfigError(f"experiment plan {self.name}: robot_sets must be increasing, got {self.robot_sets}")
        if self.training not in ("smoke", "quick", "full"):
            raise ConfigError(f"experiment plan {self.name}: training must be smoke, quick or full")
        if not self.methods or len(set(self.methods)) != len(self.methods):
            raise ConfigError(f"experiment plan {self.name}: methods must be non-empty and distinct")
        for method in self.methods:
            if method.model not in ("mxt", "hit", "hpt", "mxt_agg") or (method.model == "hit" and method.pretrained):
                raise ConfigError(f"experiment plan {self.name}: unknown method {method}")
        for name in ("train_steps", "pretrain_steps", "replan_every"):
            steps = getattr(self, name)
            if steps is not None and steps < 1:
                raise ConfigError(f"experiment plan {self.name}: {name} must be >= 1 or None")
        unknown = sorted({t for t, _ in self.task_action_noise} - {entry.task for entry in PAPER_TASKS})
        if unknown:
            raise ConfigError(f"experiment plan {self.name}: task_action_noise names no paper task: {unknown}")
        for noise in (self.robot_action_noise, *(m for _, m in self.task_action_noise)):
            if not 0.0 <= noise <= 0.05:
                raise ConfigError(f"experiment plan {self.name}: action noise must be in [0, 0.05] m, got {noise}")
        if self.rollouts < 0 or self.ood_rollouts < 0 or self.rollouts + self.ood_rollouts == 0:
            raise ConfigError(f"experiment plan {self.name}: rollouts and ood_rollouts must be >= 0, not both 0")
        if self.max_steps < 1 or not self.fps > 0:
            raise ConfigError(f"experiment plan {self.name}: max_steps and fps must be positive")
        if not (self.lr_scale > 0 and self.lr_scale < float("inf")):
            raise ConfigError(f"experiment plan {self.name}: lr_scale must be a positive number, got {self.lr_scale}")
        if any("=" not in item for item in self.train_overrides):
            raise ConfigError(
                f"experiment plan {self.name}: train_overrides must be key=value, got {self.train_overrides}"
            )
        if self.select_rollouts < 0 or self.select_margin < 0:
            raise ConfigError(f"experiment plan {self.name}: select_rollouts and select_margin must be >= 0")
        if self.bimanual_steps_scale < 1:
            raise ConfigError(f"experiment plan {self.name}: bimanual_steps_scale must be >= 1")
        if self.videos < 0 or self.workers < 1:
            raise ConfigError(f"experiment plan {self.name}: videos must be >= 0 and workers >= 1")
        shares = self.human_shares
        if shares and (list(shares) != sorted(set(shares)) or not 0.0 < shares[0] <= shares[-1] < 1.0):
            raise ConfigError(f"experiment plan {self.name}: human_shares must be increasing in (0, 1), got {shares}")
        if shares and not self.needs_human:
            raise ConfigError(f"experiment plan {self.name}: human_shares need a pretrained method")
        fraction = self.paper_human_fraction
        if fraction is not None and not 0.0 < fraction <= 1.0:
            raise ConfigError(f"experiment plan {self.name}: paper_human_fraction must be in (0, 1], got {fraction}")

    def for_task(self, task: str, mode: str) -> ExperimentPlan:
        """The plan sized for ``task`` in ``mode``: the paper's robot sets, a ``paper_human_fraction`` of its human
        trajectories, the task's rollout time limit, its ``task_action_noise`` and, for two arms,
        ``bimanual_steps_scale`` times the training steps where the plan says so; a pair the paper did not run keeps
        this plan's sizes. The sized plan holds the values applied (scale 1, no per-task noise), so its
        ``plan.json`` reads as run and sizing it again changes nothing; a plan of fixed sizes is returned as is."""
        data = paper_task(task, mode)
        if self.paper_human_fraction is None:
            return self
        if data is None:
            return replace(self, bimanual_steps_scale=1, task_action_noise=())
        human = share_episodes(self.paper_human_fraction, data.human_episodes)
        scale = self.bimanual_steps_scale if mode == "bimanual" else 1
        train, pretrain = (None if n is None else n * scale for n in (self.train_steps, self.pretrain_steps))
        noise = dict(self.task_action_noise).get(task, self.robot_action_noise)
        return replace(
            self, human_episodes=human, robot_sets=data.robot_sets, max_steps=round(data.rollout_s * self.fps),
            train_steps=train, pretrain_steps=pretrain, robot_action_noise=noise, bimanual_steps_scale=1,
            task_action_noise=(),
        )  # fmt: skip

    @property
    def needs_human(self) -> bool:
        return any(m.pretrained for m in self.methods)

    @property
    def runs(self) -> list[tuple[Method, int]]:
        """Every training run (:func:`plan_runs`); those of a share below 1 are the paper's data-scaling figure."""
        return plan_runs(self.methods, self.robot_sets, self.human_shares)

    def with_ablation(self) -> ExperimentPlan:
        """The plan plus HPT and MXT-Agg, each from scratch and pretrained (the paper's ablation)."""
        extra = tuple(m for m in ABLATION_METHODS if m not in self.methods)
        return replace(self, methods=self.methods + extra)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "human_episodes": self.human_episodes,
            "robot_sets": list(self.robot_sets),
            "training": self.training,
            "methods": [m.key for m in self.methods],
            "train_steps": self.train_steps,
            "rollouts": self.rollouts,
            "ood_rollouts": self.ood_rollouts,
            "max_steps": self.max_steps,
            "fps": self.fps,
            "videos": self.videos,
            "workers": self.workers,
            "full_resolution": self.full_resolution,
            "lr_scale": self.lr_scale,
            "train_overrides": list(self.train_overrides),
            "pretrain_steps": self.pretrain_steps,
            "robot_action_noise": self.robot_action_noise,
            "replan_every": self.replan_every,
            "select_rollouts": self.select_rollouts,
            "select_margin": self.select_margin,
            "paper_human_fraction": self.paper_human_fraction,
            "human_shares": list(self.human_shares),
            "bimanual_steps_scale": self.bimanual_steps_scale,
            "task_action_noise": dict(self.task_action_noise),
        }


PLANS = {
    "smoke": ExperimentPlan(
        "smoke", human_episodes=2, robot_sets=(2, 3), training="smoke", train_steps=2, rollouts=1, ood_rollouts=1,
        max_steps=12, videos=1, select_rollouts=1,
    ),
    "demo": ExperimentPlan(
        "demo", human_episodes=40, robot_sets=(40,), training="quick", methods=(Method("mxt", pretrained=True),),
        train_steps=2000, pretrain_steps=500, rollouts=8, ood_rollouts=4, max_steps=360, videos=1, workers=2,
        lr_scale=6.0, robot_action_noise=0.01, select_rollouts=8, select_margin=1,
    ),
    "demo-smoke": ExperimentPlan(
        "demo-smoke", human_episodes=2, robot_sets=(2,), training="smoke", methods=(Method("mxt", pretrained=True),),
        train_steps=2, pretrain_steps=2, rollouts=1, ood_rollouts=1, max_steps=12, videos=1, select_rollouts=1,
    ),
    "quick": ExperimentPlan(
        "quick", human_episodes=100, robot_sets=(20, 40), training="quick", train_steps=2000, rollouts=24,
        ood_rollouts=12, max_steps=360, videos=2, workers=2, lr_scale=6.0, robot_action_noise=0.01,
        select_rollouts=8, select_margin=1, paper_human_fraction=1 / 3, bimanual_steps_scale=2,
        task_action_noise=(("scooping", 0.005), ("pouring", 0.005)),
    ),
    "full": ExperimentPlan(
        "full", human_episodes=300, robot_sets=(20, 40), training="full", rollouts=24, ood_rollouts=12,
        max_steps=600, fps=60.0, videos=3, workers=8, full_resolution=True, paper_human_fraction=1.0,
    ),
}  # fmt: skip


def get_plan(name: str, *, task: str | None = None, mode: str | None = None, ablation: bool = False) -> ExperimentPlan:
    """The preset ``name`` (a key of ``PLANS``), sized for ``task`` in ``mode`` when both are given
    (:meth:`ExperimentPlan.for_task`), with the ablation methods if asked."""
    if name not in PLANS:
        raise ConfigError(f"--preset must be one of {', '.join(PLANS)}, got {name!r}")
    plan = PLANS[name]
    if task is not None and mode is not None:
        plan = plan.for_task(task, mode)
    return plan.with_ablation() if ablation else plan


def check_mode(mode: str) -> str:
    if mode not in MODES:
        raise ConfigError(f"--mode must be one of {', '.join(MODES)}, got {mode!r}")
    return mode
