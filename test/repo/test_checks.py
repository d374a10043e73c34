# SPDX-License-Identifier: Apache-2.0
"""The project's static checks run as tests: ruff, mypy --strict on the pure core, licence headers.

The rule sets live in ruff.toml and setup.cfg ([mypy]); `make test` runs them with the rest.
Both tools come from the ``test`` extra (setup.py), installed next to the running interpreter.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from support.paths import REPO, executable

SOURCES = ('msm_ros', 'test', 'benchmarks', 'setup.py')
SPDX = '# SPDX-License-Identifier: Apache-2.0'


def _python_files() -> list[Path]:
    files = [REPO / 'setup.py']
    for folder in SOURCES[:-1]:
        files += sorted((REPO / folder).rglob('*.py'))
    return files


def _ruff(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([executable('ruff'), 'check', '--no-cache', *args], cwd=REPO,
                          input=stdin, capture_output=True, text=True)


def _mypy(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'mypy', *args], cwd=REPO, capture_output=True,
                          text=True)


def test_ruff_finds_nothing_with_the_projects_rule_set():
    result = _ruff(*SOURCES)
    assert result.returncode == 0, result.stdout + result.stderr


def test_ruff_config_selects_the_stated_rule_families():
    # one violation per family the project states (E, F, W, I with msm_ros first-party, B, UP)
    planted = ('import msm_ros\n'           # I001: first-party before third-party
               'import numpy\n'
               'from typing import List\n'  # UP035 (typing.List); F401: all three unused
               '\n'
               '\n'
               'def f(x=[]):\n'             # B006 mutable default
               '    return x == None \n')   # E711, W291 trailing whitespace
    result = _ruff('--output-format', 'concise', '--stdin-filename', 'msm_ros/planted.py',
                   '-', stdin=planted)
    found = {line.split(': ', 1)[1].split()[0] for line in result.stdout.splitlines()
             if line.startswith('msm_ros/planted.py:')}
    assert {'I001', 'UP035', 'F401', 'B006', 'E711', 'W291'} <= found, result.stdout


def test_mypy_strict_passes_on_the_pure_core():
    result = _mypy()
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy_config_is_strict(tmp_path):
    planted = tmp_path / 'planted.py'
    planted.write_text('def scale(x, factor: float):\n    return x * factor\n')
    result = _mypy('--cache-dir', str(tmp_path / 'cache'), str(planted))
    assert result.returncode == 1, result.stdout + result.stderr
    assert '[no-untyped-def]' in result.stdout, result.stdout


def test_every_python_file_carries_the_apache_spdx_header():
    missing = [str(path.relative_to(REPO)) for path in _python_files()
               if SPDX not in path.read_text().splitlines()[:3]]
    assert not missing, f'no "{SPDX}" in the first three lines of {missing}'
