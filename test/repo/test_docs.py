# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The README and docs/: a short guide, tables generated from the specs, valid links, and an
equation table that covers every label the code cites."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from types import SimpleNamespace

import pytest

from msm_ros.apps import docs
from support.paths import REPO

DOCS = REPO / 'docs'
PAGES = [REPO / 'README.md', *sorted(DOCS.glob('*.md'))]
_NODE_OF_PREFIX = {'simulator': 'simulator', 'msm_controller': 'controller',
                   'mcap_logger': 'logger'}


def _code_lines(markdown: str) -> list[str]:
    """The non-empty, non-comment lines of the fenced code blocks, in order."""
    lines, fenced = [], False
    for line in markdown.splitlines():
        if line.startswith('```'):
            fenced = not fenced
        elif fenced and line.strip() and not line.lstrip().startswith('#'):
            lines.append(line.strip())
    return lines


def test_readme_is_at_most_12_kb():
    assert (REPO / 'README.md').stat().st_size <= 12 * 1024


def test_readme_opens_with_make_demo_then_make_test():
    readme = (REPO / 'README.md').read_text(encoding='utf-8')
    assert _code_lines(readme)[:2] == ['make demo', 'make test']


def test_parameter_tables_in_docs_agree_with_the_specs(capsys):
    assert docs.main(['--docs', str(DOCS), '--check']) == 0, capsys.readouterr().out


def test_every_node_has_its_generated_table_in_parameters_md():
    text = (DOCS / 'parameters.md').read_text(encoding='utf-8')
    for node in docs.spec_lists():
        assert f'<!-- params:{node} -->\n| name |' in text, node


def test_check_fails_on_a_stale_table_and_a_rewrite_restores(tmp_path, capsys):
    page = tmp_path / 'parameters.md'
    shutil.copy(DOCS / 'parameters.md', page)
    original = page.read_text(encoding='utf-8')
    page.write_text(original.replace('| `gain` | double | `0.1` |', '| `gain` | double | `0.2` |'),
                    encoding='utf-8')
    assert docs.main(['--docs', str(tmp_path), '--check']) == 1
    out = capsys.readouterr().out
    assert '-| `gain` | double | `0.2` |' in out and '+| `gain` | double | `0.1` |' in out
    assert docs.main(['--docs', str(tmp_path)]) == 0
    assert page.read_text(encoding='utf-8') == original
    assert docs.main(['--docs', str(tmp_path), '--check']) == 0


def test_render_refuses_an_unclosed_block():
    with pytest.raises(docs.DocsError, match='not closed'):
        docs.render('<!-- params:controller -->\n| old |\n', {'controller': '| t |\n'})


def test_render_refuses_an_unknown_node():
    with pytest.raises(docs.DocsError, match="unknown node 'plant'"):
        docs.render('<!-- params:plant -->\n<!-- /params -->', {'controller': '| t |\n'})


def test_table_row_shows_type_default_ranges_escaped():
    # a spec of either version: without integer_range (today) or with it (the pure module)
    spec = SimpleNamespace(name='depth', default=5, description='|x| <name> a*b', read_only=True,
                           constraints='a | b', floating_point_range=None,
                           integer_range=(1, 1000, 0))
    old = SimpleNamespace(name='rate', default=[0.5, 1.0], description='Hz', read_only=False,
                          constraints='', floating_point_range=(0.0, 1e4))
    rows = docs.parameter_table([spec, old]).splitlines()
    assert rows[2] == ('| `depth` | integer | `5` | [1, 1000]; a \\| b | yes '
                       '| \\|x\\| &lt;name&gt; a\\*b |')
    assert rows[3] == '| `rate` | double[] | `[0.5, 1.0]` | [0, 10000] | no | Hz |'


def test_equations_are_numbered_per_eqnarray_line():
    tex = r"""
    \begin{equation} a \label{A} \end{equation}
    \begin{equation*} not numbered \end{equation*}
    % \begin{equation} commented out \end{equation}
    \begin{eqnarray} b &=& c \nonumber \\ &=& d \label{B} \\
      e &=& \left(\begin{array}{c} 1 \\ 2 \end{array}\right) \label{C} \end{eqnarray}
    \begin{eqnarray} \label{D} f &=& g \nonumber \end{eqnarray}
    \begin{equation} h \end{equation}
    """
    numbered = docs.numbered_equations(tex)
    assert [(eq.number, eq.labels) for eq in numbered] == [
        (1, ('A',)), (2, ('B',)), (3, ('C',)), (4, ('D',)), (4, ())]


