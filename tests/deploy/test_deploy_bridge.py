"""The robot bridge: message validation, a round trip with the fake robot on loopback, dropped messages."""

from __future__ import annotations

import json
import re
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import pytest
import zmq

from human2locoman.deploy.bridge import BridgeConfig, BridgeError, BridgeRobot, FakeRobot, parse_address
from human2locoman.deploy.messages import (
    MAX_COMMAND_BYTES,
    MAX_SEQ,
    CommandMessage,
    ObservationMessage,
    StreamFilter,
    decode_command,
    decode_image,
    decode_observation,
    encode_command,
    encode_image,
    encode_observation,
)
from human2locoman.deploy.runner import PolicyRunner, RunnerConfig
from human2locoman.embodiments import default_registry
from human2locoman.errors import ConfigError, MessageError
from human2locoman.teleop.net import ListenerConfig
from human2locoman.teleop.robots import STANDING_RESET

UNI = default_registry()["locoman_unimanual_right"]


def wait_until(condition: Callable[[], bool], seconds: float = 10.0) -> bool:
    """Poll ``condition`` (loopback delivery is asynchronous); a generous limit, only against hanging."""
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def observation_message(seq: int = 0, session: str = "s") -> ObservationMessage:
    rng = np.random.default_rng(seq)
    red = np.zeros((16, 24, 3), dtype=np.uint8)
    red[..., 0] = 220
    return ObservationMessage(
        session=session,
        seq=seq,
        time=12.5,
        proprio={
            "body": rng.normal(size=6),
            "eef": rng.normal(size=12),
            "eef_to_body": rng.normal(size=12),
            "gripper": rng.uniform(0, 1, 2),
        },
        other={"joint_pos": rng.normal(size=18), "joint_vel": rng.normal(size=18)},
        images={"main": red, "wrist": red[:, :12]},
        accepted_seq=seq - 1,
    )


def test_observation_round_trips_exactly_but_for_jpeg() -> None:
    message = observation_message(seq=3)
    decoded = decode_observation(encode_observation(message))
    assert (decoded.session, decoded.seq, decoded.time, decoded.accepted_seq) == ("s", 3, 12.5, 2)
    for key, value in message.proprio.items():
        np.testing.assert_array_equal(decoded.proprio[key], value)
    np.testing.assert_array_equal(decoded.other["joint_vel"], message.other["joint_vel"])
    assert decoded.images["wrist"].shape == (16, 12, 3)
    main = decoded.images["main"].astype(int)
    assert np.abs(main[..., 0] - 220).max() <= 3 and main[..., 2].max() <= 3  # RGB stays RGB
    assert set(decoded.observation()) == {"images", "proprio", "other"}


def test_command_round_trips() -> None:
    command = np.linspace(-1, 1, 20)
    decoded = decode_command(encode_command(CommandMessage("abc", 7, 1.0, command, token="t")))
    np.testing.assert_array_equal(decoded.command, command)
    assert (decoded.session, decoded.seq, decoded.token) == ("abc", 7, "t")


def _command_frames(**changes: object) -> list[bytes]:
    body = {"type": "command", "version": 1, "session": "s", "seq": 0, "time": 0.0, "command": [0.0] * 20}
    body.update(changes)
    return [json.dumps(body).encode()]


@pytest.mark.parametrize(
    ("frames", "field"),
    [
        ([b"\xff\x00garbage"], "UTF-8 JSON"),
        ([b"[1, 2]"], "JSON object"),
        (_command_frames(type="observation"), "'type'"),
        (_command_frames(version=2), "'version'"),
        (_command_frames(seq=-1), "'seq'"),
        (_command_frames(seq=True), "'seq'"),
        (_command_frames(seq=MAX_SEQ), "'seq'"),
        (_command_frames(seq=10**30), "'seq'"),
        (_command_frames(time="now"), "'time'"),
        (_command_frames(command=[0.0] * 19), "'command'"),
        (_command_frames(command=[float("nan")] + [0.0] * 19), "NaN"),
        (_command_frames(command=["1"] * 20), "only numbers"),
        (_command_frames(token=5), "'token'"),
        (_command_frames() * 2, "2 frames"),
    ],
)
def test_malformed_commands_name_the_field(frames: list[bytes], field: str) -> None:
    with pytest.raises(MessageError, match=field):
        decode_command(frames)


