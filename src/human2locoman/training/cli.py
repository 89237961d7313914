"""``h2l train``: presets + overrides -> Trainer. Heavy imports (torch) happen inside the handler."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from human2locoman import outdir
from human2locoman.errors import ConfigError

if TYPE_CHECKING:
    from human2locoman.training.config import TrainConfig

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "train",
        help="train a policy from a preset (scratch, pretrain, finetune, co-train; torchrun for DDP)",
        description="Train a policy. RUN_DIR receives checkpoints/last, checkpoints/best and tensorboard/; "
        "a RUN_DIR that holds a run needs --resume (the same settings, or more steps) or --overwrite.",
    )
    parser.add_argument("--preset", metavar="NAME", help="a preset of configs/presets (see --list-presets)")
    parser.add_argument("--data", nargs="+", metavar="DIR", help="episode folders, of any embodiment")
    parser.add_argument("--out", metavar="RUN_DIR", help="the run folder")
    parser.add_argument("--init", metavar="CHECKPOINT", help="start from this checkpoint's trunk (finetuning)")
    parser.add_argument("--steps", type=int, metavar="N", help="total training steps")
    parser.add_argument("--batch-size", type=int, metavar="B", help="global batch size")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key (YAML value)"
    )
    parser.add_argument("--resume", action="store_true", help="continue from RUN_DIR/checkpoints/last")
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="train again into a RUN_DIR that holds a run; with --resume, continue it with changed settings",
    )
    parser.add_argument("--list-presets", action="store_true", help="list the presets and exit")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=handle)


def _overrides(args: argparse.Namespace) -> list[str]:
    extra = list(args.set)
    if args.steps is not None:
        extra.append(f"steps={args.steps}")
    if args.batch_size is not None:
        extra.append(f"batch_size={args.batch_size}")
    if args.init is not None:
        extra.append(f"init.checkpoint={Path(args.init)}")
    return extra


def handle(args: argparse.Namespace) -> int:
    from human2locoman.training.presets import describe, list_presets

    if args.list_presets:
        names = list_presets()
        width = max(len(n) for n in names)
        sys.stdout.write("".join(f"{name:<{width}}  {describe(name)}\n" for name in names))
        return 0
    missing = [flag for flag, value in (("--data", args.data), ("--out", args.out)) if not value]
    if not args.preset and not args.resume:
        missing.insert(0, "--preset")
    if missing:
        raise ConfigError(f"h2l train needs {', '.join(missing)} (see h2l train --help)")
    from human2locoman.training.distributed import env_context
    from human2locoman.training.trainer import CHECKPOINT_DIR, LAST, Trainer

    finished = () if args.resume else (f"{CHECKPOINT_DIR}/{LAST}",)
    also = "--resume to continue it"
    lock = env_context().is_main  # one lock per run: torchrun's other ranks write nothing
    with outdir.claim(Path(args.out), results=finished, overwrite=args.overwrite, also=also, lock=lock):
        config = _config(args)
        trainer = Trainer(
            config,
            args.data,
            args.out,
            resume=args.resume,
            accept_changes=args.overwrite,
            progress=not args.no_progress,
        )
        result = trainer.fit()
    if result.losses and trainer.context.is_main:
        best = "n/a" if result.best_val_loss is None else f"{result.best_val_loss:.4f}"
        log.info(
            "done: %d steps, last loss %.4f, best val loss %s, run in %s",
            result.steps,
            result.losses[-1],
            best,
            args.out,
        )
    return 0


def _config(args: argparse.Namespace) -> TrainConfig:
    """The preset with the command-line overrides; with --resume and no --preset, the run's own config."""
    from human2locoman.training import checkpoint as ckpt
    from human2locoman.training.config import apply_overrides, train_config
    from human2locoman.training.presets import load_preset
    from human2locoman.training.trainer import CHECKPOINT_DIR, LAST

    if args.preset:
        config = load_preset(args.preset, _overrides(args))
    else:
        meta = ckpt.read_meta(Path(args.out) / CHECKPOINT_DIR / LAST)
        config = train_config(apply_overrides(meta.train_config, _overrides(args)))
    if config.init.checkpoint is not None:
        ckpt.read_meta(config.init.checkpoint)  # a missing or broken --init fails before any data is read
    elif args.preset and "finetune" in args.preset.split("-") and not args.resume:
        log.warning(
            "preset %s finetunes a pretrained trunk but no --init CHECKPOINT was given: training from random weights",
            args.preset,
        )
    return config
