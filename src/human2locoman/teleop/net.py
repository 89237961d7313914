"""Network safety shared by every XR listener and client.

* :class:`ListenerConfig`: a listener binds 127.0.0.1 unless told otherwise, and a non-local bind needs a
  token that every message must carry.
* :class:`MessageGate`: every incoming message passes through it. Oversized, malformed (any parse error,
  wrong shape, NaN) and out-of-order (time not increasing) messages are counted, logged on one line and
  dropped; the gate never raises, so the control loop never sees them and the robot never moves on them.
"""

from __future__ import annotations

import hmac
import ipaddress
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

from human2locoman.errors import ConfigError, MessageError
from human2locoman.teleop.xr import XRFrame

LOG = logging.getLogger(__name__)
T = TypeVar("T")

LOCALHOST = "127.0.0.1"
DEFAULT_MAX_MESSAGE_BYTES = 1 << 20


def is_local_host(host: str) -> bool:
    """True for loopback addresses and ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class ListenerConfig:
    """Where a listener binds. ``token`` is required when ``host`` is not a loopback address."""

    port: int
    host: str = LOCALHOST
    token: str | None = None
    max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES

    def __post_init__(self) -> None:
        if not 0 <= self.port <= 65535:
            raise ConfigError(f"listener port must be in 0..65535, got {self.port}")
        if self.max_message_bytes <= 0:
            raise ConfigError(f"listener max_message_bytes must be positive, got {self.max_message_bytes}")
        if not is_local_host(self.host) and not self.token:
            raise ConfigError(f"listener host {self.host} is not local: pass a token (--token) to bind it")

    def token_ok(self, presented: str | None) -> bool:
        """True when no token is configured or ``presented`` matches it (constant-time comparison)."""
        if not self.token:
            return True
        return presented is not None and hmac.compare_digest(presented.encode(), self.token.encode())


@dataclass
class MessageStats:
    """Counters of one stream's messages."""

    accepted: int = 0
    oversized: int = 0
    malformed: int = 0
    out_of_order: int = 0
    unauthorized: int = 0

    @property
    def dropped(self) -> int:
        return self.oversized + self.malformed + self.out_of_order + self.unauthorized

    def drop(self, stream: str, reason: str, detail: str) -> None:
        """Count one dropped message of ``stream`` under ``reason`` (a counter's name) and log it on one line."""
        setattr(self, reason, getattr(self, reason) + 1)
        LOG.warning("%s: dropped %s message (%s)", stream, reason.replace("_", "-"), detail[:200])


class Dropped:
    """What :func:`decode_or_drop` returns for a dropped message (``None`` may be a valid decode)."""


DROPPED = Dropped()


def decode_or_drop(size: int, max_bytes: int, decode: Callable[[], T], drop: Callable[[str, str], None]) -> T | Dropped:
    """``decode()`` of a message of ``size`` bytes; an oversized or undecodable one goes to ``drop(reason,
    detail)`` and gives :data:`DROPPED`. Never raises: hostile input must not reach the control loop."""
    if size > max_bytes:
        drop("oversized", f"{size} bytes > {max_bytes}")
        return DROPPED
    try:
        return decode()
    except MessageError as exc:
        drop("malformed", str(exc))
    except Exception as exc:  # whatever the input breaks
        drop("malformed", f"{type(exc).__name__}: {exc}")
    return DROPPED


@dataclass
class MessageGate:
    """Turns raw messages into frames, dropping (and counting) every bad one. Thread-safe."""

    name: str
    max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES
    stats: MessageStats = field(default_factory=MessageStats)
    _last_time: float = field(default=float("-inf"), repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def admit(self, raw: bytes | str, parse: Callable[[bytes | str], XRFrame | None]) -> XRFrame | None:
        """``parse(raw)`` unless ``raw`` is too large; None (and a log line) for a dropped message.

        ``parse`` may return None for a valid message that carries no frame (e.g. a camera-only event).
        """
        with self._lock:
            frame = decode_or_drop(len(raw), self.max_message_bytes, lambda: parse(raw), self._drop)
            if frame is None or isinstance(frame, Dropped):
                return None
            if frame.time <= self._last_time:
                self._drop("out_of_order", f"time {frame.time:.6f} <= last {self._last_time:.6f}")
                return None
            self._last_time = frame.time
            self.stats.accepted += 1
            return frame

    def reject(self, reason: str, detail: str) -> None:
        """Count and log a message dropped before parsing; ``reason`` is a :class:`MessageStats` counter."""
        if reason not in ("oversized", "malformed", "out_of_order", "unauthorized"):
            raise ValueError(f"unknown drop reason {reason!r}")
        with self._lock:
            self._drop(reason, detail)

    def _drop(self, reason: str, detail: str) -> None:
        self.stats.drop(self.name, reason, detail)
