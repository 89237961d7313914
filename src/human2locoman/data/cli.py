"""``h2l data check|info|synth``: validate, describe and generate episode files."""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path
from typing import Any

from human2locoman.errors import ConfigError


def register(subparsers: Any) -> None:
    """Add the ``data`` command and its actions."""
    data = subparsers.add_parser("data", help="check, describe and generate episode files")
    actions = data.add_subparsers(dest="data_command", metavar="ACTION", required=True)

    check = actions.add_parser("check", help="validate episode files: one line per problem, exit 0 only when clean")
    check.add_argument("paths", nargs="+", type=Path, metavar="DIR|FILE")
    check.set_defaults(func=check_command)

    info = actions.add_parser("info", help="episodes, frames, duration, embodiments, modes and image sizes")
    info.add_argument("paths", nargs="+", type=Path, metavar="DIR|FILE")
    info.set_defaults(func=info_command)

    synth = actions.add_parser("synth", help="write synthetic episodes (smooth random motion, simple images)")
    synth.add_argument("directory", type=Path, metavar="DIR")
    synth.add_argument("--embodiment", required=True, help="registry name, e.g. locoman_unimanual_right")
    synth.add_argument("--episodes", type=int, default=4, help="number of episodes (default: %(default)s)")
    synth.add_argument("--length", type=int, default=60, help="frames per episode (default: %(default)s)")
    synth.add_argument(
        "--image-size", type=image_size, default=(48, 128), metavar="HxW", help="main view; wrist is H x W/2 (48x128)"
    )
    synth.add_argument("--fps", type=float, default=60.0, help="frame rate (default: %(default)s)")
    synth.add_argument("--seed", type=int, default=0, help="episode seeds derive from it (default: %(default)s)")
    synth.add_argument("--raw", action="store_true", help="store raw frames instead of JPEG")
    synth.set_defaults(func=synth_command)


def image_size(text: str) -> tuple[int, int]:
    """``"48x128"`` -> ``(48, 128)``."""
    height, sep, width = text.lower().partition("x")
    if not sep or not height.isdigit() or not width.isdigit():
        raise argparse.ArgumentTypeError(f"expected HxW such as 48x128, got '{text}'")
    return int(height), int(width)


def check_command(args: argparse.Namespace) -> int:
    from human2locoman.data.episode import list_episodes
    from human2locoman.data.validate import check_path

    episodes, problems = 0, 0
    for path in args.paths:
        episodes += len(list_episodes(path))
        for problem in check_path(path):
            sys.stdout.write(f"{problem}\n")
            problems += 1
    sys.stdout.write(f"{episodes} episode{_plural(episodes)}, {problems} problem{_plural(problems)}\n")
    return 1 if problems else 0


def info_command(args: argparse.Namespace) -> int:
    from human2locoman.data.validate import summarize

    summaries = [summarize(path) for path in args.paths]
    for s in summaries:
        fps = ", ".join(f"{rate:g}" for rate in sorted(s.fps))
        lines = [
            f"{s.path}",
            f"  episodes:    {s.episodes}",
            f"  frames:      {s.frames}",
            f"  duration:    {s.duration_s:.1f} s at {fps} fps",
            f"  embodiments: {_tally(s.embodiments)}",
            f"  modes:       {_tally(s.modes)}",
            f"  images:      {'; '.join(f'{view} {_tally(sizes)}' for view, sizes in s.image_sizes.items()) or 'none'}",
            f"  compressed:  {_tally(Counter({('yes' if k else 'no'): n for k, n in s.compressed.items()}))}",
        ]
        sys.stdout.write("\n".join(lines) + "\n")
    if len(summaries) > 1:
        episodes = sum(s.episodes for s in summaries)
        frames = sum(s.frames for s in summaries)
        seconds = sum(s.duration_s for s in summaries)
        sys.stdout.write(f"total: {episodes} episodes, {frames} frames, {seconds:.1f} s\n")
    return 0


def synth_command(args: argparse.Namespace) -> int:
    from human2locoman.data.synthetic import write_dataset

    if args.episodes < 1 or args.length < 1:
        raise ConfigError("--episodes and --length must be >= 1")
    paths = write_dataset(
        args.directory,
        args.embodiment,
        args.episodes,
        args.length,
        image_size=args.image_size,
        fps=args.fps,
        seed=args.seed,
        compress=not args.raw,
    )
    sys.stdout.write(f"wrote {len(paths)} {args.embodiment} episodes to {args.directory}\n")
    return 0


def _tally(counts: Counter[Any]) -> str:
    """``"a (3), b (1)"``; a single value without its count."""
    if len(counts) == 1:
        return str(next(iter(counts)))
    return ", ".join(f"{value} ({n})" for value, n in counts.most_common())


def _plural(n: int) -> str:
    return "" if n == 1 else "s"
