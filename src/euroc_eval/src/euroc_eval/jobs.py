"""Which runs a harness invocation makes: scenes x seeds x repeats, sharded.

ROS-free. A `Job` is one run of one scene with one seed; its key (`<scene>_s<seed>`, plus
`_r<k>` when a scene runs more than once per seed) names its folder under the run's
results folder. Sharding deals the sorted jobs round-robin, so that every shard gets a
mix of scenes and seeds and the shards together are exactly the whole set.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass

# The tasks the framework solves: the default scene set is every scene of these tasks.
FRAMEWORK_TASKS: tuple[int, ...] = (1, 2, 3, 4)

_TASK_RE = re.compile(r"^task(\d+)(?:_|$)")


def task_of(scene: str) -> int | None:
    """The task number of a scene name (`task2_v1_3` -> 2), None if it names no task."""
    m = _TASK_RE.match(scene)
    return int(m.group(1)) if m else None


@dataclass(frozen=True)
class Job:
    scene: str
    seed: int = 0
    repeat: int = 0  # index of the repetition (0-based)
    repeats: int = 1  # how many repetitions of this scene and seed there are

    @property
    def key(self) -> str:
        base = f"{self.scene}_s{self.seed}"
        return base if self.repeats <= 1 else f"{base}_r{self.repeat}"

    @property
    def task(self) -> int | None:
        return task_of(self.scene)

    def to_dict(self) -> dict:
        return {**asdict(self), "key": self.key, "task": self.task}


def default_scenes(names: list[str], tasks=FRAMEWORK_TASKS) -> list[str]:
    """The scenes among `names` that belong to one of `tasks`, sorted."""
    return sorted(n for n in names if task_of(n) in set(tasks))


def make_jobs(scenes: list[str], seeds=(0,), repeat: int = 1) -> list[Job]:
    """Every scene with every seed, `repeat` times each; scenes and seeds deduplicated
    in their given order. Raises ValueError on an empty set or repeat < 1."""
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    scenes = list(dict.fromkeys(scenes))
    seeds = list(dict.fromkeys(int(s) for s in seeds))
    if not scenes:
        raise ValueError("no scenes to run")
    if not seeds:
        raise ValueError("no seeds given")
    return [
        Job(scene, seed, k, repeat) for scene in scenes for seed in seeds for k in range(repeat)
    ]


def parse_shard(text: str) -> tuple[int, int]:
    """`"i/n"` (1 <= i <= n) -> (i, n). Raises ValueError with the reason."""
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", text or "")
    if not m:
        raise ValueError(f"shard must look like i/n (e.g. 2/4), got {text!r}")
    i, n = int(m.group(1)), int(m.group(2))
    if n < 1 or not 1 <= i <= n:
        raise ValueError(f"shard {text!r}: need 1 <= i <= n")
    return i, n


def shard(jobs: list[Job], i: int, n: int) -> list[Job]:
    """Shard i of n (1-based): every n-th job of the jobs sorted by key, from the i-th."""
    if n < 1 or not 1 <= i <= n:
        raise ValueError(f"shard {i}/{n}: need 1 <= i <= n")
    ordered = sorted(jobs, key=lambda j: j.key)
    return ordered[i - 1 :: n]
