#!/usr/bin/env python3
"""Table I runs side by side: for each run's reports/table1.json (tools/reality_gap_table1.sh),
per row the mean and sd over seeds of each seed's average offset, and the largest offset of any
cube in any seed; then disturbed cubes, collisions and the touch error (touched vs true centroid).
Offsets are given twice: against the cubes' true centres (world), and against the same centres in
the arm's own frame (arm: where touch finds them, the paper's measure). They differ by the
simulated arm's kinematic error, which the summary prints too.

  tools/reality_gap_summary.py LABEL=DIR [LABEL=DIR ...]
"""
import json
import math
import sys

PAPER = [3.39, 1.48, 1.36, 0.54, 0.54, 0.49]


def load(directory):
    with open(directory + "/reports/table1.json") as f:
        return json.load(f)


def row_stats(report, k, frame):
    means, maxima = [], []
    for run in report.get("runs", []):
        for row in run.get("rows", []):
            if row.get("cubesVerified", row.get("cubes_verified", 0)) == k:
                world_mean = row.get("meanOffsetCm", row.get("mean_offset_cm", 0.0))
                world_max = row.get("maxOffsetCm", row.get("max_offset_cm", 0.0))
                if frame == "arm":  # reports from before the arm frame: the same numbers
                    means.append(row.get("mean_offset_arm_cm", world_mean))
                    maxima.append(row.get("max_offset_arm_cm", world_max))
                else:
                    means.append(world_mean)
                    maxima.append(world_max)
    if not means:
        return None
    mean = sum(means) / len(means)
    sd = math.sqrt(sum((m - mean) ** 2 for m in means) / (len(means) - 1)) if len(means) > 1 else 0.0
    return mean, sd, max(maxima), len(means)


def main(argv):
    runs = []
    for arg in argv:
        label, _, directory = arg.partition("=")
        runs.append((label, load(directory)))
    for frame, title in (("world", "against the true centres"), ("arm", "in the arm's frame (the paper's measure)")):
        print("offsets %s" % title)
        print("  k  paper " + "".join("| %-26s" % label for label, _ in runs))
        print("           " + "".join("| %-26s" % "mean   sd    max (cm)" for _ in runs))
        for k in range(6):
            line = "  %d  %5.2f " % (k, PAPER[k])
            for _, report in runs:
                s = row_stats(report, k, frame)
                line += "| %-26s" % ("%5.2f  %4.2f  %5.2f  (n=%d)" % s if s else "-")
            print(line)
    line = "  arm mm   "
    for _, report in runs:
        errors = [r.get("arm_error_mm", 0.0) for r in report.get("runs", [])]
        line += "| %-26s" % ("%.2f (mean of seeds)" % (sum(errors) / len(errors)) if errors else "-")
    print(line)
    for name, key, alt in (("disturbed", "objectsDisturbed", "objects_disturbed"), ("collisions", "collisions", "collisions")):
        print("  %-9s" % name + "".join("| %-26s" % report.get(key, report.get(alt, 0)) for _, report in runs))
    line = "  touch mm "
    for _, report in runs:
        errors = [r.get("touchErrorMmMean", r.get("touch_error_mm_mean")) for r in report.get("runs", [])]
        errors = [e for e in errors if e is not None]
        line += "| %-26s" % ("%.2f (mean of seeds)" % (sum(errors) / len(errors)) if errors else "-")
    print(line)
    line = "  touch arm"
    for _, report in runs:
        errors = [r.get("touch_error_arm_mm_mean") for r in report.get("runs", [])]
        errors = [e for e in errors if e is not None]
        line += "| %-26s" % ("%.2f" % (sum(errors) / len(errors)) if errors else "-")
    print(line)
    line = "  searches "
    for _, report in runs:
        failed = sum(r.get("searchesFailed", r.get("searches_failed", 0)) for r in report.get("runs", []))
        seen = sum(r.get("cubesSeenByVision", r.get("cubes_seen_by_vision", 0)) for r in report.get("runs", []))
        inscene = sum(r.get("cubesInScene", r.get("cubes_in_scene", 0)) for r in report.get("runs", []))
        rejected = sum(r.get("touches_rejected", 0) for r in report.get("runs", []))
        base = sum(r.get("finger_base_failures", 0) for r in report.get("runs", []))
        text = "%d failed (%d rej.); seen %d/%d" % (failed, rejected, seen, inscene)
        if base:
            text += "; %d unmeasured base" % base
        line += "| %-26s" % text
    print(line)
    line = "  seeds    "
    for _, report in runs:
        line += "| %-26s" % ("%s done, failed %s" % (report.get("seeds_completed", report.get("seedsCompleted", 0)), report.get("failed_seeds", report.get("failedSeeds", []))))
    print(line)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
