"""A fake Vision Pro (our wire-compatible gRPC protocol) streams a scripted motion into XRFrames."""

from __future__ import annotations

import time

import numpy as np
import pytest

from human2locoman.errors import ConfigError, MessageError
from human2locoman.teleop.net import ListenerConfig
from human2locoman.teleop.sources.avp import (
    METHOD_PATH,
    AVPSource,
    FakeVisionPro,
    HandUpdate,
    avp_stream_to_frame,
    frame_to_hand_update,
    hand_update_to_frame,
    read_matrix,
)
from human2locoman.teleop.sources.base import HandHold
from human2locoman.teleop.sources.scripted import ScriptedSource, SwayOperator


def collect(source: AVPSource, count: int, timeout_s: float = 10.0) -> list:
    frames, deadline = [], time.monotonic() + timeout_s
    while len(frames) < count and time.monotonic() < deadline:
        frame = source.poll()
        if frame is None:
            time.sleep(0.002)
        else:
            frames.append(frame)
    return frames


def test_wire_format_matches_the_app_descriptor() -> None:
    fields = {f.name: f.number for f in HandUpdate.DESCRIPTOR.fields}
    assert fields == {"left_hand": 1, "right_hand": 2, "Head": 3}
    hand = HandUpdate.DESCRIPTOR.fields_by_name["right_hand"].message_type
    assert {f.name: f.number for f in hand.fields} == {"wristMatrix": 1, "skeleton": 2}
    matrix = hand.fields_by_name["wristMatrix"].message_type
    assert [f.name for f in matrix.fields] == [f"m{r}{c}" for r in range(4) for c in range(4)]
    assert METHOD_PATH == "/handtracking.HandTrackingService/StreamHandUpdates"


def test_message_round_trip_keeps_the_frame() -> None:
    truth = SwayOperator().frame(0.9)
    wire = frame_to_hand_update(truth).SerializeToString()
    frame = hand_update_to_frame(HandUpdate.FromString(wire), 0.9, HandHold())
    for name in ("head", "right_wrist", "left_wrist", "right_landmarks", "left_landmarks"):
        assert np.allclose(getattr(frame, name), getattr(truth, name), atol=1e-6), name


def test_fake_vision_pro_streams_a_scripted_motion() -> None:
    operator = SwayOperator()
    scripted = ScriptedSource(operator, fps=60.0, duration_s=0.5)
    with FakeVisionPro(scripted.frames, ListenerConfig(port=0), fps=None) as server:
        source = AVPSource("127.0.0.1", server.port)
        try:
            first = collect(source, 1)
        finally:
            source.close()
    assert first, "no frame arrived from the fake Vision Pro"
    heads = np.array([operator.frame(k / 60.0).head for k in range(31)])
    errors = np.abs(heads - first[0].head).max(axis=(1, 2))
    assert errors.min() < 1e-6
    assert source.stats.dropped == 0


def test_a_token_protected_server_refuses_a_client_without_it() -> None:
    scripted = ScriptedSource(SwayOperator(), fps=60.0, duration_s=0.5)
    config = ListenerConfig(port=0, token="secret")
    with FakeVisionPro(scripted.frames, config, fps=60.0) as server:
        anonymous = AVPSource("127.0.0.1", server.port, retry_s=5.0)
        time.sleep(0.3)
        anonymous.close()
        trusted = AVPSource("127.0.0.1", server.port, token="secret")
        try:
            frames = collect(trusted, 2)
        finally:
            trusted.close()
    assert anonymous.stats.accepted == 0
    assert len(frames) == 2


def test_non_local_bind_needs_a_token() -> None:
    with pytest.raises(ConfigError, match="token"):
        ListenerConfig(port=12345, host="0.0.0.0")
    assert ListenerConfig(port=12345, host="0.0.0.0", token="t").token_ok("t")


def test_avp_stream_dicts_map_to_the_same_frame_as_the_wire() -> None:
    truth = SwayOperator().frame(0.4)
    update = frame_to_hand_update(truth)
    yup_to_zup = np.diag([1.0, 1.0, 1.0, 1.0])
    yup_to_zup[1:3, 1:3] = [[0.0, -1.0], [1.0, 0.0]]
    turn = np.eye(4)
    turn[1:3, 1:3] = [[0.0, 1.0], [-1.0, 0.0]]
    data = {"head": (yup_to_zup @ read_matrix(update.Head) @ turn)[None]}
    for hand, field in (("right", "right_hand"), ("left", "left_hand")):
        msg = getattr(update, field)
        data[f"{hand}_wrist"] = (yup_to_zup @ read_matrix(msg.wristMatrix))[None]
        data[f"{hand}_fingers"] = np.stack([read_matrix(j) for j in msg.skeleton.jointMatrices])
    frame = avp_stream_to_frame(data, 0.4, HandHold())
    for name in ("head", "right_wrist", "left_wrist", "right_landmarks", "left_landmarks"):
        assert np.allclose(getattr(frame, name), getattr(truth, name), atol=1e-6), name
    with pytest.raises(MessageError, match="left_fingers"):
        avp_stream_to_frame({**data, "left_fingers": np.zeros((3, 4, 4))}, 0.5, HandHold())
