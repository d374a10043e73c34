# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``python -m msm_ros.apps.docs``: the parameter tables in docs/ written from the specs.

Every block ``<!-- params:NODE -->`` … ``<!-- /params -->`` of a docs page becomes the table of
NODE's specs (what ``ros2 param describe`` shows); ``--check`` writes nothing and exits 1 with a
diff when a table is stale. ``--paper TEX`` checks the equation table of docs/physics.md against
the numbers :func:`numbered_equations` counts in the LaTeX source. Run from the repository root
(``--docs`` names another folder). Exit status: 0 in step (or rewritten), 1 out of step, 2 a
malformed block or a missing file.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from msm_ros.errors import MsmError

__all__ = ['DocsError', 'Equation', 'EquationRow', 'spec_lists', 'parameter_table',
           'render', 'out_of_step', 'numbered_equations', 'equation_table', 'main']

_BLOCK = re.compile(r'(<!-- params:(?P<node>[\w-]+) -->\n)(?P<body>.*?)(<!-- /params -->)',
                    re.S)
_OPEN = re.compile(r'<!-- params:(?P<node>[^ ]*) -->')
_EQUATIONS = re.compile(r'<!-- equations -->\n(?P<body>.*?)<!-- /equations -->', re.S)


class DocsError(MsmError, ValueError):
    """A docs page whose generated blocks cannot be found or filled (names the file)."""


def spec_lists() -> dict[str, Sequence[Any]]:
    """The parameter specs of each node, by the name of its ``params:`` markers.

    (the one place that knows where the specs live).
    """
    from msm_ros.allocator.parameters import allocator_specs
    from msm_ros.bag.parameters import logger_specs
    from msm_ros.controller.parameters import controller_specs
    from msm_ros.servo.spec import MANAGED
    from msm_ros.simulator.parameters import simulator_specs
    return {'controller': [*controller_specs(), MANAGED], 'simulator': simulator_specs(),
            'logger': logger_specs(), 'allocator': [*allocator_specs(), MANAGED]}


# -- parameter tables -------------------------------------------------------------------

def _type_name(value: Any) -> str:
    """The ROS parameter type a default declares (rclpy infers it from the value)."""
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, str):
        return 'string'
    if isinstance(value, (list, tuple)):
        return _type_name(value[0]) + '[]' if value else 'array'
    name = getattr(value, 'name', '')  # rclpy Parameter.Type, e.g. STRING_ARRAY
    if name.endswith('_ARRAY'):
        return {'STRING': 'string', 'DOUBLE': 'double', 'INTEGER': 'integer',
                'BOOL': 'bool'}.get(name[:-len('_ARRAY')], name.lower()) + '[]'
    return name.lower() or type(value).__name__


def _literal(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return value if value else '""'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_literal(v) for v in value) + ']'
    if getattr(value, 'name', '').endswith('_ARRAY'):  # declared by type: starts empty
        return '[]'
    return repr(value)


def _value(value: Any) -> str:
    """A default as a params file would spell it, in backticks."""
    return f'`{_literal(value)}`'


def _number(value: float) -> str:
    if isinstance(value, int):  # an integer range: exact, its open end (int64 max) as inf
        return 'inf' if value >= 2 ** 63 - 1 else str(value)
    return f'{value:g}'


def _ranges(spec: Any) -> str:
    parts = []
    for field in ('floating_point_range', 'integer_range'):
        bounds = getattr(spec, field, None)
        if bounds is not None:
            low, high, *step = bounds
            text = f'[{_number(low)}, {_number(high)}]'
            if step and step[0]:
                text += f' step {_number(step[0])}'
            parts.append(text)
    if getattr(spec, 'constraints', ''):
        parts.append(spec.constraints)
    return '; '.join(parts)


def _cell(text: str) -> str:
    """Markdown-safe table cell: no raw pipes, tags or emphasis markers."""
    return (text.replace('\\', '\\\\').replace('|', '\\|').replace('<', '&lt;')
            .replace('>', '&gt;').replace('*', '\\*').replace('\n', ' '))


