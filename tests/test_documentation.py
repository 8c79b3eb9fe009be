"""The repository documents itself: the paper is cited by title and summarised in docs/model.md,
never by a path outside the repository."""
from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER_TITLE = 'Concurrent Application of Energy-Based Modeling Methodologies'


def _tracked_files() -> list[Path]:
    names = subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [ROOT / name for name in names.splitlines() if (ROOT / name).is_file()]


def test_no_file_points_outside_the_repository() -> None:
    outside = ('/work/' + 'shared', 'shared/' + 'seed', 'shared/' + 'paper.md')
    offenders = []
    for path in _tracked_files():
        try:
            text = path.read_text(encoding='utf-8')
        except (UnicodeDecodeError, OSError):
            continue  # binary files (bags, figures)
        offenders += [f'{path.relative_to(ROOT)}: {marker}' for marker in outside if marker in text]
    assert not offenders, offenders


def test_the_model_summary_is_linked_and_cites_the_paper() -> None:
    summary = (ROOT / 'docs' / 'model.md').read_text(encoding='utf-8')
    assert PAPER_TITLE in summary
    assert '## Erratum' in summary and '3 J_r L^2 / r^2' in summary
    assert '(docs/model.md)' in (ROOT / 'README.md').read_text(encoding='utf-8')