def _equation_rows() -> list[docs.EquationRow]:
    return docs.equation_table((DOCS / 'physics.md').read_text(encoding='utf-8'))


def test_equation_table_lists_the_papers_36_numbers_in_order():
    assert [row.number for row in _equation_rows()] == list(range(1, 37))


#: The paper's LaTeX source: $MSM_PAPER_TEX, else the project's shared/seed copy beside the
#: repository (where CI lays it).
PAPER_TEX = Path(os.environ.get('MSM_PAPER_TEX')
                 or REPO.parent / 'shared' / 'seed' / '000_25a6ef6ce81c2a32.txt')


@pytest.mark.skipif(not PAPER_TEX.is_file(), reason=f'no paper source at {PAPER_TEX}')
def test_equation_table_numbers_are_those_of_the_latex_source():
    tex = PAPER_TEX.read_text(encoding='utf-8')
    expected = {label: eq.number for eq in docs.numbered_equations(tex) for label in eq.labels}
    assert {row.label: row.number for row in _equation_rows() if row.label} == expected


_CITATIONS = (re.compile(r'eq\. ([A-Za-z0-9.]+)'),  # eq. tau.servo.L
              re.compile(r'\b(eq0\d\d[A-Za-z0-9.]*)'))  # eq022, eq021.Delta.p


def _cited_labels() -> set[str]:
    cited = set()
    for path in (REPO / 'msm_ros').rglob('*.py'):
        text = path.read_text(encoding='utf-8')
        for pattern in _CITATIONS:
            cited |= {match.rstrip('.') for match in pattern.findall(text)}
        for listed in re.findall(r'eqs\. ((?:[A-Za-z0-9.]+, )+[A-Za-z0-9.]+)', text):
            cited |= {name.rstrip('.') for name in listed.split(', ')}
    return cited


def test_every_equation_label_cited_is_in_the_table():
    names = {name for row in _equation_rows() for name in row.cited_as}
    cited = _cited_labels()
    assert {'tau.servo.L', 'MPdotL', '016'} <= cited  # the search finds the citations
    assert cited - names == set()


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    return re.sub(r'[^\w\- ]', '', heading.strip().replace('`', '').lower()).replace(' ', '-')


def _anchors(path: Path) -> set[str]:
    return {_slug(m) for m in re.findall(r'^#+ (.+)$', path.read_text(encoding='utf-8'), re.M)}


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_relative_links_point_at_existing_files_and_headings(page):
    text = page.read_text(encoding='utf-8')
    links = re.findall(r'\[[^\]]*\]\(([^)\s]+)\)', text)
    for link in links:
        if re.match(r'[a-z]+:', link):
            continue  # http(s), mailto: not checked offline
        target, _, anchor = link.partition('#')
        path = (page.parent / target).resolve() if target else page
        assert path.exists(), f'{page.name}: {link} points at a missing file'
        if anchor:
            assert anchor in _anchors(path), f'{page.name}: {link} has no such heading'


def test_parameters_set_in_the_documented_commands_exist():
    specs = {node: {spec.name for spec in lists} for node, lists in docs.spec_lists().items()}
    every = set().union(*specs.values())
    found = 0
    for page in PAGES:
        for prefix, name in re.findall(r'-p (?:([a-z_]+):)?([a-z_]+):=',
                                      page.read_text(encoding='utf-8')):
            known = specs[_NODE_OF_PREFIX[prefix]] if prefix else every
            assert name in known, f'{page.name}: -p {prefix + ":" if prefix else ""}{name}'
            found += 1
    assert found > 20


def test_performance_page_keeps_one_bench_table():
    text = (DOCS / 'performance.md').read_text(encoding='utf-8')
    assert text.count('<!-- bench:begin -->') == text.count('<!-- bench:end -->') == 1
    table = text[text.index('<!-- bench:begin -->'):text.index('<!-- bench:end -->')]
    assert '| figure | value | spread | baseline | ratio | target | met |' in table
