"""The recorded path gives the same bits whatever kernels the libraries pick on this machine.

Every CI bag is verified (``verify_bag``: the control law offline and the closed loop live, bit for
bit against the recording) in a process of its own per setting, because each library reads its
setting when it loads: each OpenBLAS core type the CPU can execute (``OPENBLAS_CORETYPE``), numpy
limited to its baseline (``NPY_DISABLE_CPU_FEATURES`` with every target it would dispatch to
here), and glibc's math functions limited to their builds without AVX2 and FMA
(``GLIBC_TUNABLES``).  A setting the CPU cannot run is skipped with the reason.  Each case also
shows that its setting took effect: the core type OpenBLAS reports, numpy's dispatch, glibc's sine
of fixed angles.  A second test holds the recorded path to exact operations directly: stepping the
simulation, reading out and serialising its state and stepping the controller call no C-library
math function but ``sqrt``, ``fmod`` and the finiteness checks, and nothing of numpy.
"""
from __future__ import annotations

import math
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

from ros_harness import executable

DATA = Path(__file__).resolve().parent / 'data'
BAGS = sorted(str(path.parent) for path in DATA.glob('*/metadata.yaml'))
_TIMEOUT = 600  # s for one setting's verify_bag over every bag
_PROBE = 'import math; print(sum(math.sin(0.001 * k).hex().__hash__() % 1000 for k in range(20000)))'
"""A fingerprint of glibc's sine over 20,000 angles (the FMA and non-FMA builds round some differently)."""


def _cpu_flags() -> set[str]:
    try:
        text = Path('/proc/cpuinfo').read_text()
    except OSError:
        return set()
    line = next((line for line in text.splitlines() if line.startswith(('flags', 'Features'))), '')
    return set(line.partition(':')[2].split())


