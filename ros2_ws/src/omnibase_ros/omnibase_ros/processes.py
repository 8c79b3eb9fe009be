"""Start installed executables the way ``ros2 run`` does, each in its own process group.

``ros2 run`` does not forward signals to its child, so whoever starts nodes for a run (the demo,
the tests) keeps the process group and signals all of it.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ament_index_python.packages import PackageNotFoundError, get_package_prefix


def executable(package: str, name: str) -> Path:
    """``<prefix of package>/lib/<package>/<name>``: the file ``ros2 run package name`` starts."""
    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError as error:
        raise FileNotFoundError(f'package {package} is not installed (is the workspace sourced?)') from error
    return prefix / 'lib' / package / name


def ros_arguments(params: Mapping[str, Any] | None = None, remaps: Mapping[str, str] | None = None,
                  namespace: str | None = None, params_file: str | os.PathLike | None = None) -> list[str]:
    """``--ros-args`` for parameters, remappings, a namespace and a parameter file."""
    args: list[str] = []
    if params_file:
        args += ['--params-file', str(params_file)]
    for key, value in (params or {}).items():
        args += ['-p', f'{key}:={parameter_text(value)}']
    for src, dst in (remaps or {}).items():
        args += ['-r', f'{src}:={dst}']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    return ['--ros-args', *args] if args else []


def parameter_text(value: Any) -> str:
    """A parameter value as the command line's YAML expects it."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(parameter_text(v) for v in value) + ']'
    return str(value)


class NodeProcess:
    """An installed executable running in its own process group, output to a log file.

    A context manager: leaving it stops the process group (SIGINT, then SIGKILL after a timeout).
    """

    def __init__(self, package: str, name: str, args: Sequence[str] = (),
                 params: Mapping[str, Any] | None = None, remaps: Mapping[str, str] | None = None,
                 namespace: str | None = None, params_file: str | os.PathLike | None = None,
                 log_path: Path | None = None, env: Mapping[str, str] | None = None) -> None:
        self.command = [str(executable(package, name)), *args,
                        *ros_arguments(params, remaps, namespace, params_file)]
        log_dir = Path(os.environ.get('ROS_LOG_DIR') or Path.home() / '.ros' / 'log')
        self.log_path = log_path or log_dir / f'{name}-{time.monotonic_ns()}.out'
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, 'w+b')
        self.process = subprocess.Popen(self.command, stdout=self._log, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL, start_new_session=True,
                                        env=dict(env) if env is not None else None)

    def output(self) -> str:
        """Everything the process printed so far."""
        self._log.flush()
        return self.log_path.read_text(errors='replace')

    def running(self) -> bool:
        """Whether the process has not ended yet."""
        return self.process.poll() is None

    def wait(self, timeout: float | None = None) -> int | None:
        """Wait up to ``timeout`` seconds for the process to end; its exit code, or None."""
        try:
            return self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, sig: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Signal the process group, wait, kill it if it does not end; return the exit code."""
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, sig)
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout)
            except ProcessLookupError:
                pass
        if not self._log.closed:
            self._log.close()
        return self.process.returncode

    def __enter__(self) -> NodeProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
