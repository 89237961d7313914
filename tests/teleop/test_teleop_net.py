"""Network safety: local binds by default, tokens for the rest, and every bad message counted and dropped."""

from __future__ import annotations

import json
import logging
import time

import cv2
import numpy as np
import pytest
import zmq

from human2locoman.embodiments import get_embodiment
from human2locoman.errors import ConfigError
from human2locoman.teleop.loop import LoopConfig, TeleopLoop
from human2locoman.teleop.mapping import RobotMapper
from human2locoman.teleop.net import (
    CLOCK_JUMP_S,
    REPORT_EVERY_S,
    RESYNC_S,
    ListenerConfig,
    MessageGate,
    MessageStats,
    is_local_host,
)
from human2locoman.teleop.robots import KinematicRobot
from human2locoman.teleop.sources.avp import (
    AVPSource,
    FakeVisionPro,
    HandUpdate,
    frame_to_hand_update,
    hand_update_to_frame,
)
from human2locoman.teleop.sources.base import HandHold
from human2locoman.teleop.sources.scripted import ScriptedSource, SwayOperator
from human2locoman.teleop.sources.vuer import ViewPublisher, VuerListener, VuerSource
from human2locoman.teleop.xr import zup_points_to_yup, zup_pose_to_yup


def test_listeners_bind_locally_unless_told_and_need_a_token_elsewhere() -> None:
    assert ListenerConfig(port=1).host == "127.0.0.1"
    assert is_local_host("localhost") and is_local_host("::1") and not is_local_host("10.0.0.2")
    with pytest.raises(ConfigError, match=r"10\.0\.0\.2"):
        ListenerConfig(port=1, host="10.0.0.2")
    config = ListenerConfig(port=1, host="10.0.0.2", token="abc")
    assert config.token_ok("abc") and not config.token_ok("abd") and not config.token_ok(None)


def test_the_gate_never_raises_and_counts_each_reason() -> None:
    rng = np.random.default_rng(3)
    gate = MessageGate("test", max_message_bytes=4096)
    hands = HandHold()

    def parse(raw: bytes | str):
        return hand_update_to_frame(HandUpdate.FromString(raw), 1.0, hands)

    for _ in range(200):
        assert gate.admit(rng.bytes(int(rng.integers(1, 400))), parse, 1.0) is None
    assert gate.admit(b"\x00" * 5000, parse, 1.0) is None
    assert gate.stats.accepted == 0
    assert gate.stats.oversized == 1
    assert gate.stats.malformed == 200


def test_avp_client_counts_undecodable_and_degenerate_messages() -> None:
    good = frame_to_hand_update(SwayOperator().frame(0.3))
    nan_head = HandUpdate()
    nan_head.CopyFrom(good)
    nan_head.Head.m00 = float("nan")
    short_skeleton = HandUpdate()
    short_skeleton.CopyFrom(good)
    del short_skeleton.right_hand.skeleton.jointMatrices[10:]
    messages = [b"\x0a\x05garbage", nan_head, short_skeleton, good]
    with FakeVisionPro(lambda: messages, ListenerConfig(port=0), fps=None) as server:
        source = AVPSource("127.0.0.1", server.port)
        deadline = time.monotonic() + 10.0
        while source.stats.accepted < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        source.close()
    assert source.stats.accepted == 1
    assert source.stats.malformed == 3


def vuer_json(t: float, ts_ms: float | None = None) -> str:
    """The Vuer event of the sway operator at ``t`` (s), stamped ``ts_ms`` (default: ``t`` in ms)."""
    frame = SwayOperator().frame(t)
    value = {"camera": {"matrix": zup_pose_to_yup(frame.head).T.reshape(-1).tolist()}}
    value["rightHand"] = zup_pose_to_yup(frame.right_wrist).T.reshape(-1).tolist()
    value["rightLandmarks"] = zup_points_to_yup(frame.right_landmarks).tolist()
    return json.dumps({"value": value, "ts": t * 1000.0 if ts_ms is None else ts_ms})


class Clock:
    """A receive clock the test moves."""

    def __init__(self, now: float = 100.0) -> None:
        self.now = now

    def __call__(self) -> float:
        return self.now


def test_one_far_future_stamp_is_dropped_without_locking_out_the_stream() -> None:
    clock = Clock()
    source = VuerSource(clock=clock)
    accepted = []
    for k in range(120):
        t = k / 60.0
        clock.now = 100.0 + t
        if k == 30:
            assert source.push(vuer_json(t, ts_ms=1e15)) is None
        accepted.append(source.push(vuer_json(t)) is not None)
    assert all(accepted), "every genuine frame after the bad one"
    assert (source.stats.accepted, source.stats.out_of_order) == (120, 1)