def test_malformed_observations_name_the_field() -> None:
    good = encode_observation(observation_message())
    header = json.loads(good[0])
    cases = [
        ({**header, "proprio": {**header["proprio"], "eef": [0.0] * 11}}, good[1:], "proprio/eef"),
        ({**header, "proprio": {k: v for k, v in header["proprio"].items() if k != "gripper"}}, good[1:], "missing"),
        ({**header, "other": {"hands": [0.0]}}, good[1:], "unknown"),
        ({**header, "images": ["main", "main"]}, good[1:], "distinct"),
        (header, good[1:2], "1 image frames for 2"),
        (header, [good[1], b"not a jpeg"], "not a JPEG"),
        ({**header, "accepted_seq": MAX_SEQ}, good[1:], "accepted_seq"),
    ]
    for raw, images, field in cases:
        with pytest.raises(MessageError, match=field):
            decode_observation([json.dumps(raw).encode(), *images])


def test_seq_is_an_int64() -> None:
    assert decode_command(_command_frames(seq=MAX_SEQ - 1)).seq == MAX_SEQ - 1
    assert MAX_SEQ == 2**63


def test_an_observation_must_carry_the_views_of_the_embodiment() -> None:
    good = encode_observation(observation_message())
    assert set(decode_observation(good, views_needed=("wrist", "main")).images) == {"main", "wrist"}
    main_only = json.loads(good[0]) | {"images": ["main"]}
    frames = [json.dumps(main_only).encode(), good[1]]
    assert set(decode_observation(frames).images) == {"main"}
    with pytest.raises(MessageError, match=r"'images' is \['main'\], the embodiment's views are \['main', 'wrist'\]"):
        decode_observation(frames, views_needed=UNI.images)


def test_a_jpeg_declaring_a_huge_image_is_refused_before_decoding() -> None:
    data = bytearray(encode_image(np.zeros((8, 8, 3), dtype=np.uint8)))
    sof = next(i for i in range(len(data) - 1) if data[i] == 0xFF and data[i + 1] in (0xC0, 0xC2))
    data[sof + 5 : sof + 9] = (20000).to_bytes(2, "big") + (20000).to_bytes(2, "big")
    with pytest.raises(MessageError, match="20000x20000"):
        decode_image(bytes(data), "main")


def test_stream_filter_counts_and_drops() -> None:
    stream = StreamFilter("test", max_bytes=MAX_COMMAND_BYTES, token_ok=lambda token: token == "t")
    assert stream.admit(_command_frames(seq=1, token="t"), decode_command) is not None
    assert stream.admit(_command_frames(seq=1, token="t"), decode_command) is None  # replayed
    assert stream.admit(_command_frames(seq=2), decode_command) is None  # no token
    assert stream.admit([b"x" * (MAX_COMMAND_BYTES + 1)], decode_command) is None
    assert stream.admit([b"{"], decode_command) is None
    assert stream.admit(_command_frames(seq=0, token="t", session="restarted"), decode_command) is not None
    stats = stream.stats
    assert (stats.accepted, stats.out_of_order, stats.unauthorized, stats.oversized, stats.malformed) == (2, 1, 1, 1, 1)


def test_a_superseded_session_is_never_accepted_again() -> None:
    stream = StreamFilter("test", max_bytes=MAX_COMMAND_BYTES)

    def admitted(session: str, seq: int) -> bool:
        return stream.admit(_command_frames(session=session, seq=seq), decode_command) is not None

    assert admitted("a", 5) and admitted("b", 0)
    assert not admitted("a", 6), "a replayed old session, even with a higher seq"
    assert admitted("b", 1) and admitted("c", 0)
    assert not admitted("b", 2) and not admitted("a", 7)
    assert (stream.stats.accepted, stream.stats.out_of_order) == (4, 3)


