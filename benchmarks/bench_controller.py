"""Controller benchmark: WBC solve time per tick and physics steps/s with the controller in the loop.

Runs LocoMan in unimanual-right with a command changed at 30 Hz (torso pitch/yaw sine, gripper), for the
controller at 400, 200 and 100 Hz (decimation 1, 2, 4; the servos' PD always at 400 Hz), compares with
bare ``mj_step`` on the same model, and times the scripted stance -> bimanual -> stance round trip. Prints a
markdown section for benchmarks/RESULTS.md.
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time

import mujoco
import numpy as np

from human2locoman.control.config import ControllerConfig, RobotConfig
from human2locoman.sim.robot import SCENE_XML, LocoManRobot

SECONDS = 3.0
RUNS = 3
FRAME_STEPS = 13


def _timed(function, sink: list[float]):  # type: ignore[no-untyped-def]
    def wrapper(*args, **kwargs):  # type: ignore[no-untyped-def]
        start = time.perf_counter()
        out = function(*args, **kwargs)
        sink.append(time.perf_counter() - start)
        return out

    return wrapper


def run_controller(decimation: int) -> dict[str, float]:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data, RobotConfig(controller=ControllerConfig(decimation=decimation)))
    robot.reset("unimanual-right")
    solve: list[float] = []
    check: list[float] = []
    robot.controller.compute = _timed(robot.controller.compute, solve)  # type: ignore[method-assign]
    robot.safety.check = _timed(robot.safety.check, check)  # type: ignore[method-assign]
    base = robot.default_command()
    steps = round(SECONDS / model.opt.timestep)
    start = time.perf_counter()
    for i in range(steps):
        if i % FRAME_STEPS == 0:
            t = i * model.opt.timestep
            command = base.copy()
            command[4] += 0.1 * np.sin(2.0 * t)
            command[5] += 0.15 * np.sin(1.3 * t)
            command[18] = 0.5 + 0.4 * np.sin(3.0 * t)
            robot.set_target(command)
        robot.step()
    wall = time.perf_counter() - start
    return {
        "steps_per_s": steps / wall,
        "solve_median_ms": 1e3 * statistics.median(solve),
        "solve_p99_ms": 1e3 * float(np.percentile(solve, 99)),
        "check_median_ms": 1e3 * statistics.median(check),
        "body_error_deg": float(np.degrees(robot.state().body_error[1])),
    }


def run_bare() -> float:
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("unimanual-right")
    steps = round(SECONDS / model.opt.timestep)
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - start)


def run_transitions() -> list[tuple[str, float, float]]:
    """(name, simulated seconds, wall seconds) of the scripted stance -> bimanual -> stance round trip."""
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    robot = LocoManRobot(model, data)
    robot.reset("stance")
    out = []
    for start, goal in (("stance", "bimanual"), ("bimanual", "stance")):
        robot.transition(goal)
        steps, begin = 0, time.perf_counter()
        while robot.in_transition:
            robot.step()
            steps += 1
        out.append((f"{start} -> {goal}", steps * model.opt.timestep, time.perf_counter() - begin))
    return out


def main() -> None:
    lines = [
        "## Controller",
        "",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs (shared), "
        f"Python {sys.version.split()[0]}, MuJoCo {mujoco.__version__}, load average (1 min) {os.getloadavg()[0]:.1f} "
        "at start.",
        "Command: `.venv/bin/python benchmarks/bench_controller.py` "
        f"(unimanual-right, {SECONDS:.0f} s simulated, command changed at 30 Hz, median of {RUNS} runs).",
        "",
        "| controller rate | WBC solve median (ms) | WBC solve p99 (ms) | safety check median (ms) "
        "| physics steps/s with controller | env steps/s equivalent (13.3 steps each) |",
        "|---|---|---|---|---|---|",
    ]
    for decimation in (1, 2, 4):
        runs = [run_controller(decimation) for _ in range(RUNS)]
        med = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
        lines.append(
            f"| {400 // decimation} Hz | {med['solve_median_ms']:.3f} | {med['solve_p99_ms']:.3f} "
            f"| {med['check_median_ms']:.2f} | {med['steps_per_s']:.0f} | {med['steps_per_s'] / 13.33:.0f} |"
        )
    bare = statistics.median(run_bare() for _ in range(RUNS))
    trips = [run_transitions() for _ in range(RUNS)]
    lines += [
        "",
        f"Bare `mj_step` on the same model (no controller): {bare:.0f} steps/s.",
        "",
        "| scripted transition (100 Hz controller) | simulated s | wall s (median) |",
        "|---|---|---|",
    ]
    for k, (name, simulated, _) in enumerate(trips[0]):
        lines.append(f"| {name} | {simulated:.1f} | {statistics.median(t[k][2] for t in trips):.2f} |")
    lines += ["", f"Load average (1 min) at the end: {os.getloadavg()[0]:.1f}.", ""]
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
