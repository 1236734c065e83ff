"""Readable text tables of a planning result."""

from __future__ import annotations

from joinery.planners.result import Action, PlanResult


def _table(title: str, rows: list[tuple[str, ...]], header: tuple[str, ...]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join("-" * w for w in widths)
    out = [title, "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)), line]
    out += ["  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out)


def _rows(actions: tuple[Action, ...]) -> list[tuple[str, ...]]:
    return [(str(a.step), a.name, ", ".join(a.args)) for a in actions]


def render(name: str, result: PlanResult) -> str:
    """Abstract sequence, coarse and fine plans with per-layer times."""
    s = result.seconds
    parts = [f"{name}: {result.status.value}" + (f" ({result.reason})" if result.reason else "")]
    if result.abstract:
        parts.append(f"abstract sequence ({len(result.abstract)} steps, {s.get('abstract', 0):.3f} s): "
                     + " -> ".join(a.args[0] for a in result.abstract))
    if result.coarse:
        parts.append(_table(f"coarse plan ({len(result.coarse)} steps, {s.get('coarse', 0):.3f} s)",
                            _rows(result.coarse), ("step", "action", "arguments")))
    if result.fine:
        owner = {}
        for r in result.refinements:
            for i in range(r.fine_start, r.fine_end):
                owner[i] = result.coarse[r.coarse_index].step
        rows: list[tuple[str, ...]] = [(str(a.step), str(owner.get(i, "")), a.name, ", ".join(a.args))
                                       for i, a in enumerate(result.fine)]
        parts.append(_table(f"fine plan ({len(result.fine)} steps, {s.get('fine', 0):.3f} s)", rows,
                            ("step", "coarse", "action", "arguments")))
    parts.append(f"total {s.get('total', 0):.3f} s")
    return "\n\n".join(parts)
