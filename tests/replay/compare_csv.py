#!/usr/bin/env python3
"""Compares a replay case's measurement CSV with its frozen expectation.

    compare_csv.py EXPECTED GOT [--truth TRUTH] [--report]

Rows are matched by (left_index, right_index): every expected pair must be measured and no other.
Validity must be the same; a valid pair's diameter within 0.005 mm and its height within 0.05 mm.
Columns are found by name, so columns added at the end of the header do not matter. With
--report nothing fails: the differences are printed (regress-rebuild's diff). Exit 0 when equal
within the tolerances, 1 otherwise, 2 for an unreadable file.
"""
import csv
import math
import sys

DIAMETER_TOL_MM = 0.005
HEIGHT_TOL_MM = 0.05


def read_rows(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"compare_csv: cannot read {path}: {e.strerror}")
    for col in ("left_index", "right_index", "diameter_mm", "height_mm", "valid"):
        if rows and col not in rows[0]:
            print(f"compare_csv: {path} has no column {col}", file=sys.stderr)
            sys.exit(2)
    return {(int(r["left_index"]), int(r["right_index"])): r for r in rows}


def num(s):
    return float(s) if s not in ("", "nan") else math.nan


def truth_by_left(path):
    with open(path, newline="") as f:
        return {int(r["index"]): float(r["diameter_mm"]) for r in csv.DictReader(f) if r["present"] == "1"}


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    report = "--report" in argv
    truth_path = argv[argv.index("--truth") + 1] if "--truth" in argv else None
    if truth_path in args:
        args.remove(truth_path)
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    want, got = read_rows(args[0]), read_rows(args[1])
    problems = []
    for key in sorted(set(want) - set(got)):
        problems.append(f"pair {key[0]}/{key[1]}: expected, not measured")
    for key in sorted(set(got) - set(want)):
        problems.append(f"pair {key[0]}/{key[1]}: measured, not expected")
    worst_d = worst_h = 0.0
    for key in sorted(set(want) & set(got)):
        w, g = want[key], got[key]
        if w["valid"] != g["valid"]:
            problems.append(f"pair {key[0]}/{key[1]}: valid {g['valid']}, expected {w['valid']}")
            continue
        if w["valid"] != "1":
            continue
        dd = abs(num(g["diameter_mm"]) - num(w["diameter_mm"]))
        dh = abs(num(g["height_mm"]) - num(w["height_mm"]))
        worst_d, worst_h = max(worst_d, dd), max(worst_h, dh)
        if not dd <= DIAMETER_TOL_MM:
            problems.append(f"pair {key[0]}/{key[1]}: diameter {g['diameter_mm']} mm, expected {w['diameter_mm']} "
                            f"(tolerance {DIAMETER_TOL_MM} mm)")
        if not dh <= HEIGHT_TOL_MM:
            problems.append(f"pair {key[0]}/{key[1]}: height {g['height_mm']} mm, expected {w['height_mm']} "
                            f"(tolerance {HEIGHT_TOL_MM} mm)")
    valid = sum(r["valid"] == "1" for r in got.values())
    line = (f"{len(got)} pairs measured ({len(want)} expected), {valid} valid; largest difference: "
            f"diameter {worst_d:.4f} mm (tolerance {DIAMETER_TOL_MM}), height {worst_h:.4f} mm (tolerance {HEIGHT_TOL_MM})")
    if truth_path:
        truth = truth_by_left(truth_path)
        errors = [num(r["diameter_mm"]) - truth[k[0]] for k, r in got.items() if r["valid"] == "1" and k[0] in truth]
        if errors:
            rms = math.sqrt(sum(e * e for e in errors) / len(errors))
            line += f"; against the truth: RMS {rms:.3f} mm, worst {max(errors, key=abs):+.3f} mm"
    print(line)
    for p in problems:
        print(("  changed: " if report else "  FAIL: ") + p)
    return 0 if report or not problems else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
