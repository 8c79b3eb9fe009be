"""``call_until_answered`` sends a request again when its answer is lost, and gives up after its attempts."""
from __future__ import annotations

import time

import pytest

pytest.importorskip('rclpy')

from rclpy.task import Future  # noqa: E402

from omnibase_ros.spinning import call_until_answered, spin_until  # noqa: E402


class LossyService:
    """Answers (``'answer <k>'``) only from the ``answered_from``-th request on; earlier ones are lost."""

    def __init__(self, answered_from: int) -> None:
        self.answered_from = answered_from
        self.requests = 0

    def send(self) -> Future:
        self.requests += 1
        future = Future()
        if self.requests >= self.answered_from:
            future.set_result(f'answer {self.requests}')
        return future


def test_a_lost_answer_is_asked_for_again(test_node) -> None:
    service = LossyService(answered_from=3)
    assert call_until_answered(test_node, service.send, timeout=0.1, attempts=4) == 'answer 3'
    assert service.requests == 3


def test_no_answer_after_every_attempt_gives_none(test_node) -> None:
    service = LossyService(answered_from=10)
    started = time.monotonic()
    assert call_until_answered(test_node, service.send, timeout=0.1, attempts=3) is None
    assert service.requests == 3
    assert time.monotonic() - started >= 0.3


def test_spin_until_never_waits_beyond_its_timeout(test_node, monkeypatch) -> None:
    from omnibase_ros import spinning
    waits: list[float] = []
    monkeypatch.setattr(spinning.rclpy, 'spin_once', lambda node, timeout_sec: waits.append(timeout_sec))
    assert not spin_until(test_node, lambda: False, 0.005)
    assert waits and max(waits) <= 0.005