@pytest.mark.parametrize("jump_s", [-5000.0, -3.0, 3600.0])
def test_a_sender_clock_that_jumps_is_followed_again_within_the_resync_time(jump_s: float) -> None:
    """A page reload restarts the client's clock (jump back), a clock step moves it (either way)."""
    clock = Clock()
    source = VuerSource(clock=clock)
    accepted = []
    for k in range(240):
        t = k / 60.0
        clock.now = 100.0 + t
        stamp = 5000.0 + t + (jump_s if t >= 2.0 else 0.0)
        accepted.append(source.push(vuer_json(t, ts_ms=stamp * 1000.0)) is not None)
    before, after = accepted[:120], accepted[120:]
    assert all(before)
    lost = after.index(True)
    assert lost <= RESYNC_S * 60 + 1 and all(after[lost:]), f"{lost} frames lost, then {after[lost:].count(False)}"
    assert source.stats.out_of_order == lost


def test_small_reorders_stay_out_of_order() -> None:
    clock = Clock()
    source = VuerSource(clock=clock)
    assert source.push(vuer_json(1.0)) is not None
    clock.now += 0.1
    assert source.push(vuer_json(0.9)) is None  # older than the last, within the clock tolerance
    assert source.push(vuer_json(1.0 - CLOCK_JUMP_S / 2)) is None
    assert source.push(vuer_json(1.1)) is not None
    assert source.stats.out_of_order == 2


def test_drop_warnings_are_limited_to_one_line_a_second_with_a_count(caplog: pytest.LogCaptureFixture) -> None:
    clock = Clock(0.0)
    stats = MessageStats(clock=clock)
    with caplog.at_level(logging.WARNING, logger="human2locoman.teleop.net"):
        for k in range(120):  # 2 s of garbage at 60 messages a second
            clock.now = k / 60.0
            stats.drop("vuer", "malformed" if k % 3 else "out_of_order", f"message {k}")
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 2 and REPORT_EVERY_S == 1.0
    assert lines[0] == "vuer: dropped out-of-order message (message 0)"
    assert lines[1] == (
        "vuer: dropped out-of-order message (message 60); 59 more dropped since the last report "
        "(malformed 40, out-of-order 19)"
    )
    assert (stats.malformed, stats.out_of_order, stats.dropped) == (80, 40, 120)


def wait_for(predicate, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)
    return predicate()


def test_vuer_listener_takes_events_drops_garbage_and_enforces_its_token() -> None:
    listener = VuerListener(ListenerConfig(port=0, token="s3cret"))
    push = zmq.Context.instance().socket(zmq.PUSH)
    push.setsockopt(zmq.LINGER, 0)
    push.connect(f"tcp://127.0.0.1:{listener.port}")
    try:
        push.send_multipart([b"s3cret", vuer_json(0.1).encode()])
        push.send_multipart([b"wrong", vuer_json(0.2).encode()])
        push.send(vuer_json(0.3).encode())
        push.send_multipart([b"s3cret", b"\x00\x01 not json"])
        push.send_multipart([b"s3cret", vuer_json(0.05).encode()])
        assert wait_for(lambda: listener.stats.accepted + listener.stats.dropped >= 5)
    finally:
        push.close()
        listener.close()
    stats = listener.stats
    assert (stats.accepted, stats.unauthorized, stats.malformed, stats.out_of_order) == (1, 2, 1, 1)
    frame = listener.poll()
    assert frame is not None and np.isclose(frame.time, 0.1)


def test_a_new_connection_restarts_the_order() -> None:
    listener = VuerListener(ListenerConfig(port=0))
    try:
        for k, t in enumerate((5000.0, 10.0)):  # the bridge restarted: its client's clock is another
            push = zmq.Context.instance().socket(zmq.PUSH)
            push.setsockopt(zmq.LINGER, 0)
            push.connect(f"tcp://127.0.0.1:{listener.port}")
            time.sleep(0.2)  # connected before it sends
            push.send(vuer_json(t).encode())
            assert wait_for(lambda k=k: listener.stats.accepted == k + 1), listener.stats
            push.close()
    finally:
        listener.close()
    assert listener.stats.dropped == 0


def test_the_first_person_view_is_streamed_back_as_jpeg() -> None:
    publisher = ViewPublisher(ListenerConfig(port=0))
    subscriber = zmq.Context.instance().socket(zmq.SUB)
    subscriber.setsockopt(zmq.LINGER, 0)
    subscriber.setsockopt(zmq.SUBSCRIBE, b"")
    subscriber.connect(f"tcp://127.0.0.1:{publisher.port}")
    robot = KinematicRobot(get_embodiment("locoman_bimanual"), image_size=(24, 64))
    loop = TeleopLoop(
        ScriptedSource(SwayOperator(), fps=60.0), robot, RobotMapper("bimanual"), ("right", "left"),
        LoopConfig(auto_start=True), views=[publisher],
    )  # fmt: skip
    try:
        received = None
        for k in range(200):
            loop.tick(k / 60.0)
            if subscriber.poll(10):
                received = subscriber.recv()
                break
    finally:
        subscriber.close()
        publisher.close()
    assert received is not None, "no view arrived (slow joiner for 200 ticks)"
    image = cv2.imdecode(np.frombuffer(received, dtype=np.uint8), cv2.IMREAD_COLOR)
    assert image.shape == (24, 64, 3)
