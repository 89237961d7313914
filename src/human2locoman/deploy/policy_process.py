"""A policy in its own process: its Python-heavy forward pass then never competes with the control loop
for the interpreter lock (the runner's background thread only waits on a pipe)."""

from __future__ import annotations

import contextlib
import multiprocessing
from collections.abc import Callable, Mapping
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from human2locoman.errors import UserError


class PolicyProcessError(UserError):
    """The policy process failed to start, raised a user error, or exited."""


class ProcessPolicy:
    """A ``ChunkPolicy`` whose ``predict_chunk`` runs in a spawned child process.

    ``factory``: a picklable zero-argument callable (a module-level function or ``functools.partial``)
    that builds the policy in the child. Only ``images`` and ``proprio`` of an observation are sent."""

    def __init__(self, factory: Callable[[], Any], start_timeout_s: float = 300.0) -> None:
        context = multiprocessing.get_context("spawn")
        self._connection, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(factory, child), name="policy-process", daemon=True)
        self._process.start()
        child.close()
        if not self._connection.poll(start_timeout_s):
            self.close()
            raise PolicyProcessError(f"policy process: not ready after {start_timeout_s:g} s")
        self._result()

    def predict_chunk(self, observation: Mapping[str, Any]) -> dict[str, np.ndarray]:
        self._connection.send({"images": dict(observation["images"]), "proprio": dict(observation["proprio"])})
        return self._result()

    def close(self) -> None:
        with contextlib.suppress(OSError):  # the child may be gone already
            self._connection.send(None)
        self._process.join(timeout=5.0)
        if self._process.is_alive():
            self._process.terminate()
        self._connection.close()

    def _result(self) -> Any:
        try:
            kind, value = self._connection.recv()
        except EOFError:
            raise PolicyProcessError(f"policy process exited (code {self._process.exitcode})") from None
        if kind == "user_error":
            raise PolicyProcessError(value)
        if kind == "error":
            raise RuntimeError(f"policy process: {value}")
        return value


def _serve(factory: Callable[[], Any], connection: Connection) -> None:
    """The child: build the policy, then answer observations until a None arrives."""
    try:
        policy = factory()
        connection.send(("ready", None))
        while (observation := connection.recv()) is not None:
            try:
                connection.send(("chunk", policy.predict_chunk(observation)))
            except UserError as exc:
                connection.send(("user_error", str(exc)))
    except EOFError:  # the parent is gone
        return
    except UserError as exc:
        connection.send(("user_error", str(exc)))
    except Exception as exc:  # reported to the parent as one line; the child then exits
        connection.send(("error", f"{type(exc).__name__}: {exc}"))
