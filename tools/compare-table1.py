#!/usr/bin/env python3
"""Compares a Table I report (table1.json) with a reference run's.

    tools/compare-table1.py REFERENCE.json RUN.json

Passes (exit 0) when the run has as many seeds and rows as the reference, no seed failed, no
object disturbed and no collision, and every row's mean offset lies within the reference's bounds: its mean plus or
minus max(2 sd, 0.1 cm). Prints one line per row.
"""
import json
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    ref, run = load(sys.argv[1]), load(sys.argv[2])
    ok = True
    seeds_ref, seeds_run = len(ref.get("seeds", [])), len(run.get("seeds", []))
    if seeds_run != seeds_ref:
        print(f"seeds: {seeds_run}, reference {seeds_ref}")
        ok = False
    for key in ("objects_disturbed", "collisions"):
        if run.get(key, 0):
            print(f"{key}: {run[key]}")
            ok = False
    for r in run.get("runs", []):
        if r.get("failure"):
            print(f"seed {r.get('seed')}: failed: {r['failure']} (the table has the other seeds only)")
            ok = False
    rows_ref = {r.get("cubes_verified", 0): r for r in ref.get("rows", [])}
    rows_run = {r.get("cubes_verified", 0): r for r in run.get("rows", [])}
    for k in sorted(rows_ref):
        r = rows_ref[k]
        mean, sd = r.get("mean_offset_cm", 0.0), r.get("sd_offset_cm", 0.0)
        bound = max(2 * sd, 0.1)
        if k not in rows_run:
            print(f"  {k} cubes: missing (reference {mean:.2f} cm)")
            ok = False
            continue
        got = rows_run[k].get("mean_offset_cm", 0.0)
        inside = abs(got - mean) <= bound
        ok = ok and inside
        print(f"  {k} cubes: {got:.2f} cm, reference {mean:.2f} +- {bound:.2f} cm: {'ok' if inside else 'OUTSIDE'}")
    print("table within the reference's bounds" if ok else "table NOT within the reference's bounds")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
