"""The node's locate, offline, on every cloud a vision benchmark dumped (--dump DIR).

    python -m euroc_eval.offline_vision DIR [NAME=VALUE ...] [--out FILE] [--against FILE]
        [--mode scene|tcp] [--jobs N]

Runs euroc_vision's `locate_offline` (the node's library without ROS) on each
DIR/<scene>__<mode>__<object>.pcd with the node's decision distance from its .json (the
benchmark writes it there), NAME=VALUE overriding a LocateParams field (see
locate_offline.cpp), and judges the pose against the truth of the .json as the benchmark
does: position (mm) and angle (deg) modulo the symmetries the library reports, and at close
range relative to the TCP (the estimate relative to the TCP in tf, the truth relative to
the true TCP). Prints one line per estimate and a summary per view and calibration; --out
saves the lines, --against FILE (an earlier --out) prints both summaries and the estimates
that changed most. Times are wall seconds of the whole tool (cloud parsing included).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

FIELDS = (
    "scene",
    "mode",
    "object",
    "status",
    "time",
    "pos_mm",
    "ang_deg",
    "rel_pos_mm",
    "rel_ang_deg",
)


CALIB_LABEL = {False: "no", True: "yes", None: "?"}


def locate_offline_binary() -> Path:
    """devel/lib/euroc_vision/locate_offline of this workspace."""
    root = Path(__file__).resolve().parents[4]
    return root / "devel" / "lib" / "euroc_vision" / "locate_offline"


def parse_output(stdout: str, stderr: str):
    """(status, seconds, 4x4 pose, discrete symmetry quaternions [x, y, z, w], axis or None)
    from locate_offline's stdout line and its stderr's "symmetries:" line."""
    f = stdout.split()
    if len(f) < 16:
        raise ValueError(f"locate_offline printed no pose: {stdout.strip()!r} {stderr.strip()!r}")
    pose = np.eye(4)
    pose[:3, :] = np.array([float(v) for v in f[4:16]]).reshape(3, 4)
    sym = next((ln for ln in stderr.splitlines() if ln.startswith("symmetries:")), None)
    if sym is None:
        raise ValueError("locate_offline printed no symmetries")
    parts = sym.split()[1:]
    k = parts.index("axis")
    discrete = [[float(v) for v in q.split(",")] for q in parts[:k]]
    axis = [float(v) for v in parts[k + 1].split(",")]
    return int(f[0]), float(f[3]), pose, discrete, (axis if np.linalg.norm(axis) > 0.5 else None)


def judge(pose, meta, discrete, axis):
    """The benchmark's errors (bench_vision.judge_pose) of a pose against a dump's truth;
    relative to the TCP at close range."""
    from euroc_eval.bench_vision import judge_pose

    tcp = meta.get("mode") == "tcp" and meta.get("tcp_true") is not None
    return judge_pose(
        pose,
        np.asarray(meta["truth"], dtype=float),
        discrete,
        axis,
        np.asarray(meta["tcp_belief"]) if tcp else None,
        np.asarray(meta["tcp_true"]) if tcp else None,
    )


def support_plane(meta):
    """The plane (a, b, c, d) the dumped object rests on as its view saw it: the node's
    table plane when the dump has it ("support"); else the true table (z = 0) seen through
    the believed TCP at close range (its plane, in the believed world, off by the arm's
    calibration errors as the view was; the cameras' own mount errors left out), and z = 0
    for the scene views (which the node corrects by the table)."""
    if meta.get("support") is not None:
        return [float(v) for v in meta["support"]]
    if meta.get("mode") == "tcp" and meta.get("tcp_true") is not None:
        b, t = np.asarray(meta["tcp_belief"], float), np.asarray(meta["tcp_true"], float)
        to_belief = b @ np.linalg.inv(t)
        n = to_belief[:3, :3] @ np.array([0.0, 0.0, 1.0])
        p = to_belief @ np.array([t[0, 3], t[1, 3], 0.0, 1.0])
        return [*n, -float(n @ p[:3])]
    return [0.0, 0.0, 1.0, 0.0]


def run_one(binary: Path, dump: Path, meta_file: Path, overrides):
    meta = json.loads(meta_file.read_text(encoding="utf-8"))
    scene, mode, name = meta["scene"], meta["mode"], meta["object"]
    cmd = [str(binary), str(dump / f"{scene}.yaml"), str(meta_file.with_suffix(".pcd")), name, mode]
    cmd += [repr(float(v)) for v in meta["viewpoint"]]
    if meta.get("decision_threshold") is not None:
        cmd.append(f"decision_threshold={meta['decision_threshold']}")
    if not any(o.startswith("support=") for o in overrides):
        cmd.append("support=" + ",".join(f"{v:.9g}" for v in support_plane(meta)))
    cmd += list(overrides)
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    row = {"scene": scene, "mode": mode, "object": name, "calib": calibrated(meta)}
    try:
        status, secs, pose, discrete, axis = parse_output(p.stdout, p.stderr)
    except ValueError as e:
        print(f"[offline vision] {scene} {mode} {name}: {e}", file=sys.stderr)
        return {**row, "status": -1, "time": float("nan")}
    row.update(status=status, time=secs)
    if status == 1:
        row.update(judge(pose, meta, discrete, axis))
    return row


def calibrated(meta):
    """Whether the dump's scene has calibration errors, as the benchmark wrote it (None in
    dumps made before it did)."""
    return None if meta.get("calib") is None else bool(meta["calib"])


def summary(rows) -> list[str]:
    out = []
    for mode in ("scene", "tcp"):
        for calib in (False, True, None):
            sel = [r for r in rows if r["mode"] == mode and r.get("calib") == calib]
            if not sel:
                continue
            ok = [r for r in sel if r["status"] == 1]

            def stat(key, rs=ok):
                v = np.array([r.get(key, float("nan")) for r in rs], dtype=float)
                v = v[np.isfinite(v)]
                return (float(np.median(v)), float(v.max())) if len(v) else (math.nan, math.nan)

            line = (
                f"{mode:5s} calib. errors {CALIB_LABEL[calib]:3s} found {len(ok)}/{len(sel)}"
                " pos mm {:.2f}/{:.2f} ang deg {:.2f}/{:.2f}".format(
                    *stat("pos_mm"), *stat("ang_deg")
                )
                + " time s {:.3f}/{:.3f}".format(*stat("time", sel))
            )
            if mode == "tcp" and calib is not False:
                line += " rel. TCP mm {:.2f}/{:.2f} deg {:.2f}/{:.2f}".format(
                    *stat("rel_pos_mm"), *stat("rel_ang_deg")
                )
            out.append(line + "  (median/max)")
    return out


def write_rows(rows, path: Path):
    with open(path, "w", encoding="utf-8") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


def read_rows(path: Path):
    return [json.loads(ln) for ln in Path(path).read_text(encoding="utf-8").splitlines() if ln]


def changes(before, after, n=5):
    """The estimates whose angle (relative to the TCP at close range) changed most."""
    key = lambda r: (r["scene"], r["mode"], r["object"])  # noqa: E731
    old = {key(r): r for r in before if r["status"] == 1}
    diffs = []
    for r in after:
        o = old.get(key(r))
        if o is None or r["status"] != 1:
            continue
        k = "rel_ang_deg" if math.isfinite(r.get("rel_ang_deg", math.nan)) else "ang_deg"
        diffs.append((r[k] - o[k], key(r), o[k], r[k]))
    diffs.sort()
    fmt = lambda d: f"{' '.join(d[1])}: {d[2]:.2f} -> {d[3]:.2f}"  # noqa: E731
    return [fmt(d) for d in diffs[:n]], [fmt(d) for d in diffs[::-1][:n]]


def parse_args(argv=None) -> argparse.Namespace:
    """The command line; NAME=VALUE overrides may stand before or after the options."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("dump", type=Path)
    ap.add_argument("overrides", nargs="*", help="NAME=VALUE for locate_offline")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--against", type=Path)
    ap.add_argument("--mode", choices=("scene", "tcp"))
    ap.add_argument("--jobs", type=int, default=1, help="parallel runs (times then overlap)")
    return ap.parse_intermixed_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    binary = locate_offline_binary()
    if not binary.exists():
        print(f"{binary} is missing: build the workspace (catkin_make)", file=sys.stderr)
        return 2
    metas = sorted(args.dump.glob("*__*__*.json"))
    metas = [m for m in metas if args.mode is None or f"__{args.mode}__" in m.name]
    if not metas:
        print(f"no dumped clouds in {args.dump} (bench vision --dump DIR)", file=sys.stderr)
        return 2
    bad = [o for o in args.overrides if "=" not in o]
    if bad:
        print(f"overrides must be NAME=VALUE: {bad}", file=sys.stderr)
        return 2
    with ThreadPoolExecutor(max(1, args.jobs)) as ex:
        rows = list(ex.map(lambda m: run_one(binary, args.dump, m, args.overrides), metas))
    for r in rows:
        print(
            " ".join(
                f"{r.get(k, math.nan):.3f}" if k in FIELDS[4:] else str(r.get(k)) for k in FIELDS
            )
        )
    if args.out:
        write_rows(rows, args.out)
    if args.against:
        before = read_rows(args.against)
        print("before:", *summary(before), sep="\n  ")
        print("after:", *summary(rows), sep="\n  ")
        better, worse = changes(before, rows)
        print("most improved:", *better, sep="\n  ")
        print("most worsened:", *worse, sep="\n  ")
    else:
        print(*summary(rows), sep="\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
