#!/usr/bin/env python3
"""Turns `phasemp eval --json` output into Markdown tables (one per task and variant).

Usage: python3 scripts/results_table.py results.json [more.json ...]
"""
import json
import math
import sys


def fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    a = abs(v)
    if a == 0:
        return "0"
    if a >= 100:
        return f"{v:.1f}"
    if a >= 1:
        return f"{v:.2f}"
    return f"{v:.4f}"


def main(paths):
    rows = [r for p in paths for r in json.load(open(p))]
    groups = []
    for r in rows:
        key = (r["task"], r["variant"])
        if key not in groups:
            groups.append(key)
    for task, variant in groups:
        sel = [r for r in rows if (r["task"], r["variant"]) == (task, variant)]
        cols = []
        for r in sel:
            for k in r["metrics"]:
                if k not in cols:
                    cols.append(k)
        print(f"**{task} / {variant}** ({sel[0]['n_windows']} windows, {sel[0]['split']})\n")
        print("| method | " + " | ".join(cols) + " |")
        print("|---|" + "---:|" * len(cols))
        for r in sel:
            print(f"| {r['method']} | " + " | ".join(fmt(r["metrics"].get(c)) for c in cols) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
