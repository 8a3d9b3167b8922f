#!/usr/bin/env python3
"""Judges plan files by the outside judge and prints one markdown table.

usage: judge_plans.py --judge DIR --plans DIR [--width 17] [--json OUT] MAP...

For every MAP and every plan `<map stem>.<planner>.json` in --plans (the naming of
host/examples/judge_table.rs), runs the judge's `evaluate.py` (coverage, efficiency) and
`clearance.py` (exact clearance) and prints a row: efficiency, coverage, least clearance
(× when below w/2 - 1e-3 px, i.e. not body-clear), length, planning time and angle as the
driver recorded them. Needs only the Python standard library; the judge runs under `python3`
(numpy, scipy and pillow installed) or --python.
"""
import argparse
import glob
import json
import os
import subprocess
import sys


def judge(python, script, mp, plan, width):
    out = subprocess.run(
        [python, script, mp, plan, "--width", str(width)], capture_output=True, text=True
    )
    try:
        return json.loads(out.stdout.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        raise SystemExit(f"error: {script} gave no JSON on {plan}: {out.stderr.strip()}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("maps", nargs="+")
    ap.add_argument("--judge", required=True, help="the judge's folder (evaluate.py, clearance.py)")
    ap.add_argument("--plans", required=True, help="folder of <map stem>.<planner>.json")
    ap.add_argument("--width", type=float, default=17.0)
    ap.add_argument("--python", default="python3", help="the interpreter for the judge")
    ap.add_argument("--json", help="also write every figure here")
    a = ap.parse_args()
    ev = os.path.join(a.judge, "evaluate.py")
    cl = os.path.join(a.judge, "clearance.py")
    if not (os.path.isfile(ev) and os.path.isfile(cl)):
        print(f"error: no evaluate.py and clearance.py in '{a.judge}' (give --judge DIR)", file=sys.stderr)
        return 2
    rows = []
    for mp in a.maps:
        if not os.path.isfile(mp):
            print(f"error: no map '{mp}'", file=sys.stderr)
            return 2
        stem = os.path.splitext(os.path.basename(mp))[0]
        for plan in sorted(glob.glob(os.path.join(glob.escape(a.plans), glob.escape(stem) + ".*.json"))):
            planner = os.path.basename(plan)[len(stem) + 1 : -len(".json")]
            try:
                doc = json.load(open(plan))
            except (OSError, json.JSONDecodeError) as e:
                print(f"warning: skipping {plan}: {e}", file=sys.stderr)
                continue
            e = judge(a.python, ev, mp, plan, a.width)
            c = judge(a.python, cl, mp, plan, a.width)
            st = doc.get("stats", {})
            rows.append(
                {
                    "map": stem.split("__")[0],
                    "planner": planner,
                    "efficiency": e.get("efficiency"),
                    "coverage_pct": e.get("coverage_pct"),
                    "length_px": e.get("length_px"),
                    "min_clearance_px": c.get("min_clearance_px"),
                    "body_clear": c.get("min_clearance_px", 0) >= a.width / 2 - 1e-3,
                    "plan_ms": st.get("plan_ms"),
                    "angles": f"{st.get('angles_done', '–')}/{st.get('angles_asked', '–')}",
                    "angle_deg": doc.get("angle_deg"),
                }
            )
    print("| map | planner | efficiency | coverage % | least clearance px | length px | plan ms (angles) | angle |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        mark = "" if r["body_clear"] else " ×"
        ms = f"{r['plan_ms']:.0f}" if isinstance(r["plan_ms"], (int, float)) else "–"
        print(
            f"| {r['map']} | {r['planner']} | {r['efficiency']:.3f}{mark} | {r['coverage_pct']:.2f} | "
            f"{r['min_clearance_px']:.3f} | {r['length_px']:.0f} | {ms} ({r['angles']}) | {r['angle_deg']} |"
        )
    for p in sorted({r["planner"] for r in rows}):
        rs = [r for r in rows if r["planner"] == p]
        mean = sum(r["efficiency"] for r in rs) / len(rs)
        clear = sum(r["body_clear"] for r in rs)
        print(f"\n{p}: {len(rs)} maps, mean efficiency {mean:.3f}, body-clear {clear}/{len(rs)}, "
              f"least clearance {min(r['min_clearance_px'] for r in rs):.3f} px", end="")
    print("\n\n× : not body-clear (the judge's exact clearance below w/2 - 1e-3 px).")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
