"""Distance-field benchmark: the motion node's field of a task map, by the `edt` package
(what euroc_motion uses) against scipy.ndimage.distance_transform_edt (what it used).

The maps: each task 4 scene's hidden obstacles (true boxes, from the scene file: a
benchmark, not the framework) at 1 cm over the vision node's map bounds (the table
± 0.1 m, z from -0.05 to 1.5 m), with the space behind each obstacle, seen from the
mast, marked unknown as the cameras leave it. Time: the median of `--repeat` runs, wall
seconds, this process alone; the two transforms must agree to float precision.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from euroc_eval.report import machine, table, write_section

SCENES = ("task4_v1_1", "task4_v2_2", "task4_v3_3")


def task_map(scene_name: str, resolution: float = 0.01):
    from euroc_description.poses import pose_to_matrix
    from euroc_motion.maps import grid_from_boxes
    from euroc_sim.scenes import SceneLibrary

    scene = SceneLibrary().load(scene_name)
    sx, sy = scene.description.table.size
    boxes = []
    for o in (scene.internal.get("obstacles") or {}).values():
        T = pose_to_matrix(o["start_pose"])
        for s in o["shape"]:
            boxes.append((T @ pose_to_matrix(s.get("pose", [0.0] * 6)), np.asarray(s["size"])))
    lo, hi = (-sx / 2 - 0.1, -sy / 2 - 0.1, -0.05), (sx / 2 + 0.1, sy / 2 + 0.1, 1.5)
    grid, origin, res = grid_from_boxes(boxes, lo, hi, resolution)
    # unknown: the cells behind an occupied cell along -x (away from the mast at +x)
    occupied = grid == 1
    behind = np.maximum.accumulate(occupied[::-1], axis=0)[::-1] & ~occupied
    grid[behind] = 2
    return grid, origin, res


def transforms(grid):
    import edt
    from scipy.ndimage import distance_transform_edt

    free = np.zeros(tuple(np.array(grid.shape) + 2), dtype=bool)
    free[1:-1, 1:-1, 1:-1] = grid == 0
    return {
        "scipy.ndimage": lambda: distance_transform_edt(free),
        "edt": lambda: edt.edt(free, black_border=False, parallel=1),
    }


def run(scenes, repeat: int) -> list[list]:
    rows = []
    for name in scenes:
        grid, _, _ = task_map(name)
        fns = transforms(grid)
        times, results = {}, {}
        for key, fn in fns.items():
            ts = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                results[key] = fn()
                ts.append(time.perf_counter() - t0)
            times[key] = statistics.median(ts)
        diff = float(np.max(np.abs(results["scipy.ndimage"] - results["edt"])))
        rows.append(
            [
                name,
                "×".join(str(n) for n in grid.shape),
                times["scipy.ndimage"],
                times["edt"],
                times["scipy.ndimage"] / times["edt"],
                diff,
            ]
        )
        print(f"{name}: scipy {times['scipy.ndimage']:.2f} s, edt {times['edt']:.2f} s", flush=True)
    return rows


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m euroc_eval.bench field", description=__doc__)
    ap.add_argument("--scenes", nargs="+", default=list(SCENES))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-write", action="store_true")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    rows = run(args.scenes, max(1, args.repeat))
    body = table(
        ["scene", "cells", "scipy s", "edt s", "scipy / edt", "max difference (cells)"], rows
    )
    text = (
        f"Machine: {machine()}. `python -m euroc_eval.bench field`: the motion node's distance "
        "field by the `edt` package (what euroc_motion uses) against "
        "`scipy.ndimage.distance_transform_edt` (what it used), wall seconds in one process.\n"
        "Maps: the hidden obstacles of each scene at 1 cm over the vision node's bounds, the "
        "space behind them (from the mast) unknown; median of "
        f"{max(1, args.repeat)} runs.\n\n{body}\n"
    )
    print(body)
    if not args.no_write:
        write_section("distance_field", "Distance field (euroc_motion)", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
