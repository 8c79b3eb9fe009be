"""The README shows what the code does: its parameter tables are the nodes' declarations."""
from __future__ import annotations

import importlib.util

import pytest

from ros_harness import ROOT


def _generator():
    spec = importlib.util.spec_from_file_location('parameter_tables', ROOT / 'tools' / 'parameter_tables.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_parameter_tables_match_the_declarations() -> None:
    pytest.importorskip('rclpy')
    tables = _generator()
    assert tables.current_section(tables.README.read_text()) == tables.readme_section(), \
        'README parameter tables are stale: run tools/parameter_tables.py'


def test_readme_names_the_two_commands_and_ci_runs_the_test_one() -> None:
    readme = (ROOT / 'README.md').read_text()
    assert './omnibase.sh demo' in readme and './omnibase.sh test' in readme
    ci = [line for line in (ROOT / '.ci' / 'run').read_text().splitlines()
          if line.strip() and not line.lstrip().startswith('#')]
    assert ci[-1].strip() == './omnibase.sh test'


def _paragraph(readme: str, start: str) -> str:
    begin = readme.index(start)
    return readme[begin:readme.index('\n\n', begin)]


def test_the_demo_options_the_readme_names_are_the_demos() -> None:
    """Each `--option` of the README's Options paragraph is one the demo takes, and each of the demo's is
    named in the README."""
    import re
    pytest.importorskip('rclpy')
    from omnibase_bringup import demo
    readme = (ROOT / 'README.md').read_text()
    named = set(re.findall(r'`(--[a-z-]+)', _paragraph(readme, 'Options: `--scenario')))
    options = {option for action in demo.parser()._actions for option in action.option_strings
               if option.startswith('--') and option != '--help'}
    assert named <= options, named - options
    assert all(f'`{option}' in readme for option in options), [o for o in options if f'`{o}' not in readme]


def test_the_simulated_hardware_the_readme_describes_is_the_shipped_file() -> None:
    """The sensors and watchdog the README gives for simulate_hardware:=true and --hardware-like."""
    import yaml
    values = yaml.safe_load((ROOT / 'ros2_ws' / 'src' / 'omnibase_bringup' / 'config' / 'simulated_hardware.yaml')
                            .read_text())['/**/simulator']['ros__parameters']
    text = _paragraph((ROOT / 'README.md').read_text(), '`hardware:=true` starts the controller')
    assert f"({values['encoder_resolution']}-count encoders" in text
    assert f"{values['joint_state_noise']} rad/s noise, {values['joint_state_delay'] * 1000:g} ms delay" in text
    assert values['command_timeout_action'] == 'brake' and 'brake watchdog' in text
    assert values['steps_per_wakeup'] == 1
