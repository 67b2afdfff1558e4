"""ICP benchmark: the vision's own point-to-point ICP against PCL's IterativeClosestPoint.

`locate_offline` (devel/lib/euroc_vision, tcp parameters) locates the object of each
recorded TCP view of src/euroc_vision/test/data twice per case, `icp_impl=own` and
`icp_impl=pcl`, from the same starts. The inputs are written into a temporary folder:
per view the recorded cloud in the object's colour plus a grey scatter (every 7th point,
0.3 m aside: the colour filter's work), a noisy copy (every second point, Gaussian noise
of 2 mm, `--seed`) and a twin (the object's points again 0.4 m, 0.1 m aside: a decoy;
either copy is a right answer), and the description of the six objects. Errors against
the truth the view recorded, angles modulo the symmetries `locate_offline` reports, over
the runs with a pose (FOUND or AMBIGUOUS); a failure: NOT_FOUND, more than 5 mm or 3°.
Time: the whole locate call, the fastest of `--reps`; ICP stage: the StageTimer's
"seed icp" + "dense icp" laps of that call (`EUROC_VISION_TIMING=1`).
"""

from __future__ import annotations

import argparse
import math
import os
import random
import statistics
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from euroc_eval.report import BENCHMARKS_MD, REPO, machine, table, write_section

DATA = REPO / "src" / "euroc_vision" / "test" / "data"
LOCATE = REPO / "devel" / "lib" / "euroc_vision" / "locate_offline"
IMPLS = ("own", "pcl")
MAX_POS_MM, MAX_ANG_DEG = 5.0, 3.0
TWIN_SHIFT = (0.4, 0.1, 0.0)
SCATTER_SHIFT, SCATTER_EVERY, SCATTER_RGB = 0.3, 7, (200, 200, 200)
NOISE_SIGMA = 0.002


@dataclass(frozen=True)
class View:
    """A recorded view: the object it shows, its shape and the gtest's extra parameters."""

    obj: str
    rgb: tuple[int, int, int]
    shape: tuple  # ("cube", edge) or ("handle", bar length)
    extra: tuple[str, ...] = ()


# In this order: the noisy copies draw from one generator, view after view.
VIEWS = {
    "task1_v1_tcp_blue_handle": View("blue_handle", (0, 0, 255), ("handle", 0.25)),
    "task4_v2_1_tcp_green_handle": View("green_handle", (0, 255, 0), ("handle", 0.27)),
    "task4_v1_3_tcp_yellow_cube": View(
        "yellow_cube", (255, 255, 0), ("cube", 0.05), ("decision_threshold=0.00305",)
    ),
    "task2_v3_1_tcp_green_cube": View("green_cube", (0, 255, 0), ("cube", 0.045)),
    "task2_v3_3_tcp_green_cube_noisy": View(
        "green_cube2", (0, 255, 0), ("cube", 0.045), ("decision_threshold=0.00535",)
    ),
    "task2_v1_3_tcp_red_cube_noisy": View(
        "red_cube", (255, 0, 0), ("cube", 0.05), ("decision_threshold=0.00533",)
    ),
}
# The starts: the node's seeds, two other seed sets, RANSAC alone.
STARTS = {
    "node": (),
    "yaw3": ("yaw_seeds=3", "box_yaw_seeds=0"),
    "noaxis": ("axis_seeds=0", "box_yaw_seeds=0"),
    "ransac": ("seed_accept_inliers=1.1", "ransac_iterations=500", "seed=7"),
}
VARIANTS = ("rec", "noisy", "twin")  # the twin from the node's starts only


# --- inputs ----------------------------------------------------------------------------


def read_xyz(path: Path) -> dict:
    """A recorded view: its points, viewpoint (strings, as written), support plane, truth."""
    rec = {"points": [], "viewpoint": None, "support": None, "truth": np.eye(4)}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.startswith("# viewpoint"):
            rec["viewpoint"] = line.split()[2:5]
        elif line.startswith("# pose"):
            rows = [float(v) for v in line.split(")", 1)[1].split()]
            rec["truth"][:3, :] = np.array(rows).reshape(3, 4)
        elif line.startswith("# support"):
            rec["support"] = line.split(")", 1)[1].split()
        elif line.strip() and not line.startswith("#"):
            rec["points"].append(tuple(float(v) for v in line.split()))
    return rec


