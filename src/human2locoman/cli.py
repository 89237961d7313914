"""The ``h2l`` command. Thin: it parses arguments and calls into the package.

Each area registers its own subcommands from its ``cli.py`` (``register(subparsers)``); those modules
import heavy dependencies (torch, mujoco) inside their handlers so that ``h2l --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from human2locoman import __version__
from human2locoman.errors import UserError

COMMAND_MODULES = (
    "human2locoman.data.cli",
    "human2locoman.training.cli",
    "human2locoman.sim.cli",
    "human2locoman.teleop.cli",
    "human2locoman.tasks.cli",
    "human2locoman.deploy.cli",
    "human2locoman.evaluation.cli",
    "human2locoman.experiment.cli",
    "human2locoman.demo",
)

QUIET_LOGGERS = ("OpenGL", "matplotlib", "PIL")
"""Libraries that log routine details at INFO; only their warnings reach the user."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="h2l", description="Human2LocoMan: collect, train, deploy, evaluate.")
    parser.add_argument("--version", action="version", version=f"h2l {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name is None or not (name == exc.name or name.startswith(exc.name + ".")):
                raise
            continue
        module.register(subparsers)
    return parser


def default_rendering() -> None:
    """Without a display, MuJoCo renders offscreen through EGL (its default, GLFW, needs a window system).
    Runs before any command imports mujoco; an explicit ``MUJOCO_GL`` always wins."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("MUJOCO_GL", "egl")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    default_rendering()
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(message)s")
    for chatty in QUIET_LOGGERS:
        logging.getLogger(chatty).setLevel(logging.WARNING)
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        sys.stderr.write(f"h2l: error: {exc}\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("h2l: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
