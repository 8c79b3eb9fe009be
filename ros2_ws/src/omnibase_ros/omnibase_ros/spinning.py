"""Spin a node until something holds; call a service until it answers.

For programs that drive nodes from outside (the demo, bag regeneration, tests, benchmarks).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.task import Future

SPIN_PERIOD = 0.02  # s: the longest an idle spin waits before the predicate is checked again


def spin_until(node: Node, predicate: Callable[[], bool], timeout: float = 15.0,
               executor: Executor | None = None) -> bool:
    """Spin ``node`` (or ``executor``) until ``predicate()`` holds or ``timeout`` s pass; the predicate."""
    deadline = time.monotonic() + timeout
    while (left := deadline - time.monotonic()) > 0:
        if predicate():
            return True
        if executor is not None:
            executor.spin_once(timeout_sec=min(SPIN_PERIOD, left))
        else:
            rclpy.spin_once(node, timeout_sec=min(SPIN_PERIOD, left))
    return predicate()


def call_until_answered(node: Node, send: Callable[[], Future], timeout: float = 5.0, attempts: int = 4,
                        executor: Executor | None = None) -> Any | None:
    """The answer to an idempotent request, sent by ``send()`` up to ``attempts`` times; None if none came.

    A request sent soon after a service appears, or its response, can be lost while DDS is still
    matching the request and response topics, although the client reports the service ready; so
    the request is sent again when no answer came within ``timeout`` s.
    """
    for _ in range(attempts):
        future = send()
        if spin_until(node, future.done, timeout, executor) and future.result() is not None:
            return future.result()
    return None