def pcd_text(points: list) -> str:
    """An ASCII PCD of (x, y, z, (r, g, b)) points, colour packed as PCL's rgb."""
    n = len(points)
    lines = [
        "VERSION .7",
        "FIELDS x y z rgb",
        "SIZE 4 4 4 4",
        "TYPE F F F U",
        "COUNT 1 1 1 1",
        f"WIDTH {n}",
        "HEIGHT 1",
        "VIEWPOINT 0 0 0 1 0 0 0",
        f"POINTS {n}",
        "DATA ascii",
    ]
    lines += [
        f"{x:.6f} {y:.6f} {z:.6f} {(r << 16) | (g << 8) | b}" for x, y, z, (r, g, b) in points
    ]
    return "\n".join(lines) + "\n"


def shape_yaml(name: str, view: View) -> str:
    hexcol = "".join(f"{c:02x}" for c in view.rgb)
    kind, size = view.shape
    head = f"  {name}:\n    color: '{hexcol}'\n    shape:\n"
    if kind == "cube":
        return head + f"      - {{type: box, size: [{size}, {size}, {size}]}}\n"
    end = size / 2 + 0.025  # a bar between two 5 cm end cubes
    box = "      - {{type: box, size: [0.05, 0.05, 0.05], pose: [{}, 0, 0, 0, 0, 0]}}\n"
    bar = (
        f"{{type: cylinder, radius: 0.01, length: {size}, pose: [0, 0, 0, 0, {math.pi / 2!r}, 0]}}"
    )
    return head + f"      - {bar}\n" + box.format(-end) + box.format(end)


def view_clouds(points: list, rgb: tuple, rng: random.Random) -> dict:
    """The three clouds of a view: as recorded (with the scatter), noisy, twin."""
    rec = [(x, y, z, rgb) for x, y, z in points]
    rec += [(x + SCATTER_SHIFT, y, z, SCATTER_RGB) for x, y, z in points[::SCATTER_EVERY]]
    dx, dy, dz = TWIN_SHIFT
    twin = rec + [(x + dx, y + dy, z + dz, c) for x, y, z, c in rec if c == rgb]
    g = NOISE_SIGMA
    noisy = [
        (x + rng.gauss(0, g), y + rng.gauss(0, g), z + rng.gauss(0, g), c)
        for x, y, z, c in rec[::2]
    ]
    return {"rec": rec, "noisy": noisy, "twin": twin}


def write_inputs(folder: Path, seed: int, data: Path = DATA) -> dict:
    """desc.yaml and <stem>_<variant>.pcd for every view; returns {stem: read_xyz(...)}."""
    folder = Path(folder)
    desc = "table:\n  size: [2.0, 2.0]\nobjects:\n"
    desc += "".join(shape_yaml(v.obj, v) for v in VIEWS.values())
    (folder / "desc.yaml").write_text(desc, encoding="utf-8")
    rng = random.Random(seed)
    recs = {}
    for stem, view in VIEWS.items():
        recs[stem] = read_xyz(data / f"{stem}.xyz")
        for variant, cloud in view_clouds(recs[stem]["points"], view.rgb, rng).items():
            (folder / f"{stem}_{variant}.pcd").write_text(pcd_text(cloud), encoding="utf-8")
    return recs


# --- errors ----------------------------------------------------------------------------


def quat_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def parse_symmetries(stderr: str) -> tuple[list, np.ndarray]:
    """locate_offline's `symmetries: q ... axis ax,ay,az` line: (rotations incl. I, axis)."""
    words = next(ln for ln in stderr.splitlines() if ln.startswith("symmetries:")).split()[1:]
    at = words.index("axis")
    group = [np.eye(3)] + [quat_matrix(*map(float, q.split(","))) for q in words[:at]]
    return group, np.array([float(v) for v in words[at + 1].split(",")])


def angle_error(r_true, r_est, group, axis) -> float:
    """Degrees, the smallest over the symmetries; with an axis, only the axis' direction."""
    best = math.pi
    for s in group:
        d = r_true.T @ r_est @ s
        if np.linalg.norm(axis) > 0.5:
            a = math.acos(float(np.clip((d @ axis) @ axis, -1, 1)))
        else:
            a = math.acos(float(np.clip((np.trace(d) - 1) / 2, -1, 1)))
        best = min(best, a)
    return math.degrees(best)