def _numpy_dispatch() -> str:
    """Every SIMD target the installed numpy would dispatch to on this CPU (empty: baseline only)."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    return ' '.join(target for target in __cpu_dispatch__ if __cpu_features__.get(target))


FLAGS = _cpu_flags()
X86 = platform.machine() in ('x86_64', 'AMD64')
CORE_TYPES = {  # what each OpenBLAS core type executes (/proc/cpuinfo names; pni is SSE3)
    'Prescott': {'pni'}, 'Sandybridge': {'avx'}, 'Haswell': {'avx2', 'fma'}, 'Zen': {'avx2', 'fma'},
    'SkylakeX': {'avx512f', 'avx512cd', 'avx512bw', 'avx512dq', 'avx512vl'}}
GLIBC_WITHOUT_FMA = 'glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4,-AVX512F'


def _settings() -> list:
    cases = []
    for core, needs in CORE_TYPES.items():
        reason = None if X86 and needs <= FLAGS else (
            'not an x86-64 CPU' if not X86 else f"this CPU lacks {', '.join(sorted(needs - FLAGS))}")
        cases.append(pytest.param({'OPENBLAS_CORETYPE': core}, id=f'openblas-{core}',
                                  marks=pytest.mark.skipif(reason is not None, reason=reason or '')))
    dispatch = _numpy_dispatch()
    cases.append(pytest.param({'NPY_DISABLE_CPU_FEATURES': dispatch}, id='numpy-baseline',
                              marks=pytest.mark.skipif(not dispatch, reason='numpy dispatches to nothing beyond '
                                                       'its baseline on this CPU')))
    glibc = platform.libc_ver()[0] == 'glibc'
    cases.append(pytest.param({'GLIBC_TUNABLES': GLIBC_WITHOUT_FMA}, id='glibc-without-fma',
                              marks=pytest.mark.skipif(not (X86 and glibc), reason='needs glibc on x86-64')))
    return cases


def _run(setting: dict[str, str], *command: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    environment = {**os.environ, **setting}
    return subprocess.run(command, env=environment, capture_output=True, text=True, timeout=timeout)


def _took_effect(setting: dict[str, str]) -> None:
    """The setting changed what the library picks (else the case would test nothing)."""
    name, value = next(iter(setting.items()))
    if name == 'OPENBLAS_CORETYPE':
        probe = 'from omnibase_bag.platform_info import describe_platform; print(describe_platform()["openblas_core"])'
        core = _run(setting, sys.executable, '-c', probe).stdout.strip()
        assert core not in ('', 'unknown'), core
        assert core == value or (value, core) in {('Prescott', 'Katmai'), ('Zen', 'Haswell')}, core  # DYNAMIC_ARCH's kernels
    elif name == 'NPY_DISABLE_CPU_FEATURES':
        probe = 'from omnibase_bag.platform_info import describe_platform; print(describe_platform()["numpy"])'
        assert 'baseline only' in _run(setting, sys.executable, '-c', probe).stdout
    elif 'fma' in FLAGS:  # glibc: its sine now comes from the build without FMA, which rounds some angles apart
        assert _run(setting, sys.executable, '-c', _PROBE).stdout != _run({}, sys.executable, '-c', _PROBE).stdout


@pytest.mark.slow  # starts processes
@pytest.mark.parametrize('setting', _settings())
def test_every_ci_bag_replays_bit_for_bit_under(setting: dict[str, str], record_property) -> None:
    if not executable('omnibase_bringup', 'verify_bag').exists():
        pytest.skip('omnibase_bringup is not installed')
    _took_effect(setting)
    result = _run(setting, str(executable('omnibase_bringup', 'verify_bag')), *BAGS, timeout=_TIMEOUT)
    record_property('verify_bag', result.stdout[-2000:])
    assert result.returncode == 0, result.stdout + result.stderr
    assert f'{len(BAGS)} bag(s): {len(BAGS)} agree, 0 differ' in result.stdout
    assert result.stdout.count('closed loop live (lockstep):') == len(BAGS) >= 3


FORBIDDEN_MATH = {'sin', 'cos', 'tan', 'asin', 'acos', 'atan', 'atan2', 'exp', 'expm1', 'log', 'log1p', 'log2',
                  'log10', 'pow', 'hypot', 'dist', 'fsum', 'sinh', 'cosh', 'tanh', 'cbrt', 'exp2'}


def _c_calls(action) -> set[str]:
    """The C functions ``action()`` calls, as ``module.name``."""
    called: set[str] = set()

    def profile(frame, event, arg) -> None:
        if event == 'c_call':
            called.add(f"{getattr(arg, '__module__', None) or type(getattr(arg, '__self__', None)).__name__}."
                       f'{arg.__name__}')
    sys.setprofile(profile)
    try:
        action()
    finally:
        sys.setprofile(None)
    return called


def test_the_recorded_path_calls_no_math_library_function_and_no_numpy() -> None:
    """One lockstep period after another as the nodes run it, bytes in and out: the simulator steps,
    reads out and serialises its state; the controller reads the joint state and odom bytes, steps
    (and redoes a step) in both command frames and packs its outputs; the simulator reads the torque."""
    from omnibase_control.command_limits import CommandLimits
    from omnibase_control.controller_messages import (ControllerStateWriter, JointStateBytes, OdometryBytes,
                                                      TorqueCommandWriter)
    from omnibase_control.inputs import JointStateReader, odometry_heading
    from omnibase_control.velocity_commands import VelocityCommand
    from omnibase_control.wheel_controller import WheelController
    from omnibase_model import BaseParameters, PidGains
    from omnibase_ros.contract import wheel_joint_names
    from omnibase_sim.description import wheel_joints
    from omnibase_sim.messages import StateMessages, read_torque_command
    from omnibase_sim.simulation import Simulation
    params = BaseParameters(wheel_friction=0.01, first_wheel_angle=0.3, wheel_axis_directions=(1, -1, 1))
    sim = Simulation(params, 1000, torque_limit=1.0, pose=(0.1, -0.2, 0.7), twist=(0.2, 0.1, 1.5))
    messages = StateMessages('', [0.001] * 6, [0.001] * 6, wheel_joints(params))
    controller = WheelController(params, PidGains(kp=0.7, ki=8.75, kd=0.002), limits=CommandLimits(
        1.0, 3.0, 2.0, 8.0, 25.0), torque_limit=1.0, derivative_time_constant=0.005)
    joint_bytes, odom_bytes, rates = JointStateBytes(), OdometryBytes(), JointStateReader(wheel_joint_names(''), 200.0)
    torque_writer, state_writer = TorqueCommandWriter('base_link'), ControllerStateWriter('base_link')

    def periods() -> None:
        for k in range(50):
            payloads = messages.serialize(sim.snapshot(), transform=True)
            stamp, orientation = odom_bytes.read(payloads.odometry)
            joint_state = joint_bytes.read(payloads.joint_state)
            measured = rates.wheel_rates(joint_state.names, joint_state.velocity)
            controller.submit(VelocityCommand(stamp, ('base_link', 'odom')[k % 2], (0.3, -0.1, 0.8)), stamp)
            step = controller.step(measured, stamp, odometry_heading(orientation), 0.005)
            step = controller.restep(stamp, odometry_heading(orientation)) or step
            pid = step.pid
            state_writer.pack(stamp, step.command, step.reference, measured, pid.error, pid.integral, pid.derivative,
                              pid.torque, pid.saturated, step.lyapunov, step.lyapunov_rate)
            sim.command(read_torque_command(torque_writer.pack(stamp, pid.torque))[1])
            sim.latch()
            for _ in range(5):
                sim.step()

    called = _c_calls(periods)
    library = sorted(name for name in called if name.startswith('math.') and name[5:] in FORBIDDEN_MATH)
    numpy = sorted(name for name in called if 'numpy' in name or name.startswith(('ndarray.', 'ufunc.')))
    assert not library and not numpy, (library, numpy)
    assert {'math.isfinite', 'math.sqrt', 'Struct.pack'} <= called, sorted(called)  # the profile saw the calls
    assert math.isfinite(sim.state[0]) and sim.steps == 250
