"""What the iteration matrix's sparse LU costs with and without some unknowns (issue 15 lever 5, an estimate).

Usage:
    python benchmarks/newton_trace.py --experiment fig15 --window 6 --jacobian-at 5.5 --save-jacobian J.npz
    python benchmarks/lu_scaling.py J.npz [--drop link_pos,link_rot,link_ae] [--repeats 20]

Times (CPU time, the matrices interleaved) a sparse LU with a column approximate-minimum-degree
ordering (SciPy's SuperLU, ``permc_spec=COLAMD``; Exudyn uses Eigen's ``SparseLU<COLAMDOrdering>``, a
close relative) of the saved iteration matrix, and of the same matrix with the rows and columns of the
named coordinate groups (:data:`newton_trace.GROUPS`) removed. Removing rows and columns is not
eliminating those unknowns (their coupling goes with them), so the ratio of the two times is a
structural estimate of the share of the factorisation those unknowns cost, not a measurement of a model
without them. Also prints the fill-in (non-zeros of L + U over those of the matrix).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np


def load(path: str):
    """The saved matrix (CSC) and its coordinate groups (names per row)."""
    from scipy.sparse import csc_matrix

    d = np.load(path)
    n = int(d["n"])
    J = csc_matrix((d["values"], (d["rows"], d["cols"])), shape=(n, n))
    names = [str(x) for x in d["group_names"]]
    return J, np.array([names[k] for k in d["groups"]])


def lu_times(matrices: list, repeats: int) -> list[dict]:
    """Per matrix: the median CPU time of ``repeats`` factorisations [ms] (the matrices interleaved, so
    that a changing load affects them alike), the non-zeros and the fill-in."""
    from scipy.sparse.linalg import splu

    times: list[list[float]] = [[] for _ in matrices]
    fill = [0.0] * len(matrices)
    for _ in range(repeats):
        for k, J in enumerate(matrices):
            t0 = time.process_time()
            lu = splu(J, permc_spec="COLAMD", diag_pivot_thresh=1.0)
            times[k].append(time.process_time() - t0)
            fill[k] = (lu.L.nnz + lu.U.nnz) / J.nnz
    return [
        {
            "n": int(J.shape[0]),
            "nnz": int(J.nnz),
            "lu_cpu_ms": round(1e3 * float(np.median(t)), 3),
            "fill_in": round(f, 2),
        }
        for J, t, f in zip(matrices, times, fill, strict=True)
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("matrix", help=".npz from newton_trace.py --save-jacobian")
    ap.add_argument("--drop", default="link_pos,link_rot,link_ae", help="comma-separated coordinate groups")
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    J, groups = load(args.matrix)
    drop = [g for g in args.drop.split(",") if g]
    unknown = sorted(set(drop) - set(groups))
    if unknown:
        raise SystemExit(
            f"--drop: no coordinates in group(s) {', '.join(unknown)}; present: {sorted(set(groups))}"
        )
    keep = ~np.isin(groups, drop)
    full, part = lu_times([J, J[keep][:, keep].tocsc()], args.repeats)
    report = {
        "matrix": args.matrix,
        "full": full,
        "dropped": {"groups": drop, "unknowns": int((~keep).sum()), **part},
        "time_ratio": round(part["lu_cpu_ms"] / full["lu_cpu_ms"], 3),
        "unknowns_ratio": round(part["n"] / full["n"], 3),
    }
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
