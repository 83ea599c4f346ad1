#!/usr/bin/env python3
"""The cohort table from each case's status.json and pipeline.json.

One row per case: case, status, error, dice (where the case has a reference), volume_ml (the
surface's), atoms, steps_per_second (the hybrid under global-force), global_force_volume_ratio
(the hybrid's lowest volume ratio under global-force), seconds. Written as CSV and markdown.
`--check TABLE` exits 1, naming the failed cases, when any case failed.
"""

import argparse
import csv
import json
import os
import sys

COLUMNS = ["case", "status", "error", "dice", "volume_ml", "atoms", "steps_per_second",
           "global_force_volume_ratio", "seconds"]


def row_for(status_path):
    with open(status_path) as f:
        status = json.load(f)
    row = {c: "" for c in COLUMNS}
    row.update({k: status.get(k, "") for k in ("case", "status", "error", "seconds")})
    summary_path = os.path.join(status.get("pipeline", ""), "pipeline.json")
    if status.get("status") != "ok" or not os.path.isfile(summary_path):
        return row
    with open(summary_path) as f:
        s = json.load(f)
    seg = s.get("segment", {})
    if "dice" in seg:
        row["dice"] = f"{seg['dice']:.3f}"
    row["volume_ml"] = f"{seg.get('volume_ml', 0):.1f}"
    row["atoms"] = s.get("medial", {}).get("atoms", "")
    gf = s.get("scenarios", {}).get("global-force", {}).get("hybrid")
    if gf:
        row["steps_per_second"] = f"{gf['steps_per_second']:.0f}"
        row["global_force_volume_ratio"] = f"{gf['min_volume_ratio']:.3f}"
    return row


def write(rows, csv_path, md_path):
    for path in (csv_path, md_path):
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(csv_path + ".partial", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    os.replace(csv_path + ".partial", csv_path)
    failed = [r for r in rows if r["status"] != "ok"]
    lines = [f"# Cohort: {len(rows) - len(failed)} of {len(rows)} cases ok", "",
             "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows:
        lines.append("| " + " | ".join(str(r[c]).replace("|", "\\|") for c in COLUMNS) + " |")
    with open(md_path + ".partial", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(md_path + ".partial", md_path)


def check(table):
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed:
        print(f"cohort: case {r['case']} failed: {r['error'] or 'see its log.txt'}",
              file=sys.stderr)
    if failed:
        print(f"cohort: {len(failed)} of {len(rows)} cases failed ({table})", file=sys.stderr)
        return 1
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--csv")
    p.add_argument("--md")
    p.add_argument("--check", metavar="TABLE")
    p.add_argument("status", nargs="*")
    a = p.parse_args()
    if a.check:
        sys.exit(check(a.check))
    rows = sorted((row_for(s) for s in a.status), key=lambda r: r["case"])
    write(rows, a.csv, a.md)


if __name__ == "__main__":
    main()
