#!/usr/bin/env python3
"""Prints README's results section from a `helplab reproduce` output folder.

Usage: python3 bench/readme/results.py OUT_DIR > results.md

Everything printed is read from OUT_DIR/claims.json and OUT_DIR/results/*.json of that one run:
the verdict counts (overall and per chapter), one line per (experiment, arm, metric) that a claim
judges, with its median, the median's 95% bootstrap interval and the seeds that reached the arm's
criterion, and the claims that do not hold or stay undecided, each with its estimate and interval.
"""

import json
import math
import sys
from pathlib import Path

CHAPTERS = [
    ("ch2", "Chapter 2: learning by demonstration"),
    ("ch3", "Chapter 3: apprenticeship learning"),
    ("ch4", "Chapter 4: modes of instruction"),
    ("asking", "Beyond the thesis: the agent asks"),
    ("baselines", "Autonomous baselines (Diuk 2008)"),
]


def number(v):
    """helplab's own rule: integers with thousands separators, others with a few digits."""
    if v is None:
        return "open"
    if not math.isfinite(v):
        return str(v)
    if abs(v - round(v)) < 1e-9 and abs(v) < 1e15:
        return f"{int(round(v)):,}"
    if abs(v) >= 100:
        return f"{int(round(v)):,}"
    if abs(v) >= 1:
        return f"{v:.2f}"
    return f"{v:.3f}"


def interval(ci, capped_at=None):
    lo, hi = ci
    hi_text = number(hi) if hi is not None else (f">= {number(capped_at)}" if capped_at is not None else "open")
    return f"[{number(lo) if lo is not None else 'open'}, {hi_text}]"


def main():
    out = Path(sys.argv[1])
    claims = json.loads((out / "claims.json").read_text())
    results = {p.stem: json.loads(p.read_text()) for p in sorted((out / "results").glob("*.json"))}
    counts = claims["counts"]
    rows = claims["claims"]
    print(
        f"**{len(rows)} claims: {counts['holds']} hold, {counts['does-not-hold']} do not hold, "
        f"{counts['undecided']} undecided, {counts['not-measured']} not measured** "
        f"(intervals at {100 * (1 - claims['alpha']):.2f}%, {claims['looks']} looks of `--seeds auto`).\n"
    )
    print("| chapter | holds | does not hold | undecided | not measured |")
    print("| --- | --- | --- | --- | --- |")
    for key, title in CHAPTERS:
        mine = [r for r in rows if r["chapter"] == key]
        tally = {v: sum(r["verdict"] == v for r in mine) for v in ["holds", "does-not-hold", "undecided", "not-measured"]}
        print(f"| {title} | {tally['holds']} | {tally['does-not-hold']} | {tally['undecided']} | {tally['not-measured']} |")
    print()
    seen = []
    for r in rows:
        parts = r.get("parts") or [r]
        for p in parts:
            for m in p.get("measures") or []:
                key = (m["experiment"], m["arm"], m["metric"])
                if m["metric"] in ("reached", "per-seed test") or key in seen:
                    continue
                seen.append(key)
    print("| experiment | arm | metric: median [95% interval of the median], seeds reaching the arm's criterion |")
    print("| --- | --- | --- |")
    # The report's order of experiments (its "## name: title" headings).
    order = [line[3:].split(":")[0] for line in (out / "report.md").read_text().splitlines() if line.startswith("## ") and ":" in line]
    for experiment, arm, metric in sorted(seen, key=lambda k: (order.index(k[0]) if k[0] in order else 99, k)):
        run = results.get(experiment)
        if run is None or arm not in run["arms"] or metric not in run["arms"][arm]:
            continue
        a = run["arms"][arm]
        s = a[metric]
        n = run["arm_seeds"][arm]
        capped = a["capped"].get(metric, 0)
        lower = capped > 0 and 2 * capped >= s["n"]
        median = (">= " if lower else "") + number(s["median"])
        ci = interval(a["median_ci95"].get(metric, [None, None]), s["max"] if capped else None)
        note = f", {capped} capped" if capped else ""
        print(f"| {experiment} | {arm} | {metric} {median} {ci}{note}, reached {a['n_reached']}/{n} |")
    print()
    for verdict, heading in [("does-not-hold", "Claims that do not hold"), ("undecided", "Claims left undecided")]:
        mine = [r for r in rows if r["verdict"] == verdict]
        print(f"{heading} ({len(mine)}), with what was measured (the report gives every number):\n")
        for r in mine:
            print(f"- {r['statement']} ({r['source']}): {r['reason']}")
        print()


if __name__ == "__main__":
    main()
