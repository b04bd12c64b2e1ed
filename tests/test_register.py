"""The claims register (``lessons/README.md``) points at the cells that make its claims.

Each register row names its lesson cells by position (counting from 0, ``c12`` or ``01, 12``) and by
cell id (in backticks).  A lesson edit that moves, splits or deletes a cell leaves the row pointing
at another cell; these tests find that: every id cited is a cell of its lesson, a position given
with an id is that cell's position, and the row's check is called in one of the cells it cites.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LESSONS = ROOT / "lessons"
REGISTER = LESSONS / "README.md"

#: ``(position, id)`` cited in one part of a "lesson, cell" column: ``c12 `abc```, ``12 `abc```, ``c12`` or `` `abc` ``.
_ITEM = re.compile(r"(?:c?(\d+)\s*)?`([^`]+)`|c(\d+)")


def parse_cells(column: str) -> list[tuple[str, int | None, str | None]]:
    """``(lesson, position, cell id)`` for each cell a register column cites.

    >>> parse_cells("01, 10 `ec70924e`")
    [('01', 10, 'ec70924e')]
    >>> parse_cells("11 c10, c16; 13 c12 `eae49fb8`")
    [('11', 10, None), ('11', 16, None), ('13', 12, 'eae49fb8')]
    """
    cited = []
    for part in column.split(";"):
        found = re.match(r"\s*(\d\d)\b,?\s*(.*)", part)
        if not found:
            continue
        lesson, rest = found.groups()
        for m in _ITEM.finditer(rest):
            position = m.group(1) or m.group(3)
            cited.append((lesson, int(position) if position is not None else None, m.group(2)))
    return cited


def register_rows(text: str) -> list[dict]:
    """The rows of the register's claim tables: number, the cells cited, the check's names."""
    rows = []
    for line in text.splitlines():
        cols = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]   # "\|" is a pipe inside a cell
        if len(cols) != 6 or not re.fullmatch(r"\d+(\.\d+)?[a-z]?", cols[0]):
            continue
        rows.append({"claim": cols[0], "cells": parse_cells(cols[2]),
                     "checks": re.findall(r"`(check_\w+)`", cols[4])})
    return rows


def stale_citations(rows, notebooks: dict[str, list[dict]]) -> list[str]:
    """Every citation that does not point at its cell (``notebooks``: lesson number -> its cells)."""
    bad = []
    for row in rows:
        cited_sources = []
        for lesson, position, cell_id in row["cells"]:
            cells = notebooks.get(lesson)
            where = f"claim {row['claim']}: lesson {lesson}"
            if cells is None:
                bad.append(f"{where} does not exist")
                continue
            ids = [c.get("id") for c in cells]
            if cell_id is not None and cell_id not in ids:
                bad.append(f"{where} has no cell `{cell_id}`")
                continue
            if position is not None and not 0 <= position < len(cells):
                bad.append(f"{where} has no cell {position}")
                continue
            if cell_id is not None and position is not None and ids[position] != cell_id:
                bad.append(f"{where}: `{cell_id}` is cell {ids.index(cell_id)}, not {position}")
            index = ids.index(cell_id) if cell_id is not None else position
            if index is not None:
                cited_sources.append("".join(cells[index]["source"]))
        lessons = "/".join(sorted({lesson for lesson, _, _ in row["cells"]}))
        for check in row["checks"]:
            if cited_sources and not any(check in s for s in cited_sources):
                bad.append(f"claim {row['claim']} ({lessons}): `{check}` is called in none of the cells it cites")
    return bad


def _notebooks() -> dict[str, list[dict]]:
    return {p.name[:2]: json.loads(p.read_text(encoding="utf-8"))["cells"]
            for p in sorted(LESSONS.glob("[0-9][0-9]_*.ipynb"))}


def test_every_register_citation_points_at_its_cell():
    rows = register_rows(REGISTER.read_text(encoding="utf-8"))
    assert len(rows) > 40, "the register's tables were not found"
    assert stale_citations(rows, _notebooks()) == []


@pytest.fixture
def toy():
    cells = [{"id": "a1", "source": ["import x"]}, {"id": "b2", "source": ["claims.check_one(v)"]}]
    return {"01": cells}


def test_a_moved_cell_is_reported(toy):
    row = register_rows("| 1 | claim | 01, 0 `b2` | f | `check_one` | t |")
    assert stale_citations(row, toy) == ["claim 1: lesson 01: `b2` is cell 1, not 0"]
    assert stale_citations(register_rows("| 1 | claim | 01, 1 `b2` | f | `check_one` | t |"), toy) == []


def test_a_missing_cell_or_a_check_called_elsewhere_is_reported(toy):
    assert stale_citations(register_rows("| 1 | claim | 01 c1 `zz` | f | `check_one` | t |"), toy) \
        == ["claim 1: lesson 01 has no cell `zz`"]
    assert stale_citations(register_rows("| 1 | claim | 01 c0 | f | `check_one` | t |"), toy) \
        == ["claim 1 (01): `check_one` is called in none of the cells it cites"]
    assert stale_citations(register_rows("| 2 | claim | 02 c0 | f | `check_one` | t |"), toy) \
        == ["claim 2: lesson 02 does not exist"]