@pytest.fixture
def fake_robot() -> Iterator[FakeRobot]:
    robot = FakeRobot(UNI, ListenerConfig(port=0), rate_hz=200.0, image_size=(24, 64))
    yield robot
    robot.close()


def bridge_to(robot: FakeRobot, **options: object) -> BridgeRobot:
    config = BridgeConfig(address=robot.address, command_address=robot.command_address, **options)  # type: ignore[arg-type]
    return BridgeRobot(config, UNI)


def test_bridge_round_trip_with_the_fake_robot(fake_robot: FakeRobot) -> None:
    bridge = bridge_to(fake_robot, smoothing=None, fps=200.0)
    observation = bridge.reset(0)
    np.testing.assert_allclose(observation["proprio"]["gripper"], STANDING_RESET[18:20])
    np.testing.assert_allclose(bridge.default_command(), STANDING_RESET)
    assert observation["images"]["main"].shape == (24, 64, 3) and observation["images"]["wrist"].shape == (24, 32, 3)
    target = STANDING_RESET.copy()
    target[5] += 0.1  # body yaw
    target[6] += 0.02  # right eef x
    target[18] = 0.5  # right gripper
    assert wait_until(lambda: bridge.step(target) is not None and np.allclose(fake_robot.state, target, atol=1e-9))
    assert wait_until(lambda: np.allclose(bridge.step(target)["proprio"]["body"][5], target[5]))
    latest = bridge.latest
    assert latest is not None and latest.accepted_seq >= 0
    assert fake_robot.stats.accepted > 0 and fake_robot.stats.dropped == 0
    assert bridge.filter.stats.dropped == 0
    bridge.close()


def test_bridge_clips_and_smooths_what_it_sends(fake_robot: FakeRobot) -> None:
    bridge = bridge_to(fake_robot, fps=50.0)
    bridge.reset(0)
    target = STANDING_RESET.copy()
    target[4] = 1.0  # body pitch beyond its 0.25 rad range
    target[6] += 1.0  # a 1 m jump of the right end effector
    bridge.step(target)
    sent = bridge.accepted_command()
    assert sent[4] == pytest.approx(0.02)  # 1 rad/s for one 20 ms period, toward the clipped 0.25
    assert sent[6] - STANDING_RESET[6] == pytest.approx(0.3 / 50.0)
    bridge.close()


def test_bad_commands_are_dropped_and_counted_and_never_move_the_robot(fake_robot: FakeRobot) -> None:
    push = zmq.Context.instance().socket(zmq.PUSH)
    push.setsockopt(zmq.LINGER, 0)
    push.connect(fake_robot.command_address)
    moved = (STANDING_RESET + 0.05).tolist()
    for frames in (
        [b"garbage"],
        _command_frames(command=[float("nan")] * 20),
        _command_frames(command=moved[:19]),
        [json.dumps({"pad": "x" * MAX_COMMAND_BYTES}).encode()],
        _command_frames(seq=5, command=STANDING_RESET.tolist()),
        _command_frames(seq=3, command=moved),  # out of order
    ):
        push.send_multipart(frames)
    assert wait_until(lambda: fake_robot.stats.accepted + fake_robot.stats.dropped == 6)
    stats = fake_robot.stats
    assert (stats.accepted, stats.malformed, stats.oversized, stats.out_of_order) == (1, 3, 1, 1)
    time.sleep(0.05)  # a few robot periods: had anything been accepted, the state would move
    np.testing.assert_allclose(fake_robot.state, STANDING_RESET)
    assert fake_robot.accepted_seq == 5
    push.close()


