"""The CI bags of tests/data, replayed (a) offline through the model and the control law and (b) through
the live simulator and controller in lockstep.

Each bag is a scripted scenario recorded by ``tests/data/regenerate.sh`` (simulator, controller and
scenario player in lockstep), with the nodes' parameters in ``run_parameters.yaml``.

(a) The model's midpoint integrator, stepped with the torques the simulator applied, reproduces the
    recorded odometry within 1e-9 (m, rad, m/s); the PID law on the recorded references reproduces
    the recorded torques within 1e-12 N m. Invariants: the energy balance of the passive integrator
    holds to 1e-9 J, H equals the model's kinetic energy of the recorded twist, the wheel rates are
    E eta (perfect rolling), and V falls over the final stop.
(b) A fresh simulator and controller in lockstep, driven by the recorded cmd_vel through
    ``replay`` in lockstep, publish odometry, joint states, energy, rolling forces, torques and
    controller states equal bit for bit (every field, every float's bits) to the recorded ones, up to
    one control period after the last recorded command (``verify_bag``'s live check).
    (Serialized bytes are not compared: CDR padding bytes are not initialised.)
Both run again under every CPU setting this machine can emulate in ``test_cpu_independence.py``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ros_harness import executable

pytest.importorskip('rclpy')

DATA = Path(__file__).resolve().parent / 'data'
BAGS = sorted(path.parent for path in DATA.glob('*/metadata.yaml'))
POSITION_TOLERANCE = 1e-9  # m, rad, m/s: the offline model against the recording
TORQUE_TOLERANCE = 1e-12  # N m: the offline PID law against the recording
ENERGY_TOLERANCE = 1e-9  # J: passivity of the midpoint integrator, (H - H0) - (supplied - dissipated)


def _load(bag: Path):
    from omnibase_bag.reader import BagReader
    from omnibase_bag.run_parameters import read_run_parameters
    from omnibase_bag.series import read_series
    reader = BagReader(bag)
    return reader, read_series(reader), read_run_parameters(bag)


def _base_parameters(values: dict):
    from omnibase_model import BaseParameters
    return BaseParameters.from_mapping({name: values[name] for name in (
        'wheel_radius', 'base_radius', 'base_mass', 'base_inertia', 'wheel_inertia', 'wheel_friction')})


def test_the_ci_bags_exist_and_are_small() -> None:
    assert len(BAGS) >= 3, f'no CI bags in {DATA}; run tests/data/regenerate.sh'
    for bag in BAGS:
        assert sum(path.stat().st_size for path in bag.iterdir()) < 1_000_000, bag


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_offline_model_reproduces_the_recorded_odometry(bag: Path) -> None:
    from omnibase_bag.offline import replay_model
    _, run, parameters = _load(bag)
    sim = parameters['simulator']
    replay = replay_model(run, _base_parameters(sim), sim['physics_rate'], sim['publish_rate'])
    assert len(replay.t) == len(run.get('odom')) > 200
    assert replay.max_position_error <= POSITION_TOLERANCE
    assert replay.max_yaw_error <= POSITION_TOLERANCE
    assert replay.max_twist_error <= POSITION_TOLERANCE
    assert np.max(np.abs(run.get('odom')['twist'])) > 0.1, 'the base did not move: nothing was tested'


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_offline_control_law_reproduces_the_recorded_torques(bag: Path) -> None:
    from omnibase_bag.offline import replay_pid
    from omnibase_model.pid import PidGains
    _, run, parameters = _load(bag)
    ctl = parameters['controller']
    replay = replay_pid(run, PidGains(kp=ctl['kp'], ki=ctl['ki'], kd=ctl['kd']), ctl['max_wheel_torque'],
                        ctl['anti_windup'], ctl['derivative_time_constant'], 1.0 / ctl['control_rate'])
    assert replay.max_torque_error <= TORQUE_TOLERANCE
    assert np.max(np.abs(replay.torque)) > 0.05, 'no torque: nothing was tested'


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_the_ci_bags_torques_come_out_bit_for_bit(bag) -> None:
    """The recorded cmd_vel, joint states and odom orientations of each CI bag, fed as the lockstep node feeds
    them (verify_bag's offline check: commands stamped <= the state, dt from the state stamps, the first
    1 / control_rate, the heading of the orientation), give every recorded wheel torque in every bit."""
    from omnibase_bringup.verify_bag import check_control_law
    _, run, parameters = _load(bag)
    check = check_control_law(run, parameters['controller'])
    assert check.first_difference is None, check.first_difference.describe()
    recorded = set(run.get('wheel_torque_cmd').stamp_ns.tolist())
    assert check.compared == len(recorded) > 200  # one answer per state, the shutdown zero repeats a stamp


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
def test_invariants_hold_along_the_recording(bag: Path) -> None:
    from omnibase_model import chassis_to_wheel_rates, chassis_to_world, mass_matrix
    _, run, parameters = _load(bag)
    params = _base_parameters(parameters['simulator'])
    odom, energy, joints, state = (run.get(n) for n in ('odom', 'energy', 'joint_states', 'controller_state'))
    hamiltonian, supplied, dissipated = (energy[name] for name in ('hamiltonian', 'supplied_energy',
                                                                   'dissipated_energy'))
    balance = (hamiltonian - hamiltonian[0]) - ((supplied - supplied[0]) - (dissipated - dissipated[0]))
    assert np.max(np.abs(balance)) <= ENERGY_TOLERANCE  # passivity, Sec. III-D
    mass = mass_matrix(params)
    for k in range(len(odom)):
        qdot = chassis_to_world(odom['yaw'][k], odom['twist'][k])  # (1)
        assert energy['hamiltonian'][k] == pytest.approx(0.5 * qdot @ mass @ qdot, rel=1e-9, abs=1e-15)  # (19)
        assert joints['velocity'][k] == pytest.approx(chassis_to_wheel_rates(params, odom['twist'][k]),
                                                      abs=1e-9)  # Omega_r = E eta, (1)-(3)
    # over the final stop (zero command from the last command change on) V falls
    commands = run.get('cmd_vel')
    moving = np.nonzero(np.any(commands['twist'] != 0.0, axis=1))[0]
    stop_start = commands.t[moving[-1] + 1]
    in_stop = (state.t >= stop_start) & (state.t <= commands.t.max())
    lyapunov = state['lyapunov'][in_stop]
    assert len(lyapunov) >= 40 and lyapunov[-1] < 0.5 * lyapunov[0]


@pytest.mark.parametrize('bag', BAGS, ids=[bag.name for bag in BAGS])
@pytest.mark.slow  # starts processes
def test_live_lockstep_replay_reproduces_every_output_bit_for_bit(test_node, bag: Path) -> None:
    """verify_bag's live check: odometry, joint states, energy, rolling forces, torques and controller
    states of a fresh lockstep run, every field's bits, up to one control period after the last command."""
    for package, name in (('omnibase_sim', 'simulator'), ('omnibase_control', 'controller')):
        if not executable(package, name).exists():
            pytest.skip(f'{package} {name} is not installed')
    from omnibase_bag.compare import compare_messages
    from omnibase_bringup.verify_bag import LIVE_TOPICS, live_lockstep_run, recorded_messages
    reader, run, parameters = _load(bag)
    period = 10**9 // parameters['simulator']['publish_rate']
    end = int(run.get('cmd_vel').stamp_ns.max()) + period  # the last command's effect
    topics = {topic: reader.topics[topic].type for topic in LIVE_TOPICS}
    recorded = recorded_messages(reader, topics)
    assert sorted({stamp for stamp, _ in recorded['/odom'] if stamp <= end}) == list(range(0, end + 1, period))
    assert any(run.get('controller_state')['command'][0]), 'the recording starts with a zero command: regenerate it'
    live = live_lockstep_run(test_node, bag, topics, end)
    comparison = compare_messages(recorded, live.messages, end)
    assert comparison.equal, (f'{comparison.first_difference.describe()}; equal up to {comparison.last_equal_ns} ns'
                              f'\n{live.logs[-3000:]}')
    assert comparison.compared == {topic: end // period + 1 for topic in LIVE_TOPICS}