def parameter_table(specs: Sequence[Any]) -> str:
    """The Markdown table of ``specs``, one row per parameter in declaration order."""
    rows = ['| name | type | default | range / constraints | read-only | description |',
            '|---|---|---|---|---|---|']
    for spec in specs:
        rows.append(f'| `{spec.name}` | {_type_name(spec.default)} | {_value(spec.default)} '
                    f'| {_cell(_ranges(spec))} | {"yes" if spec.read_only else "no"} '
                    f'| {_cell(spec.description)} |')
    return '\n'.join(rows) + '\n'


def render(text: str, tables: Mapping[str, str], *, source: str = '<text>') -> str:
    """``text`` with every ``params:`` block holding the table of its node.

    Raises:
        DocsError: a block names a node that has no table, or is not closed.
    """
    opened = [m.group('node') for m in _OPEN.finditer(text)]
    closed = [m.group('node') for m in _BLOCK.finditer(text)]
    if opened != closed:
        raise DocsError(f'{source}: a <!-- params:NODE --> block is not closed by '
                        f'<!-- /params --> (opened {opened}, closed {closed})')
    for node in closed:
        if node not in tables:
            raise DocsError(f'{source}: unknown node {node!r} in <!-- params:{node} -->; '
                            f'known: {", ".join(sorted(tables))}')
    return _BLOCK.sub(lambda m: m.group(1) + tables[m.group('node')] + m.group(4), text)


def out_of_step(folder: Path, tables: Mapping[str, str] | None = None
                ) -> dict[Path, tuple[str, str]]:
    """The pages of ``folder`` whose ``params:`` blocks differ from the specs.

    ``{page: (current text, generated text)}`` for the pages of ``folder`` whose ``params:`` blocks
    differ from the specs (``tables`` defaults to every node's).
    """
    if tables is None:
        tables = {node: parameter_table(specs) for node, specs in spec_lists().items()}
    changed = {}
    for page in sorted(folder.glob('*.md')):
        text = page.read_text(encoding='utf-8')
        generated = render(text, tables, source=str(page))
        if generated != text:
            changed[page] = (text, generated)
    return changed


# -- the paper's equation numbers -------------------------------------------------------

@dataclass(frozen=True)
class Equation:
    """One numbered line of the paper: its printed number and the labels that point at it."""

    number: int
    labels: tuple[str, ...]
    environment: str


_DISPLAY = re.compile(
    r'\\begin\{(?P<env>equation|eqnarray|align|gather|multline|flalign|alignat)(?P<star>\*?)\}'
    r'(?P<body>.*?)\\end\{(?P=env)(?P=star)\}', re.S)
_SINGLE_LINE = {'equation', 'multline'}
_TOKEN = re.compile(r'\\begin\{[^}]*\}|\\end\{[^}]*\}|\\\\|(?<!\\)[{}]')
_LABEL = re.compile(r'\\label\{([^}]*)\}')
_CELL_SPLIT = re.compile(r'(?<!\\)\|')  # a table row's cells; \| is a pipe in a cell


def _rows(body: str) -> list[str]:
    r"""The lines of a multi-line display.

    Split at ``\\`` outside braces and nested environments (a matrix's rows are not lines of the
    display).
    """
    rows, depth, start = [], 0, 0
    for token in _TOKEN.finditer(body):
        text = token.group()
        if text.startswith('\\begin') or text == '{':
            depth += 1
        elif text.startswith('\\end') or text == '}':
            depth -= 1
        elif depth == 0:
            rows.append(body[start:token.start()])
            start = token.end()
    rows.append(body[start:])
    return rows