@contextmanager
def rogue_robot(messages: Callable[[int], list[list[bytes]]]) -> Iterator[str]:
    """A robot that publishes the messages ``messages(seq)`` every 5 ms, seq = 1, 2, ...; yields its address."""
    port = {"value": 0}
    bound, stop = threading.Event(), threading.Event()

    def publish() -> None:
        publisher = zmq.Context.instance().socket(zmq.PUB)
        publisher.setsockopt(zmq.LINGER, 0)
        port["value"] = publisher.bind_to_random_port("tcp://127.0.0.1")
        bound.set()
        seq = 1
        while not stop.wait(0.005):
            for frames in messages(seq):
                publisher.send_multipart(frames)
            seq += 1
        publisher.close()

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    assert bound.wait(10.0)
    try:
        yield f"tcp://127.0.0.1:{port['value']}"
    finally:
        stop.set()
        thread.join(10.0)


def test_malformed_observations_are_dropped_by_the_client() -> None:
    def bad_replayed_and_good(seq: int) -> list[list[bytes]]:
        good = encode_observation(observation_message(seq=seq, session="robot"))
        return [[b"{not json"], good[:1], good, encode_observation(observation_message(0, "robot"))]

    with rogue_robot(bad_replayed_and_good) as address:
        bridge = BridgeRobot(BridgeConfig(address=address, connect_timeout_s=10.0), UNI)
        first = bridge.reset(0)
        assert first["images"]["main"].shape == (16, 24, 3)
        stats = bridge.filter.stats

        def settled() -> bool:
            bridge.step(STANDING_RESET)
            return stats.malformed >= 4 and stats.accepted >= 3

        assert wait_until(settled)
        assert stats.out_of_order >= 1
        latest = bridge.latest
        assert latest is not None and latest.seq >= 3 and latest.session == "robot"
        bridge.close()


def test_an_observation_without_the_embodiments_views_is_dropped_not_fatal() -> None:
    def wrist_missing_every_other(seq: int) -> list[list[bytes]]:
        message = observation_message(seq=seq, session="robot")
        if seq % 2:
            message = ObservationMessage(**{**vars(message), "images": {"main": message.images["main"]}})
        return [encode_observation(message)]

    with rogue_robot(wrist_missing_every_other) as address:
        bridge = BridgeRobot(BridgeConfig(address=address, connect_timeout_s=10.0), UNI)
        assert set(bridge.reset(0)["images"]) == {"main", "wrist"}
        stats = bridge.filter.stats
        views = {"main", "wrist"}
        assert wait_until(lambda: set(bridge.step(STANDING_RESET)["images"]) == views and stats.malformed >= 3)
        assert stats.accepted >= 1
        bridge.close()


def test_reset_without_a_robot_is_a_clean_error() -> None:
    bridge = BridgeRobot(BridgeConfig(address="tcp://127.0.0.1:1", connect_timeout_s=0.05), UNI)
    with pytest.raises(BridgeError, match="no valid observation"):
        bridge.reset(0)
    bridge.close()


def test_addresses_and_tokens_follow_the_bind_rules() -> None:
    assert parse_address("tcp://127.0.0.1:5555") == ("127.0.0.1", 5555)
    assert BridgeConfig().commands_to == "tcp://127.0.0.1:5556"
    assert parse_address("tcp://[::1]:5555") == ("::1", 5555)
    assert BridgeConfig(address="tcp://[::1]:5555").commands_to == "tcp://[::1]:5556"
    for bad in ("udp://127.0.0.1:1", "tcp://127.0.0.1", "127.0.0.1:5555", "tcp://[::1:5555", "tcp://h:99999"):
        with pytest.raises(ConfigError, match=rf"tcp://HOST:PORT.*got '{re.escape(bad)}'$"):
            parse_address(bad)
    with pytest.raises(ConfigError, match="token"):
        BridgeConfig(address="tcp://10.0.0.2:5555")
    assert BridgeConfig(address="tcp://10.0.0.2:5555", token="t").token == "t"
    with pytest.raises(ConfigError, match="token"):
        FakeRobot(UNI, ListenerConfig(port=0, host="0.0.0.0"))


def _counted_as(robot: FakeRobot, token: str | None, counter: str) -> bool:
    """Send the reset command with ``token`` until the robot's ``counter`` goes up."""
    bridge = bridge_to(robot, token=token, smoothing=None)
    bridge.reset(0)
    before = getattr(robot.stats, counter)
    counted = wait_until(lambda: bridge.step(STANDING_RESET) is not None and getattr(robot.stats, counter) > before)
    bridge.close()
    return counted


