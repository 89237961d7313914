"""Each gesture fires once per pinch, debounced to one per 3 s."""

from __future__ import annotations

import dataclasses

from human2locoman.teleop.gestures import Gesture, GestureConfig, GestureDetector
from human2locoman.teleop.sources.scripted import ScriptedOperator, ScriptedSource


def fired(schedule, seconds: float, config: GestureConfig | None = None) -> list[tuple[float, Gesture]]:
    detector = GestureDetector(config)
    source = ScriptedSource(ScriptedOperator(gestures=schedule), fps=60.0, duration_s=seconds)
    out = []
    for frame in source.frames():
        gesture = detector.update(frame)
        if gesture is not None:
            out.append((frame.time, gesture))
    return out


def test_each_gesture_fires_once_per_pinch() -> None:
    schedule = [(0.5, "index"), (4.0, "middle"), (7.5, "little"), (11.0, "ring")]
    events = fired(schedule, 12.0)
    assert [g for _, g in events] == [Gesture.START, Gesture.RESET_AND_SAVE, Gesture.PAUSE, Gesture.DISCARD]
    for (start, _), (time, _) in zip(schedule, events, strict=True):
        assert start <= time < start + 0.05


def test_pinches_within_the_cooldown_are_ignored() -> None:
    events = fired([(0.5, "index"), (1.5, "middle"), (2.5, "index"), (3.6, "middle")], 4.5)
    assert [g for _, g in events] == [Gesture.START, Gesture.RESET_AND_SAVE]


def test_a_held_pinch_fires_once_even_without_cooldown() -> None:
    operator = ScriptedOperator(gestures=[(0.2, "index")])
    detector = GestureDetector(GestureConfig(cooldown_s=0.0))
    events = [detector.update(operator.frame(0.2 + k / 60.0)) for k in range(14)]
    assert events.count(Gesture.START) == 1


def test_the_right_hand_makes_no_gesture_by_default() -> None:
    detector = GestureDetector(GestureConfig(hand="right"))
    operator = ScriptedOperator(gestures=[(0.0, "index")])
    assert all(detector.update(operator.frame(k / 60.0)) is None for k in range(10))


def test_a_sender_clock_that_jumps_back_does_not_silence_gestures() -> None:
    operator = ScriptedOperator(gestures=[(0.5, "index"), (4.0, "middle")])
    detector = GestureDetector()
    events = []
    for k in range(300):
        t = k / 60.0
        reloaded = t > 2.0  # the page was reloaded at 2 s: its clock restarted near 0 from 1000 s
        frame = dataclasses.replace(operator.frame(t), time=t - 2.0 if reloaded else 1000.0 + t)
        events.append(detector.update(frame))
    assert [e for e in events if e is not None] == [Gesture.START, Gesture.RESET_AND_SAVE]
