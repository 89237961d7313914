"""Every benchmark with its defaults, one after another (``make bench``); each prints its own section of
benchmarks/RESULTS.md. ``bench_precision.py`` collects its episodes into a temporary folder.

    .venv/bin/python benchmarks/run_all.py [bench_sim bench_teleop ...]
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def arguments(script: Path, scratch: Path) -> list[str]:
    """The arguments a benchmark needs beyond its defaults."""
    return ["--data", str(scratch / "precision")] if script.stem == "bench_precision" else []


def main(names: list[str]) -> int:
    scripts = sorted(HERE.glob("bench_*.py"))
    unknown = sorted(set(names) - {s.stem for s in scripts})
    if unknown:
        sys.stderr.write(f"run_all: unknown benchmark(s) {', '.join(unknown)}\n")
        return 2
    failed = []
    with tempfile.TemporaryDirectory() as scratch:
        for script in scripts:
            if names and script.stem not in names:
                continue
            sys.stdout.write(f"\n== {script.name}\n")
            sys.stdout.flush()
            if subprocess.run([sys.executable, str(script), *arguments(script, Path(scratch))]).returncode:
                failed.append(script.name)
    if failed:
        sys.stderr.write(f"run_all: failed: {', '.join(failed)}\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
