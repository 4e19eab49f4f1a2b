"""How long do all evaluations of a study take? A measured projection.

``swarmscale bench eval [--config config/config.yaml ...] [--sizes 10 20 30]``

Runs real evaluation jobs (:func:`swarmscale.evaluation.evaluate.evaluate_group`
for one (seed, N), outputs in a temporary directory) for a sample of swarm
sizes, for every task and every kind of policy (a randomly initialised graph
Q-network saved as a checkpoint for each learned variant, and every
baseline), one thread each. Job time is
split into its parts (env construction + rollout, metrics, Parquet, MCAP)
and fitted as ``a + b N + c N^2`` per (task, policy kind), then summed over
every job of ``StudyConfig.eval_jobs()``.

The fixed per-job costs that a Snakemake ``script:`` job pays before any
evaluation are measured separately in fresh interpreters: Python start and
the imports of ``swarmscale.evaluation.evaluate`` (torch, VMAS, PyG) and of
``snakemake``. Two projections are printed for ``--cores`` cores (default
2, with the parallel efficiency ``--efficiency`` of one-thread torch
processes, measured in docs/PERFORMANCE.md):

* one job per (task, variant, seed, N), the DAG as it is: compute + fixed cost per job;
* one job per (task, variant, seed) looping over all N in one process
  (:func:`swarmscale.evaluation.evaluate.evaluate_group` with one seed): the fixed
  cost is paid once per policy instead of once per size;
* one job per (task, variant) playing all seeds of a size in one VMAS batch
  (:func:`swarmscale.evaluation.evaluate.evaluate_group`), timed directly (the ablation
  variants' smaller seed sets are scaled linearly, which overstates them:
  VMAS cost is nearly flat in the batch size).

Throughput is reported as jobs/s, episodes/s and env steps/s (one env step
= one step of one episode, i.e. N agent-steps).
"""

from __future__ import annotations

import argparse
import logging
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from swarmscale.config import BASELINES, StudyConfig, load_config, validate_config

log = logging.getLogger(__name__)


