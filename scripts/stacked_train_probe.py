"""Time one stacked training as the DAG's ``train`` job runs it, per block of episodes.

Usage (from any checkout, e.g. a worktree of an older commit, to compare like with like):

    PYTHONPATH=<checkout>/src python scripts/stacked_train_probe.py TASK EPISODES TAG [nocpp]

Trains seeds 0-7 of the paper config's ``dgql`` on TASK for EPISODES episodes in one
process on one thread (``train_seeds``, as ``workflow/scripts/train.py`` does), writes the
policies and curves under ``/tmp/stacked-train-probe/TAG`` and prints the CPU and wall
seconds of the run, the wall seconds of each block of 25 episodes (the first holds the
compilation, or the loading of cached graphs) and the peak RSS. ``nocpp`` turns inductor's
C++ graph wrappers off. Used for docs/PERFORMANCE.md, *Again at 902e0d9*.
"""

import dataclasses
import os
import resource
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import torch

from swarmscale.bench.train import _paper_run
from swarmscale.learn.train import train_seeds

BLOCK = 25


def main(task: str, episodes: int, tag: str, nocpp: bool) -> None:
    """Train, time and print (module docstring)."""
    torch.set_num_threads(1)
    if nocpp:
        import swarmscale.learn.inductor as inductor
        inductor.CPP_WRAPPER = False
    run = _paper_run(task, episodes, None)
    runs = [dataclasses.replace(run, seed=s) for s in range(8)]
    out = f"/tmp/stacked-train-probe/{tag}"
    os.makedirs(out, exist_ok=True)
    c0, w0 = time.process_time(), time.perf_counter()
    train_seeds(runs, [f"{out}/policy-{s}.pt" for s in range(8)],
                [f"{out}/curve-{s}.parquet" for s in range(8)])
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    curve = pq.read_table(f"{out}/curve-0.parquet").to_pandas()
    ends = curve.groupby("episode").wall_seconds.first().to_numpy()
    blocks = np.diff([0.0] + [ends[i - 1] for i in range(BLOCK, episodes + 1, BLOCK)])
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024
    print(f"{tag}: cpu {cpu:.1f} s, wall {wall:.1f} s, per {BLOCK} episodes "
          f"{np.round(blocks, 1).tolist()} s, peak RSS {rss} MB", flush=True)


if __name__ == "__main__":
    if len(sys.argv) not in (4, 5) or (len(sys.argv) == 5 and sys.argv[4] != "nocpp"):
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3], len(sys.argv) == 5)
