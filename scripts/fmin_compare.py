#!/usr/bin/env python3
"""scipy.optimize.fmin (Nelder-Mead) on the planner's objective, through
`handctl plan PLAN.toml --eval X_MM,ALPHA_DEG`, beside handctl's own search:
same start, xtol = ftol = 1e-4. Prints one JSON line per plan file.

    python3 scripts/fmin_compare.py [--handctl target/debug/handctl] plans/*.toml
"""
import argparse
import json
import subprocess
import sys
import tomllib

from scipy.optimize import fmin


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--handctl", default="target/debug/handctl")
    parser.add_argument("plans", nargs="+")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 unless handctl needs no more evaluations than scipy at equal accuracy")
    args = parser.parse_args()
    failures = []
    for plan in args.plans:
        evaluations = 0

        def objective(v):
            nonlocal evaluations
            evaluations += 1
            out = subprocess.run(
                [args.handctl, "plan", plan, "--eval", f"{float(v[0])!r},{float(v[1])!r}"],
                check=True, capture_output=True, text=True,
            ).stdout
            value = json.loads(out)["objective_mm"]
            return float("inf") if value is None else value

        with open(plan, "rb") as f:
            start = tomllib.load(f)["search"]["start"]
        x, f_min, _, _, _ = fmin(objective, start, xtol=1e-4, ftol=1e-4, full_output=True, disp=False)
        ours = json.loads(subprocess.run(
            [args.handctl, "plan", plan, "--json"], check=True, capture_output=True, text=True,
        ).stdout)
        print(json.dumps({
            "plan": plan,
            "scipy": {"x_mm": x[0], "alpha_deg": x[1], "objective_mm": f_min, "evaluations": evaluations},
            "handctl": {"x_mm": ours["x_mm"], "alpha_deg": ours["alpha_deg"],
                        "objective_mm": ours["objective_mm"], "evaluations": ours["evaluations"]},
        }))
        if ours["evaluations"] > evaluations:
            failures.append(f"{plan}: {ours['evaluations']} evaluations, scipy {evaluations}")
        if abs(ours["x_mm"] - x[0]) >= 1e-3 or abs(ours["alpha_deg"] - x[1]) >= 1e-3:
            failures.append(f"{plan}: optimum ({ours['x_mm']}, {ours['alpha_deg']}), scipy ({x[0]}, {x[1]})")
    if args.check:
        for failure in failures:
            print(f"fmin: {failure}", file=sys.stderr)
        if failures:
            sys.exit(1)
        print("fmin: handctl's Nelder-Mead needs no more evaluations than scipy's at equal accuracy",
              file=sys.stderr)


if __name__ == "__main__":
    main()
