#!/usr/bin/env python3
"""One markdown table row of a finished sweep, for the scripts that tabulate
several: scripts/sweep_ablation.sh and scripts/latency.sh.

Usage: sweep_row.py SPEC OUT_DIR ablation|latency
  ablation: spec, seed, override, success, jackknifes, runs with a correction,
            runs with a retry, lateral rms p50 / p90 (mm, whole), mean run time
  latency:  spec, success, jackknifes, runs with a correction, runs with a
            retry, lateral rms p50 / p90 / p99 (mm, one decimal), mean run time
"""
import csv
import json
import sys

spec_path, out_dir, layout = sys.argv[1:4]
spec = json.load(open(spec_path))
agg = json.load(open(out_dir + "/aggregate.json"))["groups"][0]
rows = list(csv.DictReader(open(out_dir + "/runs.csv")))
corr = sum(1 for r in rows if int(r["corrections"]) > 0)
retry = sum(1 for r in rows if int(r["end_retries"]) > 0)
t = sum(float(r["sim_time"]) for r in rows) / len(rows)
success = f"{100 * agg['success_rate']:.1f} % ({agg['successes']}/{agg['runs']})"
q = agg["lateral_rms"]
if layout == "ablation":
    override = json.dumps(spec.get("controller", {})).replace("|", "\\|") or "{}"
    print(f"| {spec['name']} | {spec['seed']} | `{override}` | {success} | {agg['jackknifes']} | {corr} | {retry} | "
          f"{1e3 * q['p50']:.0f} / {1e3 * q['p90']:.0f} | {t:.1f} |")
elif layout == "latency":
    print(f"| {spec['name']} | {success} | {agg['jackknifes']} | {corr} | {retry} | "
          f"{1e3 * q['p50']:.1f} / {1e3 * q['p90']:.1f} / {1e3 * q['p99']:.1f} | {t:.1f} |")
else:
    sys.exit(f"sweep_row.py: unknown layout {layout!r} (ablation or latency)")
