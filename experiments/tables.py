"""Tables that line up: on the terminal, in Markdown and as CSV."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = ["Column", "to_csv", "to_markdown", "to_terminal"]


@dataclass(frozen=True)
class Column:
    """One column: the row key, its header and a format spec for numbers (e.g. ``".4f"``)."""

    key: str
    header: str = ""
    fmt: str = ""

    def title(self) -> str:
        return self.header or self.key

    def cell(self, row: Mapping[str, object]) -> str:
        v = row.get(self.key, "")
        if v is None:
            return "-"
        if isinstance(v, bool):
            return "yes" if v else "no"
        if isinstance(v, float):
            if math.isnan(v):
                return "-"
            return format(v, self.fmt) if self.fmt else f"{v:g}"
        if isinstance(v, int) and self.fmt:
            return format(v, self.fmt)
        return str(v)


def _is_numeric(rows: Sequence[Mapping[str, object]], col: Column) -> bool:
    vals = [r.get(col.key) for r in rows if r.get(col.key) is not None]
    return bool(vals) and all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals)


def to_terminal(rows: Sequence[Mapping[str, object]], columns: Sequence[Column], title: str = "") -> str:
    """A plain-text table with aligned columns (numbers right-aligned)."""
    cells = [[c.cell(r) for c in columns] for r in rows]
    widths = [max([len(c.title())] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    right = [_is_numeric(rows, c) for c in columns]

    def line(vals: Sequence[str]) -> str:
        return "  ".join(v.rjust(w) if r else v.ljust(w) for v, w, r in zip(vals, widths, right, strict=True))

    out = [title] if title else []
    out.append(line([c.title() for c in columns]))
    out.append("  ".join("-" * w for w in widths))
    out += [line(row) for row in cells]
    return "\n".join(s.rstrip() for s in out)


def to_markdown(rows: Sequence[Mapping[str, object]], columns: Sequence[Column]) -> str:
    """A GitHub-flavoured Markdown table."""
    right = [_is_numeric(rows, c) for c in columns]
    head = "| " + " | ".join(c.title() for c in columns) + " |"
    rule = "|" + "|".join("---:" if r else "---" for r in right) + "|"
    body = ["| " + " | ".join(c.cell(r) for c in columns) + " |" for r in rows]
    return "\n".join([head, rule, *body]) + "\n"


def to_csv(rows: Sequence[Mapping[str, object]], columns: Sequence[Column] | None = None) -> str:
    """CSV with full precision (``repr`` of floats), one row per mapping."""
    keys = [c.key for c in columns] if columns else list(rows[0].keys()) if rows else []
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in rows:
        w.writerow(["" if r.get(k) is None else r.get(k) for k in keys])
    return buf.getvalue()