def test_a_token_robot_takes_only_tokened_commands() -> None:
    with FakeRobot(UNI, ListenerConfig(port=0, token="s3cret"), rate_hz=200.0) as robot:
        assert _counted_as(robot, None, "unauthorized")
        assert _counted_as(robot, "wrong", "unauthorized")
        accepted_before_token = robot.stats.accepted
        assert _counted_as(robot, "s3cret", "accepted")
    assert accepted_before_token == 0


def test_the_runner_drives_the_fake_robot_over_the_bridge(fake_robot: FakeRobot) -> None:
    class Reach:
        """Every chunk: the right gripper to 0.4."""

        def predict_chunk(self, observation: dict) -> dict[str, np.ndarray]:
            return {
                "body": np.zeros((10, 6)),
                "eef": np.tile(observation["proprio"]["eef"], (10, 1)),
                "gripper": np.full((10, 2), 0.4),
            }

    bridge = bridge_to(fake_robot, fps=200.0)
    runner = PolicyRunner(Reach(), bridge, UNI, RunnerConfig(fps=200.0, replan_every=10))
    runner.reset(0)
    assert wait_until(lambda: (runner.run(20), abs(fake_robot.state[18] - 0.4) < 1e-9)[1])
    assert fake_robot.state[19] == STANDING_RESET[19]  # the idle left gripper is held
    np.testing.assert_allclose(fake_robot.state[3:6], 0.0, atol=1e-9)  # body rpy from the chunk
    np.testing.assert_allclose(fake_robot.state[0:3], STANDING_RESET[0:3])  # body xyz held
    runner.close()
    bridge.close()


def ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6) as probe:
            probe.bind(("::1", 0))
    except OSError:
        return False
    return True


@pytest.mark.skipif(not ipv6_loopback(), reason="this machine has no IPv6 loopback (::1) to bind")
def test_bridge_round_trip_over_ipv6_loopback() -> None:
    with FakeRobot(UNI, ListenerConfig(port=0, host="::1"), rate_hz=200.0, image_size=(24, 64)) as robot:
        assert robot.address.startswith("tcp://[::1]:")
        bridge = bridge_to(robot, smoothing=None, fps=200.0)
        bridge.reset(0)
        target = STANDING_RESET.copy()
        target[18] = 0.5
        assert wait_until(lambda: bridge.step(target) is not None and np.allclose(robot.state, target, atol=1e-9))
        assert robot.stats.accepted > 0 and bridge.filter.stats.dropped == 0
        bridge.close()


def free_port_pair() -> int:
    """A port ``p`` with ``p`` and ``p + 1`` free on loopback now."""
    for _ in range(50):
        with socket.socket() as first:
            first.bind(("127.0.0.1", 0))
            port = first.getsockname()[1]
            with socket.socket() as second:
                try:
                    second.bind(("127.0.0.1", port + 1))
                except OSError:
                    continue
        return port
    raise RuntimeError("no free port pair")


def test_h2l_fake_robot_serves_the_bridge_from_another_process() -> None:
    port = free_port_pair()
    command = [
        sys.executable,
        "-m",
        "human2locoman.cli",
        "fake-robot",
        "--address",
        f"tcp://127.0.0.1:{port}",
        "--embodiment",
        "locoman_bimanual",
        "--seconds",
        "60",
    ]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        bimanual = default_registry()["locoman_bimanual"]
        bridge = BridgeRobot(BridgeConfig(address=f"tcp://127.0.0.1:{port}", connect_timeout_s=60.0), bimanual)
        observation = bridge.reset(0)
        assert set(observation["images"]) == {"main"}  # bimanual: no wrist camera
        target = bridge.default_command()
        target[19] = 0.3
        assert wait_until(lambda: abs(bridge.step(target)["proprio"]["gripper"][1] - 0.3) < 1e-9)
        bridge.close()
    finally:
        process.terminate()
        process.wait(timeout=10)
