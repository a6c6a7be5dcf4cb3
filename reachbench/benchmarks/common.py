"""The row type every benchmark returns and the table `make bench` prints."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Row:
    benchmark: str
    measure: str
    value: float
    unit: str
    note: str = ""


def format_table(rows: list[Row]) -> str:
    header = ("benchmark", "measure", "value", "unit", "note")
    cells = [header] + [(r.benchmark, r.measure, f"{r.value:.3g}", r.unit, r.note) for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    lines = ["  ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