def pose_errors(t_est, t_true, group, axis, twin: bool) -> tuple[float, float]:
    """(position mm, angle deg); for a twin the nearer of the two copies."""
    truths = [t_true[:3, 3]]
    if twin:
        truths.append(t_true[:3, 3] + np.array(TWIN_SHIFT))
    pos = min(float(np.linalg.norm(t_est[:3, 3] - t)) for t in truths) * 1000.0
    return pos, angle_error(t_true[:3, :3], t_est[:3, :3], group, axis)


def icp_seconds(stderr: str) -> float:
    laps = [ln.split() for ln in stderr.splitlines()]
    return sum(float(w[-2]) for w in laps if w[:2] in (["seed", "icp"], ["dense", "icp"]))


# --- runs ------------------------------------------------------------------------------


def cases() -> list[tuple[str, str, str]]:
    """(stem, variant, start) in order; each run with both implementations."""
    return [
        (stem, v, s)
        for stem in VIEWS
        for v in VARIANTS
        for s in STARTS
        if v != "twin" or s == "node"
    ]


def locate_args(stem: str, variant: str, start: str, impl: str, rec: dict):
    args = [str(LOCATE), "desc.yaml", f"{stem}_{variant}.pcd", VIEWS[stem].obj, "tcp"]
    args += [*rec["viewpoint"], *VIEWS[stem].extra, *STARTS[start], f"icp_impl={impl}"]
    if rec["support"]:
        args.append("support=" + ",".join(rec["support"]))
    return args


def locate(folder: Path, case: tuple, impl: str, rec: dict, reps: int) -> dict:
    """One case with one implementation, the fastest of `reps` calls, judged."""
    stem, variant, start = case
    env = dict(os.environ, EUROC_VISION_TIMING="1", OMP_NUM_THREADS="2")
    args = locate_args(stem, variant, start, impl, rec)
    best = None
    for _ in range(reps):
        p = subprocess.run(
            args, cwd=folder, capture_output=True, text=True, env=env, timeout=300, check=False
        )
        out = p.stdout.split()
        if len(out) < 16:
            raise RuntimeError(f"locate_offline {' '.join(args[1:])}: {p.stderr.strip()}")
        if best is None or float(out[3]) < best[0]:
            best = (float(out[3]), out, p.stderr)
    secs, out, err = best
    t_est = np.eye(4)
    t_est[:3, :] = np.array([float(v) for v in out[4:16]]).reshape(3, 4)
    group, axis = parse_symmetries(err)
    pos, ang = pose_errors(t_est, rec["truth"], group, axis, variant == "twin")
    return dict(stem=stem, variant=variant, start=start, impl=impl, status=int(out[0]),
                inl=float(out[1]), pos=pos, ang=ang, secs=secs, icp=icp_seconds(err))  # fmt: skip


def run_all(folder: Path, recs: dict, reps: int) -> list[dict]:
    rows = []
    for case in cases():
        for impl in IMPLS:
            r = locate(folder, case, impl, recs[case[0]], reps)
            rows.append(r)
            print(
                f"{r['stem']:32s} {r['variant']:5s} {r['start']:6s} {impl} st={r['status']} "
                f"inl={r['inl']:.3f} pos={r['pos']:6.2f}mm ang={r['ang']:5.2f}deg "
                f"t={r['secs']:.3f}s icp={r['icp']:.3f}s",
                flush=True,
            )
    return rows


# --- tables ----------------------------------------------------------------------------


def failed(r: dict) -> bool:
    return r["status"] == 0 or r["pos"] > MAX_POS_MM or r["ang"] > MAX_ANG_DEG


def summarize(rows: list[dict]) -> dict:
    """Errors and inliers over the runs with a pose, counts and times over all."""
    nan = dict(pos=math.nan, ang=math.nan, inl=math.nan, secs=math.nan, icp=math.nan)
    med = statistics.median
    posed = [r for r in rows if r["status"] != 0] or [nan]
    timed = rows or [nan]
    return dict(
        n=len(rows),
        found=sum(r["status"] == 1 for r in rows),
        fail=sum(failed(r) for r in rows),
        pos=(med(r["pos"] for r in posed), max(r["pos"] for r in posed)),
        ang=(med(r["ang"] for r in posed), max(r["ang"] for r in posed)),
        inl=med(r["inl"] for r in posed),
        secs=med(r["secs"] for r in timed),
        icp=med(r["icp"] for r in timed),
    )


def pair(v: tuple) -> str:
    return f"{v[0]:.2f} / {v[1]:.2f}"


