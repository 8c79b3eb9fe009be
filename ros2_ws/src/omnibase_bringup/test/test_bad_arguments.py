"""Bad input to the demo, the regeneration and the suite ends at once in one line naming it.

Each case runs the tool's ``main()`` with node start-up made impossible: a tool that got as far as
starting a node fails the test instead of waiting for it.
"""
from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip('rclpy')

from omnibase_bringup import demo, orchestration, regenerate, suite  # noqa: E402

SCENARIO = 'segments:\n  - duration: 0.5\n    linear: [0.2, 0.0]\n'


@pytest.fixture(autouse=True)
def no_node_starts(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError('a node was started despite the bad input')

    monkeypatch.setattr(orchestration.ClosedLoopRun, '__enter__', refuse)
    monkeypatch.setattr(orchestration, 'NodeProcess', refuse)
    monkeypatch.setattr(suite, 'run_nodes', refuse)


def _exit_code(main, argv: list[str]) -> int:
    """The exit code of a tool's ``main()``, returned or raised as SystemExit (argparse)."""
    try:
        return main(argv)
    except SystemExit as ended:
        return ended.code


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    captured = capsys.readouterr()
    assert captured.out == ''
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    return lines[0]


@pytest.fixture
def not_a_folder(tmp_path: Path) -> Path:
    path = tmp_path / 'a_file'
    path.write_text('')
    return path


def _demo_cases(tmp_path: Path, not_a_folder: Path) -> dict[str, tuple[list[str], str]]:
    (tmp_path / 'existing').mkdir()
    (tmp_path / 'folder.yaml').mkdir()
    (tmp_path / 'broken.yaml').write_text('segments: [duration: 1.0\n')
    (tmp_path / 'good.yaml').write_text(SCENARIO)
    good = str(tmp_path / 'good.yaml')
    return {
        'unknown scenario': (['--scenario', 'no_such_scenario'], "'no_such_scenario'"),
        'missing scenario file': (['--scenario', str(tmp_path / 'none.yaml')], 'none.yaml: cannot read'),
        'unreadable scenario file': (['--scenario', str(tmp_path / 'folder.yaml')], 'folder.yaml: cannot read'),
        'invalid scenario file': (['--scenario', str(tmp_path / 'broken.yaml')], 'broken.yaml: not valid YAML'),
        'existing output': (['--scenario', good, '--output', str(tmp_path / 'existing')], 'existing: exists already'),
        'unwritable output': (['--scenario', good, '--output', str(not_a_folder / 'run')], 'run: cannot be created'),
        'bad timeout': (['--timeout', '-1'], '--timeout'),
        'unknown option': (['--scenarios', 'square'], '--scenarios'),
    }


@pytest.mark.parametrize('case', ['unknown scenario', 'missing scenario file', 'unreadable scenario file',
                                  'invalid scenario file', 'existing output', 'unwritable output',
                                  'bad timeout', 'unknown option'])
def test_the_demo_names_bad_input_before_any_node_starts(case: str, tmp_path: Path, not_a_folder: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    argv, named = _demo_cases(tmp_path, not_a_folder)[case]
    assert _exit_code(demo.main, argv) in (1, 2)
    line = _one_line(capsys)
    assert line.startswith('omnibase demo: ') and named in line, line


def test_regenerate_names_bad_input_before_any_node_starts(tmp_path: Path, not_a_folder: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / 'good.yaml').write_text(SCENARIO)
    (tmp_path / 'out' / 'good').mkdir(parents=True)
    (tmp_path / 'out' / 'good' / 'notes.txt').write_text('not a bag')
    cases = {
        'no_such_scenario': ['no_such_scenario', '-o', str(tmp_path)],
        'good: exists and is not a bag': [str(tmp_path / 'good.yaml'), '-o', str(tmp_path / 'out')],
        'a_file: not a directory': [str(tmp_path / 'good.yaml'), '-o', str(not_a_folder)],
    }
    for named, argv in cases.items():
        assert _exit_code(regenerate.main, argv) == 1
        line = _one_line(capsys)
        assert line.startswith('regenerate: ') and named in line, line


@pytest.mark.parametrize('argv, named', [(['--nodes', 'simulator', 'teleop'], "'teleop'"),
                                         (['--nodes', 'controller', 'controller'], 'named twice'),
                                         (['--executor', 'events'], "'events'")])
def test_the_suite_names_bad_arguments(argv: list[str], named: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert _exit_code(suite.main, ['suite', *argv, '--ros-args', '-p', 'use_sim_time:=false']) == 2
    line = _one_line(capsys)
    assert line.startswith('suite: ') and named in line, line
