"""What a finished sweep prints and writes beside its table: the controllers' table, the paired
comparisons, the skipped instances and the errors (``summary.json``, ``table.md``), and the
figures (:mod:`avoidman.sweep.figures`)."""

from __future__ import annotations

import json
import math

from . import compare
from .figures import setting_label, sweep_figures
from .runner import SweepResult


def labelled(runs: list[dict]) -> tuple[list[dict], list[str]]:
    """The runs with ``controller`` replaced by the setting's label, and the labels in order."""
    rows = [{**r, "controller": setting_label(r)} for r in runs]
    return rows, list(dict.fromkeys(r["controller"] for r in rows))


def _clean(value):
    """JSON-safe: NaN and infinities become ``None``."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def report(result: SweepResult, *, figures: bool = True, quiet: bool = False) -> dict:
    """Print the sweep's outcome, write ``summary.json``, ``table.md`` and the figures."""
    say = (lambda *a: None) if quiet else print
    kept = [r for r in result.instances if r["kept"]]
    skipped = [r for r in result.instances if not r["kept"]]
    total = len(result.spec.family_settings) * len(result.spec.seeds) * len(result.spec.indices)
    drawn = "" if len(result.instances) == total else f" ({len(result.instances)} of {total} drawn)"
    say(
        f"{result.spec.name}: {len(kept)} of {len(result.instances)} instances kept{drawn}, "
        f"{len(result.runs)} runs ({result.submitted} tasks computed now, "
        f"{result.wall_s:.0f} s)"
    )
    for r in skipped:
        say(
            f"  skipped {r['family']} seed {r['seed']} index {r['index']}: {r['reason'] or r['error']}"
        )
    errors = [r for r in result.runs if r.get("error")]
    for r in errors:
        say(f"  error in {setting_label(r)} on seed {r['seed']} index {r['index']}: {r['error']}")
    rows, labels = labelled(result.runs)
    table = compare.table(rows, labels)
    pairs = compare.comparisons(rows, table)
    text = compare.format_table(table)
    say(text)
    for pair in pairs:
        say(compare.format_comparison(pair))
    paths = []
    if figures:
        paths = sweep_figures(result.runs, result.spec.swept, result.out, result.spec.name)
    summary = _clean(
        {
            "name": result.spec.name,
            "digest": result.spec.digest,
            "instances": len(result.instances),
            "kept": len(kept),
            "skipped": {f"{r['seed']}/{r['index']}": r["reason"] or r["error"] for r in skipped},
            "runs": len(result.runs),
            "errors": len(errors),
            "table": table,
            "comparisons": pairs,
            "wall_s": result.wall_s,
            "figures": [p.name for p in paths],
        }
    )
    (result.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    lines = "".join(f"- {compare.format_comparison(pair)}\n" for pair in pairs)
    (result.out / "table.md").write_text(text + "\n" + (f"\nPaired:\n\n{lines}" if pairs else ""))
    say(
        f"wrote {result.out / 'runs.parquet'}, summary.json, table.md"
        + "".join(f", {p.name}" for p in paths)
    )
    return summary
