"""Network safety shared by every XR listener and client.

* :class:`ListenerConfig`: a listener binds 127.0.0.1 unless told otherwise, and a non-local bind needs a
  token that every message must carry.
* :class:`MessageGate`: every incoming message passes through it. Oversized, malformed (any parse error,
  wrong shape, NaN) and out-of-order messages (time not increasing, or implausible against the receive
  clock) are counted, logged and dropped; the gate never raises, so the control loop never sees them and
  the robot never moves on them, and no message can lock a live sender out for more than about
  ``CLOCK_JUMP_S + RESYNC_S``.
* :class:`MessageStats`: the counters; a drop is logged on one line at most every ``REPORT_EVERY_S`` per
  stream, with the count of the drops since the previous line.
"""

from __future__ import annotations

import hmac
import ipaddress
import logging
import math
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

from human2locoman.errors import ConfigError, MessageError
from human2locoman.teleop.xr import XRFrame

LOG = logging.getLogger(__name__)
T = TypeVar("T")

LOCALHOST = "127.0.0.1"
DEFAULT_MAX_MESSAGE_BYTES = 1 << 20
CLOCK_JUMP_S = 1.0
"""A frame whose clock is this much (s) off the stream's, measured against the receive clock, is implausible."""
RESYNC_S = 0.5
"""Implausible frames that agree with one another for this long (receive clock) are a sender whose clock jumped
(a page reload, a clock step): the order restarts at them."""
REPORT_EVERY_S = 1.0
"""At most one log line per stream this often about dropped messages."""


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
    """Counters of one stream's messages. ``clock`` (s) paces the drop reports."""

    accepted: int = 0
    oversized: int = 0
    malformed: int = 0
    out_of_order: int = 0
    unauthorized: int = 0
    clock: Callable[[], float] = field(default=time.monotonic, repr=False, compare=False)
    _reported_at: float = field(default=-math.inf, repr=False, compare=False)
    _unreported: Counter[str] = field(default_factory=Counter, repr=False, compare=False)

    @property
    def dropped(self) -> int:
        return self.oversized + self.malformed + self.out_of_order + self.unauthorized

    def drop(self, stream: str, reason: str, detail: str) -> None:
        """Count one dropped message of ``stream`` under ``reason`` (a counter's name); log it on one line unless
        a line was logged less than ``REPORT_EVERY_S`` ago, in which case the next line counts it."""
        setattr(self, reason, getattr(self, reason) + 1)
        now = self.clock()
        if now - self._reported_at < REPORT_EVERY_S:
            self._unreported[reason] += 1
            return
        more = ""
        if self._unreported:
            counts = ", ".join(f"{name.replace('_', '-')} {n}" for name, n in sorted(self._unreported.items()))
            more = f"; {self._unreported.total()} more dropped since the last report ({counts})"
        LOG.warning("%s: dropped %s message (%s)%s", stream, reason.replace("_", "-"), detail[:200], more)
        self._reported_at, self._unreported = now, Counter()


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
    """Turns raw messages into frames, dropping (and counting) every bad one. Thread-safe.

    Order: frame times (the sender's clock) must increase. Each is also compared with the receive clock
    through its offset ``time - arrival``: a frame more than ``CLOCK_JUMP_S`` off the stream's offset (a
    far-future or far-past stamp) is implausible and dropped without moving the order; when such frames agree
    with one another for ``RESYNC_S`` the sender's clock really jumped, and the order restarts at them.
    :meth:`restart` restarts it at once (a new connection)."""

    name: str
    max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES
    stats: MessageStats = field(default_factory=MessageStats)
    _last_time: float | None = field(default=None, repr=False)
    _offset: float = field(default=0.0, repr=False)
    _jump: tuple[float, float] | None = field(default=None, repr=False)  # (offset, since) of implausible frames
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def admit(self, raw: bytes | str, parse: Callable[[bytes | str], XRFrame | None], arrival: float) -> XRFrame | None:
        """``parse(raw)`` unless ``raw`` is too large or out of order; None (and a count) for a dropped message.

        ``arrival``: the receive clock (s). ``parse`` may return None for a valid message that carries no frame
        (e.g. a camera-only event).
        """
        with self._lock:
            frame = decode_or_drop(len(raw), self.max_message_bytes, lambda: parse(raw), self._drop)
            if frame is None or isinstance(frame, Dropped) or not self._in_order(frame.time, arrival):
                return None
            self.stats.accepted += 1
            return frame

    def restart(self, why: str) -> None:
        """Forget the order: the next frame is accepted whatever its time (``why``: logged)."""
        with self._lock:
            if self._last_time is not None:
                LOG.info("%s: %s; message order restarted", self.name, why)
            self._last_time, self._jump = None, None

    def _in_order(self, stamp: float, arrival: float) -> bool:
        offset = stamp - arrival
        if self._last_time is not None and abs(offset - self._offset) > CLOCK_JUMP_S:
            if self._jump is None or abs(offset - self._jump[0]) > CLOCK_JUMP_S:
                self._jump = (offset, arrival)
            if arrival - self._jump[1] < RESYNC_S:
                self._drop("out_of_order", f"time {stamp:.3f} is {offset - self._offset:+.3f} s off the stream's clock")
                return False
            LOG.warning("%s: the sender's clock jumped %+.3f s; message order restarted", self.name,
                        offset - self._offset)  # fmt: skip
            self._last_time = None
        if self._last_time is not None and stamp <= self._last_time:
            self._drop("out_of_order", f"time {stamp:.6f} <= last {self._last_time:.6f}")
            return False
        self._last_time, self._offset, self._jump = stamp, offset, None
        return True

    def reject(self, reason: str, detail: str) -> None:
        """Count and log a message dropped before parsing; ``reason`` is a :class:`MessageStats` counter."""
        if reason not in ("oversized", "malformed", "out_of_order", "unauthorized"):
            raise ValueError(f"unknown drop reason {reason!r}")
        with self._lock:
            self._drop(reason, detail)

    def _drop(self, reason: str, detail: str) -> None:
        self.stats.drop(self.name, reason, detail)