def fixed_overhead(repeats: int = 2) -> dict[str, float]:
    """Seconds of a fresh interpreter that imports what an evaluation job imports.

    Returns:
        ``python`` (bare start), ``imports`` (start + swarmscale.evaluation.evaluate and the
        checkpoint/execute modules) and ``snakemake`` (the same + snakemake), wall
        seconds, and the same keys with ``_cpu`` (CPU seconds), minima over repeats.
    """
    cmds = {
        "python": "pass",
        "imports": "import swarmscale.evaluation.evaluate, swarmscale.policy.checkpoint, "
                   "swarmscale.policy.execute",
        "snakemake": "import snakemake.script, snakemake.io; "
                     "import swarmscale.evaluation.evaluate, "
                     "swarmscale.policy.checkpoint, swarmscale.policy.execute",
    }
    out = {}
    for name, code in cmds.items():
        times, cpus = [], []
        for _ in range(repeats):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append(r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
        out[name] = min(times)
        out[f"{name}_cpu"] = min(cpus)
    return out


def time_job(study: StudyConfig, task: str, variant: str, n: int, policy: Path | None,
             root: Path) -> dict[str, float]:
    """Wall seconds of one in-process evaluation job, by part, and its CPU seconds (``cpu``)."""
    from swarmscale.evaluation import evaluate as ev

    parts: dict[str, float] = {}
    orig = {name: getattr(ev, name) for name in
            ("rollout_blocks", "episode_metrics", "write_table", "write_trajectories")}

    def timed(name):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return orig[name](*args, **kwargs)
            finally:
                parts[name] = parts.get(name, 0.0) + time.perf_counter() - t0
        return wrapper

    for name in orig:
        setattr(ev, name, timed(name))
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        out = root / f"{task}-{variant}-{n}"
        seed = study.seeds[0]
        ev.evaluate_group(study, task, variant, {(seed, n): ev.job_paths(out)}, {seed: policy},
                          threads=1)
        parts["total"] = time.perf_counter() - t0
        parts["cpu"] = time.process_time() - c0
    finally:
        for name, fn in orig.items():
            setattr(ev, name, fn)
    parts["mcap_bytes"] = float((out / "trajectories.mcap").stat().st_size)
    return parts


def time_group(study: StudyConfig, task: str, variant: str, n: int,
               ckpts: dict[int, Path | None], root: Path) -> float:
    """CPU seconds of one (task, variant, N) over every seed in one VMAS batch."""
    from swarmscale.evaluation.evaluate import evaluate_group

    outs = {}
    for s in ckpts:
        d = root / f"group-{task}-{variant}-{s}-{n}"
        d.mkdir(parents=True, exist_ok=True)
        outs[(s, n)] = (d / "episodes.parquet", d / "positions.parquet", d / "trajectories.mcap")
    c0 = time.process_time()
    evaluate_group(study, task, variant, outs, ckpts, threads=1)
    return time.process_time() - c0


def batch_factor(study: StudyConfig, n: int) -> dict[str, float]:
    """Rollout CPU seconds of one batch of ``episodes`` vs one of ``len(seeds) * episodes``."""
    from swarmscale.evaluation.evaluate import rollout
    from swarmscale.policy.baselines import GreedyPolicy

    task = study.task_configs[study.tasks[-1]]
    e, s = study.evaluate.episodes, len(study.seeds)
    out = {"n": n, "seeds": s}
    for key, b in (("small", e), ("big", e * s)):
        t0 = time.process_time()
        rollout(GreedyPolicy(task.agent_radius), task, n, list(range(b)), 5)
        out[key] = time.process_time() - t0
    return out


def project(label, jobs, fits, fixed, episodes_per_job, steps, rate, cores, efficiency,
            n_main_seeds) -> None:
    """Print the projected wall time of ``jobs`` in the three job layouts."""
    compute = 0.0
    mbytes = 0.0
    groups = set()
    for task, variant, seed, n in jobs:
        kind = variant if variant in BASELINES else "learned"
        compute += fits[(task, kind)]["time"](n)
        mbytes += fits[(task, kind)]["mb"](n)
        groups.add((task, variant, seed))
    episodes = len(jobs) * episodes_per_job
    env_steps = episodes * steps
    per_job = compute + len(jobs) * fixed
    per_group = compute + len(groups) * fixed
    print(f"\n{label}: {len(jobs)} evaluation jobs ({len(groups)} (task, variant, seed) "
          f"groups), {episodes} episodes, {env_steps} env steps, MCAP ~{mbytes / 1e3:.2f} GB")
    print(f"  in-process compute {compute:.0f} CPU s: {len(jobs) / compute:.2f} jobs/s, "
          f"{episodes / compute:.0f} episodes/s, {env_steps / compute:.0f} env steps/s per core")
    print(f"  projected on {cores} cores (efficiency {efficiency:.2f}):")
    print(f"    one job per (task, variant, seed, N): {per_job / rate / 60:5.1f} min "
          f"(fixed per-job cost {len(jobs) * fixed / per_job:.0%} of it)")
    print(f"    one job per (task, variant, seed):    {per_group / rate / 60:5.1f} min")
    print(f"    compute only:                         {compute / rate / 60:5.1f} min")
    if all("group" in f for f in fits.values()):
        per_size = {}
        for task, variant, seed, n in jobs:
            kind = variant if variant in BASELINES else "learned"
            per_size.setdefault((task, variant, n), (kind, set()))[1].add(seed)
        grouped = 0.0
        for (task, _, n), (kind, seeds) in per_size.items():
            # measured with every main seed in the batch; scaled for smaller seed sets
            grouped += fits[(task, kind)]["group"](n) * len(seeds) / n_main_seeds
        variants = {(t, v) for t, v, _ in groups}
        total = grouped + len(variants) * fixed
        print(f"    one job per (task, variant), all seeds of a size in one VMAS batch "
              f"(evaluate_group): {total / rate / 60:5.1f} min ({len(variants)} jobs; "
              f"compute {grouped:.0f} CPU s)")


def _fit(ns: Sequence[int], ts: Sequence[float]):
    deg = min(2, len(ns) - 1)
    coef = np.polyfit(np.asarray(ns, float), np.asarray(ts, float), deg)
    return lambda n: float(np.polyval(coef, n))


def command(args: argparse.Namespace) -> int:
    """``swarmscale bench eval``: measure sample jobs, project every evaluation, print a summary.

    Args:
        args: The parsed flags of :func:`swarmscale.cli.build_parser`'s ``bench eval``
            (``config``, ``sizes``, ``cores``, ``no_group``, ``efficiency``).
    """
    study = validate_config(load_config(args.config))
    sizes_all = sorted(set(study.evaluate.n_agents))
    sizes = args.sizes or sorted({sizes_all[0], sizes_all[len(sizes_all) // 2], sizes_all[-1]})
    torch.set_num_threads(1)
    load_before = os.getloadavg()
    overhead = fixed_overhead()
    kinds = ["learned", *study.baselines]
    fits: dict[tuple[str, str], dict[str, object]] = {}
    rows = []
    group_rows = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        from swarmscale.policy.checkpoint import save_policy
        from swarmscale.policy.model import GraphQNetwork

        for task in study.tasks:
            seed_ckpts = {}
            for s in study.seeds:  # one random-init checkpoint per seed (same weights)
                run = study.run(task, study.variants[0], s)
                torch.manual_seed(0)
                seed_ckpts[s] = save_policy(root / task / f"policy-{s}.pt",
                                            GraphQNetwork(run.model), run, 0, 0.0)
            ckpt = seed_ckpts[study.seeds[0]]
            for kind in kinds:
                variant = study.variants[0] if kind == "learned" else kind
                times, mb = [], []
                for n in sizes:
                    p = time_job(study, task, variant, n, ckpt if kind == "learned" else None,
                                 root)
                    times.append(p["cpu"])
                    mb.append(p["mcap_bytes"] / 1e6)
                    rows.append((task, kind, n, p))
                fits[(task, kind)] = {"time": _fit(sizes, times), "mb": _fit(sizes, mb)}
                if not args.no_group:
                    ckpts = {s: (seed_ckpts[s] if kind == "learned" else None)
                             for s in study.seeds}
                    gt = [time_group(study, task, variant, n, ckpts, root) for n in sizes]
                    fits[(task, kind)]["group"] = _fit(sizes, gt)
                    group_rows.append((task, kind, gt))

    for task, kind, gt in group_rows:
        per = ", ".join(f"N={n}: {t:.2f} CPU s" for n, t in zip(sizes, gt, strict=True))
        print(f"{task:<20}{kind:<9} all {len(study.seeds)} seeds in one batch "
              f"(evaluate_group): {per}")
    batch = batch_factor(study, sizes[len(sizes) // 2])
    ev = study.evaluate
    steps = max(study.task_configs[t].max_steps for t in study.tasks)
    load = os.getloadavg()
    print(f"load average before/after: {load_before[0]:.1f} / {load[0]:.1f} on "
          f"{os.cpu_count()} CPUs (timings are inflated when it exceeds the cores in use)")
    print(f"fixed per-job cost (fresh interpreter, CPU s / wall s): python "
          f"{overhead['python_cpu']:.2f} / {overhead['python']:.2f}, + swarmscale imports "
          f"{overhead['imports_cpu']:.2f} / {overhead['imports']:.2f}, + snakemake "
          f"{overhead['snakemake_cpu']:.2f} / {overhead['snakemake']:.2f}")
    print("projections use CPU seconds (what an unloaded core delivers); the parts are wall")
    print(f"{'task':<20}{'policy':<9}{'N':>4}{'cpu s':>7}{'wall s':>8}{'rollout':>9}"
          f"{'metrics':>9}{'parquet':>9}{'mcap':>8}{'MB':>7}")
    for task, kind, n, p in rows:
        print(f"{task:<20}{kind:<9}{n:>4}{p['cpu']:>7.2f}{p['total']:>8.2f}"
              f"{p.get('rollout_blocks', 0):>9.2f}"
              f"{p.get('episode_metrics', 0):>9.3f}{p.get('write_table', 0):>9.3f}"
              f"{p.get('write_trajectories', 0):>8.2f}{p['mcap_bytes'] / 1e6:>7.2f}")

    print(f"\none VMAS batch of {batch['seeds']} x {ev.episodes} episodes (greedy, "
          f"N={batch['n']}): {batch['big']:.2f} s vs {batch['seeds']} x {batch['small']:.2f} s "
          f"-> {batch['seeds'] * batch['small'] / batch['big']:.1f}x faster rollouts")
    paper = [j for j in study.eval_jobs() if j[1] in study.variants or j[1] in BASELINES]
    for label, jobs in (("paper (main variants + baselines)", paper),
                        ("whole DAG (ablations included)", study.eval_jobs())):
        project(label, jobs, fits, overhead["snakemake_cpu"], ev.episodes, steps,
                args.cores * args.efficiency, args.cores, args.efficiency, len(study.seeds))
    return 0