def numbered_equations(tex: str) -> list[Equation]:
    r"""The numbered equations of a LaTeX source, in order.

    Rule: in document order, an ``equation`` (or ``multline``) is one number, and each line
    of an ``eqnarray``/``align``/``gather`` is one, unless it carries ``\nonumber`` or
    ``\notag``; starred environments and comments count for nothing; a ``\label`` on an
    unnumbered line names the next number (LaTeX's counter has not moved yet).
    """
    tex = re.sub(r'(?<!\\)%.*', '', tex)
    equations: list[Equation] = []
    number = 0
    for display in _DISPLAY.finditer(tex):
        if display.group('star'):
            continue
        env, body = display.group('env'), display.group('body')
        pending: list[str] = []
        for row in [body] if env in _SINGLE_LINE else _rows(body):
            pending += _LABEL.findall(row)
            if '\\nonumber' in row or '\\notag' in row:
                continue
            number += 1
            equations.append(Equation(number, tuple(pending), env))
            pending = []
        if pending:  # labels after the last numbered line of the display
            equations.append(Equation(number + 1, tuple(pending), env))
    return equations


@dataclass(frozen=True)
class EquationRow:
    """One row of the docs' equation table."""

    number: int
    label: str | None
    cited_as: tuple[str, ...]


def _names(cell: str) -> tuple[str, ...]:
    return tuple(re.findall(r'`([^`]+)`', cell))


def equation_table(text: str) -> list[EquationRow]:
    """The rows of the ``<!-- equations -->`` table in ``text``: (n), label, cited as, ….

    Raises:
        DocsError: there is no such table.
    """
    match = _EQUATIONS.search(text)
    if match is None:
        raise DocsError('no <!-- equations --> … <!-- /equations --> table')
    rows = []
    for line in match.group('body').splitlines():
        cells = [cell.strip() for cell in _CELL_SPLIT.split(line.strip().strip('|'))]
        number = re.fullmatch(r'\((\d+)\)', cells[0]) if cells else None
        if number is None:
            continue  # header, rule or blank line
        labels = _names(cells[1])
        rows.append(EquationRow(int(number.group(1)), labels[0] if labels else None,
                                _names(cells[2])))
    return rows


def _paper_mismatches(tex: str, rows: Sequence[EquationRow]) -> list[str]:
    expected = {label: eq.number for eq in numbered_equations(tex) for label in eq.labels}
    found = {row.label: row.number for row in rows if row.label is not None}
    problems = [f'{label}: table says ({found.get(label)}), the paper numbers it ({number})'
                for label, number in expected.items() if found.get(label) != number]
    problems += [f'{label}: in the table, not a label of the paper'
                 for label in found if label not in expected]
    return problems


# -- command line -----------------------------------------------------------------------

def _parse(argv: Sequence[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='python -m msm_ros.apps.docs',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--docs', type=Path, default=Path('docs'),
                        help='folder of the Markdown pages (default: ./docs)')
    parser.add_argument('--check', action='store_true',
                        help='write nothing; exit 1 with a diff if a table is out of step')
    parser.add_argument('--paper', type=Path, default=None,
                        help="the paper's LaTeX source: check the equation numbers of "
                        'physics.md against it')
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the docs check or update; returns the exit status."""
    options = _parse(sys.argv[1:] if argv is None else argv)
    try:
        if not options.docs.is_dir():
            raise DocsError(f'no docs folder {options.docs} (run from the repository root '
                            'or give --docs)')
        changed = out_of_step(options.docs)
        problems = []
        if options.paper is not None:
            rows = equation_table((options.docs / 'physics.md').read_text(encoding='utf-8'))
            problems = _paper_mismatches(options.paper.read_text(encoding='utf-8'), rows)
    except (DocsError, OSError) as err:
        print(f'docs: error: {err}', file=sys.stderr)
        return 2
    for page, (current, generated) in changed.items():
        if options.check:
            sys.stdout.writelines(difflib.unified_diff(
                current.splitlines(keepends=True), generated.splitlines(keepends=True),
                f'{page} (as written)', f'{page} (from the specs)'))
        else:
            page.write_text(generated, encoding='utf-8')
            print(f'docs: rewrote the parameter tables of {page}')
    for problem in problems:
        print(f'docs: equation table: {problem}', file=sys.stderr)
    if options.check and changed:
        print('docs: parameter tables out of step with the specs; run '
              'python -m msm_ros.apps.docs', file=sys.stderr)
    return 1 if (options.check and changed) or problems else 0


if __name__ == '__main__':
    sys.exit(main())