SUMMARY_HEADERS = ["ICP", "runs", "FOUND", "failures", "pos. median / max mm",
                   "ang. median / max °", "inlier ratio median", "time median s",
                   "ICP stage median s"]  # fmt: skip


def summary_rows(rows: list[dict]) -> list[list]:
    s = {impl: summarize([r for r in rows if r["impl"] == impl]) for impl in IMPLS}
    out = [
        [i, s[i]["n"], s[i]["found"], s[i]["fail"], pair(s[i]["pos"]), pair(s[i]["ang"]),
         f"{s[i]['inl']:.3f}", f"{s[i]['secs']:.3f}", f"{s[i]['icp']:.3f}"]
        for i in IMPLS
    ]  # fmt: skip
    o, p = s["own"], s["pcl"]

    def ratio(key):
        return tuple(a / b for a, b in zip(p[key], o[key], strict=True))

    out.append(["pcl / own", "", "", "", pair(ratio("pos")), pair(ratio("ang")), "",
                f"{p['secs'] / o['secs']:.2f}", f"{p['icp'] / o['icp']:.2f}"])  # fmt: skip
    return out


def view_headers() -> list[str]:
    n = sum(1 for c in cases() if c[0] == next(iter(VIEWS)))
    cols = ["pos. median / max mm", "ang. median / max °", "failures", "time median s"]
    return [f"view ({n} runs each)"] + [f"{i}: {c}" for i in IMPLS for c in cols]


def view_rows(rows: list[dict]) -> list[list]:
    out = []
    for stem in VIEWS:
        cells = [stem.replace("_tcp_", " ")]
        for impl in IMPLS:
            s = summarize([r for r in rows if r["stem"] == stem and r["impl"] == impl])
            cells += [pair(s["pos"]), pair(s["ang"]), s["fail"], f"{s['secs']:.3f}"]
        out.append(cells)
    return out


def findings(rows: list[dict]) -> str:
    """What the tables say, in sentences: the NOT_FOUND runs, where the two differ, verdict."""
    lost = [r for r in rows if r["status"] == 0]
    where = sorted(
        {f"{r['stem'].replace('_tcp_', ' ')} {r['variant']} from {r['start']}" for r in lost}
    )
    count = ", ".join(f"{sum(r['impl'] == i for r in lost)} {i}" for i in IMPLS)
    text = f"NOT_FOUND runs ({count}): {'; '.join(where) or 'none'}"
    if lost and all(VIEWS[r["stem"]].shape[0] == "handle" and r["start"] == "noaxis" for r in lost):
        text += " (the handles need the axis seeds)"
    diff = [
        (stem, cells[3], cells[7])
        for stem, cells in zip(VIEWS, view_rows(rows), strict=True)
        if cells[3] != cells[7]
    ]
    text += ". Failures differ on: " + (
        ", ".join(f"{s.replace('_tcp_', ' ')} ({o} own, {p} pcl)" for s, o, p in diff) or "no view"
    )
    if any(VIEWS[s].shape[0] == "cube" for s, _, _ in diff):
        text += (
            " (a cube seen from above pins the yaw weakly: the small difference of PCL's float "
            "estimation changes what the rest and outline steps start from)"
        )
    o, p = (summarize([r for r in rows if r["impl"] == i]) for i in IMPLS)
    better = p["fail"] < o["fail"] and p["ang"][1] <= o["ang"][1] and p["secs"] <= o["secs"]
    return text + (
        f".\n\nVerdict: {'switch to PCL' if better else 'keep ours'}: PCL's ICP has "
        f"{p['fail']} failures against our {o['fail']}, position "
        f"{pair((p['pos'][0] / o['pos'][0], p['pos'][1] / o['pos'][1]))}x ours (median / max), "
        f"angle {pair((p['ang'][0] / o['ang'][0], p['ang'][1] / o['ang'][1]))}x, and takes "
        f"{p['secs'] / o['secs']:.2f}x the time per locate call "
        f"({p['icp'] / o['icp']:.2f}x in the ICP stage)."
    )


# --- the section -----------------------------------------------------------------------

