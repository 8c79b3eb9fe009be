"""Shared helpers for tests that run ROS 2 nodes as separate processes.

Tests start the installed executables (``ros2_ws/install/<pkg>/lib/<pkg>/<exe>``, the files
``ros2 run`` starts) in their own process group, talk to them from an rclpy node in the test
process, poll for discovery and messages instead of sleeping, and stop every process group they
started.  The environment (``ROS_DOMAIN_ID``, localhost discovery, ``ROS_LOG_DIR`` in the build
tree) is set once per test session by ``conftest.py``.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'ros2_ws' / 'install'


def executable(package: str, name: str) -> Path:
    """Path of an installed executable, as ``ros2 run package name`` resolves it."""
    return INSTALL / package / 'lib' / package / name


class NodeProcess:
    """An installed executable running in its own process group; a context manager."""

    def __init__(self, package: str, name: str, args: Sequence[str] = (),
                 params: dict[str, Any] | None = None, remaps: dict[str, str] | None = None,
                 namespace: str | None = None, log_path: Path | None = None) -> None:
        ros_args: list[str] = []
        for key, value in (params or {}).items():
            ros_args += ['-p', f'{key}:={_param_text(value)}']
        for src, dst in (remaps or {}).items():
            ros_args += ['-r', f'{src}:={dst}']
        if namespace:
            ros_args += ['-r', f'__ns:={namespace}']
        cmd = [str(executable(package, name)), *args]
        if ros_args:
            cmd += ['--ros-args', *ros_args]
        self.command = cmd
        self.log_path = log_path or Path(os.environ['ROS_LOG_DIR']) / f'{name}-{time.monotonic_ns()}.out'
        self._log = open(self.log_path, 'w+b')
        self.process = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL, start_new_session=True)

    def output(self) -> str:
        """Everything the process printed so far."""
        self._log.flush()
        return self.log_path.read_text(errors='replace')

    def stop(self, sig: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Signal the process group, wait, and kill it if it does not end; return the exit code."""
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, sig)
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout)
            except ProcessLookupError:
                pass
        self._log.close()
        return self.process.returncode

    def __enter__(self) -> 'NodeProcess':
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _param_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(_param_text(v) for v in value) + ']'
    return str(value)


def spin_until(node: Any, predicate: Callable[[], bool], timeout: float = 15.0,
               executor: Any = None) -> bool:
    """Spin ``node`` until ``predicate()`` holds or ``timeout`` seconds pass; return the predicate."""
    import rclpy
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        if executor is not None:
            executor.spin_once(timeout_sec=0.02)
        else:
            rclpy.spin_once(node, timeout_sec=0.02)
    return predicate()


class Collector:
    """Subscription callback that keeps every message received."""

    def __init__(self) -> None:
        self.messages: list[Any] = []

    def __call__(self, msg: Any) -> None:
        self.messages.append(msg)

    def __len__(self) -> int:
        return len(self.messages)
