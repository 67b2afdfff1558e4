#!/usr/bin/env python3
"""Stage a scene for a run: write its flattened copy or a variant into a folder.

    stage_scene.py <scene> <out_dir> [--seed N] [--identity] [--scene-dirs D ...]

Without ``--seed`` (or with ``--identity``) it writes the identity copy
``<scene>_identity.yml`` (includes flattened, only task_name and log_filename changed);
with ``--seed N`` the variant ``<scene>_var<N>.yml`` of ``euroc_eval.variants``; with
``--only OBJ ...`` the identity copy with only those objects and their zones,
``<scene>_only_<OBJ>.yml``. The
folder is created. It prints only the new scene's name on stdout, without a newline, so
that a roslaunch ``<param name="scene" command="$(find euroc_tests)/stage_scene.py ..."/>``
gets exactly the name; errors go to stderr with exit code 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _import_path() -> None:
    """Without a sourced env.sh, find the packages in the source tree."""
    root = Path(__file__).resolve().parent.parent
    for pkg in ("euroc_eval", "euroc_sim", "euroc_description"):
        src = root / "src" / pkg / "src"
        if src.is_dir() and str(src) not in sys.path:
            sys.path.append(str(src))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("out_dir")
    ap.add_argument("--seed", type=int, default=None, help="write variant N (default: identity)")
    ap.add_argument("--identity", action="store_true", help="write the identity copy")
    ap.add_argument("--scene-dirs", nargs="*", default=[], help="extra folders to read from")
    ap.add_argument(
        "--only", nargs="+", default=[], help="keep only these objects (and their zones)"
    )
    args = ap.parse_args(argv)
    _import_path()
    try:
        from euroc_eval.variants import write_variant

        identity = args.identity or args.seed is None
        path = write_variant(
            args.scene, args.out_dir, args.seed, identity, args.scene_dirs, keep=args.only
        )
    except Exception as err:  # noqa: BLE001 - every failure: a message on stderr, exit code 1
        print(f"stage_scene: {type(err).__name__}: {err}", file=sys.stderr)
        return 1
    sys.stdout.write(path.stem)
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
