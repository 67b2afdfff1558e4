"""`make bench`: the benchmarks by name; each prints its table and rewrites its section
of docs/benchmarks.md.

    python -m euroc_eval.bench               # every module benchmark (not "scenes")
    python -m euroc_eval.bench sim [...]     # one, with its own options (--help)
    python -m euroc_eval.bench scenes [...]  # the end-to-end scene runs (euroc_eval.harness)
"""

from __future__ import annotations

import importlib
import sys

BENCHMARKS = {
    "sim": "euroc_eval.bench_sim",
    "planning": "euroc_eval.bench_planning",
    "field": "euroc_eval.bench_field",
    "grasps": "euroc_eval.bench_grasps",
    "vision": "euroc_eval.bench_vision",
    "icp": "euroc_eval.bench_icp",
    "capture": "euroc_eval.bench_capture",
    "scenes": "euroc_eval.harness",
    "faults": "euroc_eval.bench_faults",
    "fuzz": "euroc_eval.bench_fuzz",
}
# Run only by name (not by a bare `python -m euroc_eval.bench`): the scene runs take long,
# and the fuzzer is a rostest of its own.
BY_NAME_ONLY = {"scenes", "faults", "fuzz"}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("-h", "--help"):
        print(__doc__)
        print("benchmarks:", ", ".join(BENCHMARKS))
        return 0
    names = (
        [argv.pop(0)]
        if argv and not argv[0].startswith("-")
        else [n for n in BENCHMARKS if n not in BY_NAME_ONLY]
    )
    for name in names:
        if name not in BENCHMARKS:
            print(f"unknown benchmark {name!r}; known: {', '.join(BENCHMARKS)}", file=sys.stderr)
            return 2
        rc = importlib.import_module(BENCHMARKS[name]).main(argv)
        if rc:
            return rc
    return 0


if __name__ == "__main__":
    sys.exit(main())