TITLE = "ICP: ours vs PCL's IterativeClosestPoint"
SUBSECTION = (
    "A subsection of the vision section in its own markers (as the map update's), so that "
    "`bench vision` keeps it."
)
ABOUT = (
    "`LocateParams::icp_impl` chooses the point-to-point ICP of the "
    'Aligner\'s coarse and dense refine steps: "own" (`icpPointToPoint`, the default) or '
    '"pcl" (`pcl::IterativeClosestPoint<PointXYZ, PointXYZ>`, PCL 1.13, SVD estimation, the '
    "model's kd-tree built once per model). Mapped one to one: the correspondence distances "
    "(coarse icp_max_correspondence; dense /2 then /4), the iterations (icp_iterations; the "
    "coarse stage half), the step criterion (TransformationEpsilon 1e-9 m² on the step's "
    "translation squared, TransformationRotationEpsilon 1 - 1e-7 on the cosine of its "
    "angle), the relative MSE change (EuclideanFitnessEpsilon 1e-5), the absolute MSE 1e-12 "
    "and the 3 pairs at least (PCL's defaults, ours the same). What differs: PCL estimates "
    "and accumulates the motion in float (ours: Umeyama in double). The support plane's "
    "yaw-only ICP and the outline's 2D ICP are ours either way."
)


def runs_text(args: argparse.Namespace, per_impl: int) -> str:
    cmd = "python -m euroc_eval.bench icp"
    if args.seed != DEFAULT_SEED or args.reps != DEFAULT_REPS:
        cmd += f" --seed {args.seed} --reps {args.reps}"
    return (
        f"Runs (`{cmd}`, `euroc_eval/bench_icp.py`): `locate_offline` (tcp parameters) on the "
        "six recorded TCP views of `src/euroc_vision/test/data`, written as PCD into a "
        "temporary folder with a grey scatter of other-coloured points: as recorded, a noisy "
        f"copy (every second point, 2 mm Gaussian noise, seed {args.seed}) and, from the node's "
        "starts only, a twin (a decoy copy 0.4 m away; either copy counts as right); the "
        "recorded support plane and the gtests' decision distances; starts: the node's seeds, "
        "`yaw_seeds=3 box_yaw_seeds=0`, `axis_seeds=0 box_yaw_seeds=0`, RANSAC only "
        "(`seed_accept_inliers=1.1 ransac_iterations=500 seed=7`); each with `icp_impl=own` "
        f"and `icp_impl=pcl`, {per_impl} runs per implementation, time the fastest of "
        f"{args.reps}. Errors against the recorded truth, angles modulo the symmetries "
        "`locate_offline` reports, over the runs with a pose (FOUND or AMBIGUOUS); a failure: "
        "NOT_FOUND, or more than 5 mm or 3°. Time: the whole locate call; ICP stage: the "
        'StageTimer\'s "seed icp" + "dense icp" laps (`EUROC_VISION_TIMING=1`; they include '
        "the scoring of the coarse fits)."
    )


def write_icp_section(text: str) -> None:
    """write_section, then the heading one level down: a subsection of the vision section."""
    write_section("vision_icp", TITLE, text)
    begin = "<!-- section:vision_icp -->\n"
    md = BENCHMARKS_MD.read_text(encoding="utf-8")
    BENCHMARKS_MD.write_text(md.replace(begin + "## ", begin + "### "), encoding="utf-8")


DEFAULT_SEED, DEFAULT_REPS = 5, 3


def load_average() -> str:
    return Path("/proc/loadavg").read_text(encoding="utf-8").split()[0]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m euroc_eval.bench icp", description=__doc__)
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help="the noisy copies' noise")
    ap.add_argument("--reps", type=int, default=DEFAULT_REPS, help="calls per run, fastest kept")
    ap.add_argument("--keep", type=Path, help="write the inputs here (kept) instead of a temp dir")
    ap.add_argument("--no-write", action="store_true", help="do not rewrite docs/benchmarks.md")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    args.reps = max(1, args.reps)
    if not LOCATE.exists():
        print(f"{LOCATE} is not built (catkin build euroc_vision)")
        return 1
    load0 = load_average()
    with tempfile.TemporaryDirectory(prefix="bench_icp_") as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        rows = run_all(folder, write_inputs(folder, args.seed), args.reps)
    summary = table(SUMMARY_HEADERS, summary_rows(rows))
    views = table(view_headers(), view_rows(rows))
    print(f"\n{summary}\n\nPer view:\n{views}")
    if not args.no_write:
        load = f"load average {load0} at the start, {load_average()} at the end"
        text = (
            f"{SUBSECTION} Machine: {machine()}; {load}. {ABOUT}\n\n"
            f"{runs_text(args, len(rows) // len(IMPLS))}"
            f"\n\n{summary}\n\nPer view:\n{views}\n\n{findings(rows)}\n"
        )
        write_icp_section(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
