# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""What a campaign writes: one row per run (CSV, Parquet with pyarrow) and summary.json.

A row is the case's fields (vectors as ``NAME_1..3``) then its results, floats written with
``repr`` so that a file reads back bit for bit (the campaign resumes from its partition files);
summary.json holds the statistics for all runs and per value of each grid axis. The columns and
figures: docs/campaigns.md (Outputs).
"""

from __future__ import annotations

import csv
import importlib
import io
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from msm_ros.campaign.schema import ALIGNED_DEG, CASE_FIELDS, RESULT_FIELDS, Case
from msm_ros.campaign.spec import VECTOR_FIELDS, Campaign, field_value

__all__ = ['CASE_COLUMNS', 'COLUMNS', 'case_row', 'csv_text', 'write_atomic', 'read_results',
           'write_runs', 'summarize_runs', 'write_summary', 'QUANTILES', 'has_parquet']

#: The input columns of runs.csv (vector fields split in components).
CASE_COLUMNS = tuple(column for name in CASE_FIELDS for column in (
    [f'{name}_{i}' for i in (1, 2, 3)] if name in VECTOR_FIELDS else [name]))
COLUMNS = (*CASE_COLUMNS, *RESULT_FIELDS)
#: The quantiles summary.json gives.
QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def case_row(case: Case) -> dict[str, Any]:
    """The input columns of ``case`` (:data:`CASE_COLUMNS`)."""
    row: dict[str, Any] = {}
    for f in fields(Case):
        value = getattr(case, f.name)
        if f.name in VECTOR_FIELDS:
            for i in range(3):
                row[f'{f.name}_{i + 1}'] = '' if value is None else value[i]
        elif isinstance(value, tuple):  # the TLE's lines: one cell (parquet takes no tuples)
            row[f.name] = '\n'.join(value)
        else:
            row[f.name] = value
    return row


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def csv_text(cases: Sequence[Case], results: Sequence[Mapping[str, float]]) -> str:
    """runs.csv of ``cases`` and their ``results`` (same order) as text."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator='\n')
    writer.writerow(COLUMNS)
    for case, result in zip(cases, results, strict=True):
        row = {**case_row(case), **result}
        writer.writerow([_cell(row[column]) for column in COLUMNS])
    return buffer.getvalue()


def write_atomic(path: Path, write: Callable[[Path], object]) -> None:
    """``write(temporary)`` next to ``path``, then rename it to ``path`` (all or nothing)."""
    temporary = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    try:
        write(temporary)
        os.replace(temporary, path)
    finally:
        if temporary.exists():
            temporary.unlink()


def read_results(path: Path) -> list[dict[str, float]]:
    """The result columns of a runs.csv-style file, as written (repr round trip)."""
    with path.open(newline='') as stream:
        return [{name: float(row[name]) for name in RESULT_FIELDS}
                for row in csv.DictReader(stream)]


def has_parquet() -> bool:
    """True when pyarrow is importable (runs.parquet is then written)."""
    try:
        importlib.import_module('pyarrow')
    except ImportError:
        return False
    return True


def write_runs(folder: Path, cases: Sequence[Case], results: Sequence[Mapping[str, float]]
               ) -> list[Path]:
    """runs.csv and, with pyarrow, runs.parquet in ``folder``; the files written."""
    text = csv_text(cases, results)
    written = [folder / 'runs.csv']
    write_atomic(written[0], lambda path: path.write_text(text))
    if has_parquet():
        pyarrow = importlib.import_module('pyarrow')
        parquet = importlib.import_module('pyarrow.parquet')
        rows = [{**case_row(case), **result} for case, result in zip(cases, results,
                                                                       strict=True)]
        columns = {}
        for column in COLUMNS:
            values = [row[column] for row in rows]
            if column in CASE_COLUMNS and column.startswith('model_inertia'):
                values = [None if v == '' else v for v in values]
            columns[column] = values
        written.append(folder / 'runs.parquet')
        table = pyarrow.table(columns)
        write_atomic(written[1], lambda path: parquet.write_table(table, str(path)))
    return written


def _quantiles(values: Iterable[float]) -> dict[str, float] | None:
    array = np.array([v for v in values if math.isfinite(v)])
    if array.size == 0:
        return None
    return {f'q{round(q * 100):02d}': float(np.quantile(array, q)) for q in QUANTILES} | {
        'max': float(array.max())}


def _statistics(results: Sequence[Mapping[str, float]]) -> dict[str, Any]:
    aligned = [r['aligned'] for r in results]
    converged = [r for r in results if r['aligned'] == 1.0]
    rates = [r['predicted_decay_rate'] for r in results
             if math.isfinite(r['predicted_decay_rate'])]
    return {
        'runs': len(results),
        'converged': int(sum(aligned)),
        'convergence_probability': float(np.mean(aligned)) if aligned else math.nan,
        'time_to_aligned_s': _quantiles(r['time_to_aligned'] for r in converged),
        'abs_relative_energy_drift': _quantiles(abs(r['relative_energy_drift'])
                                                for r in results),
        'peak_torque_Nm': _quantiles(r['peak_torque'] for r in results),
        'peak_dipole_Am2': _quantiles(r['peak_dipole'] for r in results),
        'final_alignment_deg': _quantiles(r['final_alignment_deg'] for r in results),
        'mean_predicted_decay_rate_per_s': float(np.mean(rates)) if rates else None,
    }


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def summarize_runs(campaign: Campaign, results: Sequence[Mapping[str, float]]
                   ) -> dict[str, Any]:
    """summary.json's content (module docstring); NaN/inf become null."""
    per_axis: dict[str, list[dict[str, Any]]] = {}
    for key, values in campaign.axes.items():
        entries = []
        for value in values:
            chosen = [r for case, r in zip(campaign.cases, results, strict=True)
                      if field_value(case, key) == value]
            entries.append({'value': _plain(value), **_statistics(chosen)})
        per_axis[key] = entries
    summary = {'spec_digest': campaign.digest, 'axes': {k: [_plain(v) for v in values]
                                                         for k, values in campaign.axes.items()},
               'sampled': list(campaign.sampled), 'aligned_deg': ALIGNED_DEG,
               'all': _statistics(results), 'per_axis': per_axis,
               'unphysical_inertia_rows': len(campaign.unphysical_rows)}
    finite: dict[str, Any] = _finite(summary)
    return finite


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def write_summary(folder: Path, summary: Mapping[str, Any]) -> Path:
    """Write ``summary`` to ``folder``/summary.json, atomically."""
    path = folder / 'summary.json'
    text = json.dumps(summary, indent=2)
    write_atomic(path, lambda p: p.write_text(text + '\n'))
    return path
