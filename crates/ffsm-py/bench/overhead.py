# Binding overhead of ffsm.Model.free_floating_terms at n = 7 (the paper's robot with its payload): the Python call's time per call minus the Rust call's, best of several batches.
#
# Usage (after `python -m pip install ./crates/ffsm-py`):
#     python crates/ffsm-py/bench/overhead.py [--calls N] [--batches K] [--json]
# The Rust time is ffsm._rust_free_floating_terms_time: the same ffsm_dynamics call on the
# model's own workspace, looped in Rust. The Python times are a plain `for` loop over the bound
# method (loop cost included; it is measured alone and printed too). Nothing is asserted: the
# numbers are printed for `docs/python.md` and the bench.
import argparse
import json
import pathlib
import time

import numpy as np

import ffsm

ROOT = pathlib.Path(__file__).resolve().parents[3]


def best_per_call(run, calls, batches):
    """The smallest mean time per call (s) over `batches` batches of `calls` calls."""
    best = float("inf")
    for _ in range(batches):
        t0 = time.perf_counter()
        run(calls)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--batches", type=int, default=15)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    model = ffsm.Model.from_urdf(ROOT / "robots/ffsm7.urdf", ROOT / "robots/ffsm7.payload.ron")
    q = np.radians([-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0])
    qd = np.full(7, 0.01)
    f = model.free_floating_terms

    def empty(calls):
        for _ in range(calls):
            pass

    def call(calls):
        for _ in range(calls):
            f(q, qd)

    def call_h_star(calls):
        for _ in range(calls):
            f(q, qd).H_star

    rust = min(ffsm._rust_free_floating_terms_time(model, q, qd, calls=args.calls)
               for _ in range(args.batches))
    loop = best_per_call(empty, args.calls, args.batches)
    py = best_per_call(call, args.calls, args.batches)
    py_h = best_per_call(call_h_star, args.calls, args.batches)
    out = {
        "n": model.nq,
        "rust_call_s": rust,
        "python_call_s": py,
        "python_call_and_H_star_s": py_h,
        "python_loop_s": loop,
        "overhead_s": py - rust,
        "overhead_with_H_star_s": py_h - rust,
        "calls": args.calls,
        "batches": args.batches,
    }
    if args.json:
        print(json.dumps(out))
    else:
        us = 1e6
        print(f"free_floating_terms, n = {model.nq} (ffsm7 + payload), best of {args.batches} x {args.calls} calls")
        print(f"  Rust call                      {rust * us:8.3f} us")
        print(f"  Python call                    {py * us:8.3f} us   overhead {(py - rust) * us:6.3f} us")
        print(f"  Python call + .H_star array    {py_h * us:8.3f} us   overhead {(py_h - rust) * us:6.3f} us")
        print(f"  (empty Python loop per pass    {loop * us:8.3f} us, included above)")


if __name__ == "__main__":
    main()
