"""Evaluation throughput: today's evaluation jobs against the jobs of 31661be, in one run.

``swarmscale bench eval [--config config/config.yaml ...] [--sizes 10 20 30]
[--rounds 2] [--policies RESULTS_DIR]``

For every task of the config, the evaluation the paper runs (its main
variants with all ``study.seeds``, and each baseline) is run at a sample of
swarm sizes twice over, in one process with one torch thread, alternating
which side goes first:

* **new**: :func:`swarmscale.evaluation.evaluate.evaluate_task`, the DAG's
  ``evaluate_main`` job of the task (every policy of a size in one VMAS batch,
  the seeds' networks in one stacked forward, greedy played once, MCAP
  messages encoded once and logged as bytes);
* **reference**: :func:`swarmscale.bench.eval_reference.reference_evaluate_group`
  once per (task, variant), the jobs as they were at commit 31661be (one VMAS
  batch per variant, one decentralised forward per seed, greedy played per
  seed, MCAP objects logged on typed channels).

Both write the per-(variant, seed, N) files of real jobs into a temporary
directory; the files of the two sides are then compared value by value
(Parquet) and byte by byte (MCAP), and the count of identical files (and of
differing episode rows) is printed: a ratio means something only next to
what the two sides computed. Each side's CPU time is split into its parts
(:data:`PARTS`: the rollout, of which the policies' ``act`` and the VMAS
steps, the metrics, Parquet, MCAP), and the MCAP writer's cost is printed per
env step (one step of one episode) and per agent-step.

Printed: per (task, N) the process CPU seconds of both sides and their ratio;
the ratio over everything measured, per CPU second (and per wall second: on a
shared machine CPU time is what compares); a projection of the paper's whole
evaluation (every size of ``evaluate.n_agents``, fitted as ``a + b N + c N^2``
per side and task from the sampled sizes, plus the fixed cost of a job's
interpreter and imports, measured in fresh interpreters: once per task for
the new jobs, once per (task, variant) for the reference) on ``--cores``
cores; the load average before and after; and the peak RSS of the largest
new job (the task's main evaluation at the largest size), run alone in a
child process, next to this process's own (an upper bound).

Checkpoints: ``--policies RESULTS_DIR`` reads the trained ``policy.pt`` of every
seed from a results tree (``RESULTS_DIR/train/task=.../variant=.../seed=.../``);
without it each seed gets a randomly initialised network of its own seed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from swarmscale.config import BASELINES, StudyConfig, load_config, validate_config

log = logging.getLogger(__name__)

__all__ = ["checkpoints", "command", "compare_outputs", "fixed_overhead", "time_job"]

SIDES = ("reference", "new")


def fixed_overhead(repeats: int = 2) -> dict[str, float]:
    """CPU and wall seconds of a fresh interpreter importing what a job's script imports.

    Returns:
        ``cpu`` and ``wall``: minima over ``repeats`` of starting Python and
        importing snakemake's script module, the evaluation, checkpoint and
        execution modules.
    """
    code = ("import snakemake.script, snakemake.io; import swarmscale.evaluation.evaluate, "
            "swarmscale.evaluation.stacked, swarmscale.policy.checkpoint")
    walls, cpus = [], []
    for _ in range(repeats):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
        walls.append(time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
    return {"cpu": min(cpus), "wall": min(walls)}


def checkpoints(study: StudyConfig, task: str, variant: str, root: Path,
                policies: Path | None) -> dict[int, Path | None]:
    """The checkpoint of every main seed of a (task, variant); None for baselines.

    From a results tree when ``policies`` is given, else a fresh network per seed
    (initialised from the seed, so the seeds' networks differ) saved under ``root``.

    Raises:
        FileNotFoundError: A checkpoint the results tree lacks (named).
    """
    if variant in BASELINES:
        return dict.fromkeys(study.seeds)
    out: dict[int, Path | None] = {}
    for s in study.seeds:
        if policies is not None:
            path = policies / f"train/task={task}/variant={variant}/seed={s}/policy.pt"
            if not path.is_file():
                raise FileNotFoundError(f"--policies: no checkpoint {path}")
            out[s] = path
            continue
        from swarmscale.policy.checkpoint import save_policy
        from swarmscale.policy.model import GraphQNetwork

        run = study.run(task, variant, s)
        torch.manual_seed(s)
        out[s] = save_policy(root / f"ckpt/{task}/{variant}/seed={s}/policy.pt",
                             GraphQNetwork(run.model), run, 0, 0.0)
    return out


@contextlib.contextmanager
def _timed(parts: dict[str, float], targets: Sequence[tuple[Any, str, str]]) -> Iterator[None]:
    """Wrap ``getattr(obj, attr)`` for each ``(obj, attr, part)`` to add its CPU time to a part.

    Process CPU time: a job runs on one thread, so a part's CPU time is what it
    costs, whatever else shares the machine (its wall time is not).
    """
    saved = []
    for obj, attr, part in targets:
        fn = getattr(obj, attr)
        saved.append((obj, attr, obj.__dict__[attr]))

        def wrapper(*a, _fn=fn, _part=part, **kw):
            t0 = time.process_time()
            try:
                return _fn(*a, **kw)
            finally:
                parts[_part] = parts.get(_part, 0.0) + time.process_time() - t0

        setattr(obj, attr, classmethod(lambda cls, *a, _w=wrapper, **kw: _w(*a, **kw))
                if isinstance(obj.__dict__[attr], classmethod) else wrapper)
    try:
        yield
    finally:
        for obj, attr, original in reversed(saved):
            setattr(obj, attr, original)


PARTS = ("rollout", "act", "vmas", "metrics", "parquet", "mcap")
"""The parts of a job's CPU time: the rollout (of which the policies' ``act`` and the
VMAS steps), the metrics, the Parquet files and the MCAP files (messages built and
written)."""


def _parts(side: str) -> list[tuple[Any, str, str]]:
    """What to time of each side (:data:`PARTS`)."""
    from swarmscale.bench import eval_reference as ref
    from swarmscale.evaluation import evaluate as ev
    from swarmscale.evaluation import stacked
    from swarmscale.evaluation import trajectories as tr
    from swarmscale.policy import baselines, execute
    from swarmscale.sim.env import ForceSwarmEnv

    common = [(baselines.RandomPolicy, "act", "act"), (baselines.GreedyPolicy, "act", "act"),
              (ForceSwarmEnv, "step", "vmas")]
    if side == "new":
        return [(ev, "rollout_players", "rollout"), (stacked.StackedPolicy, "act", "act"),
                (execute.DecentralisedPolicy, "act", "act"), *common,
                (ev, "episode_metrics", "metrics"), (ev, "write_table", "parquet"),
                (tr.Recording, "of", "mcap"), (ev, "write_recording", "mcap")]
    return [(ref, "rollout_blocks", "rollout"), (execute.DecentralisedPolicy, "act", "act"),
            *common, (ref, "episode_metrics", "metrics"), (ref, "write_table", "parquet"),
            (ref, "reference_write_trajectories", "mcap")]


def job_outputs(root: Path, ckpts: dict[str, dict[int, Path | None]], n: int
                ) -> dict[tuple[str, int, int], tuple]:
    """The DAG's three file names of every (variant, seed, N), under ``root``."""
    from swarmscale.evaluation.evaluate import job_paths

    return {(v, s, n): job_paths(root / f"variant={v}/seed={s}/n={n}")
            for v, seeds in ckpts.items() for s in seeds}


def time_job(side: str, study: StudyConfig, task: str, n: int,
             ckpts: dict[str, dict[int, Path | None]], root: Path) -> dict[str, float]:
    """Run one side's evaluation of every (variant, seed) of ``ckpts`` at size ``n`` into ``root``.

    ``new`` is one :func:`~swarmscale.evaluation.evaluate.evaluate_task` job; the
    reference one job per variant, as at 31661be.

    Returns:
        ``cpu`` (process CPU s), ``wall`` and the CPU seconds of each of :data:`PARTS`.
    """
    from swarmscale.bench.eval_reference import reference_evaluate_group
    from swarmscale.evaluation.evaluate import evaluate_task

    outs = job_outputs(root, ckpts, n)
    parts: dict[str, float] = {}
    with _timed(parts, _parts(side)):
        t0, c0 = time.perf_counter(), time.process_time()
        if side == "new":
            evaluate_task(study, task, outs, {(v, s): p for v, seeds in ckpts.items()
                                              for s, p in seeds.items()}, threads=1)
        else:
            for v, seeds in ckpts.items():
                reference_evaluate_group(
                    study, task, v, {(s, n): outs[(v, s, n)] for s in seeds}, seeds, threads=1)
        parts["cpu"] = time.process_time() - c0
        parts["wall"] = time.perf_counter() - t0
    return parts


def compare_outputs(a: Path, b: Path, ckpts: dict[str, dict[int, Path | None]], n: int
                    ) -> dict[str, int]:
    """How many of the two sides' files hold the same values (Parquet) and bytes (MCAP).

    Returns:
        ``files`` compared, ``identical`` files, ``episode_rows`` and
        ``different_rows`` (episodes whose metric row differs).
    """
    out = {"files": 0, "identical": 0, "episode_rows": 0, "different_rows": 0}
    for pa, pb in zip(job_outputs(a, ckpts, n).values(), job_outputs(b, ckpts, n).values(),
                      strict=True):
        for fa, fb in zip(pa, pb, strict=True):
            out["files"] += 1
            if fa.suffix == ".mcap":
                same = fa.read_bytes() == fb.read_bytes()
            else:
                da, db = pd.read_parquet(fa), pd.read_parquet(fb)
                same = da.equals(db)
                if fa.name == "episodes.parquet":
                    out["episode_rows"] += len(da)
                    rows = (da.fillna(-1.0) != db.fillna(-1.0)).any(axis=1) if da.shape == \
                        db.shape else pd.Series(True, index=da.index)
                    out["different_rows"] += int(rows.sum())
            out["identical"] += int(same)
    return out


def _fit(ns: Sequence[int], ts: Sequence[float]) -> Callable[[int], float]:
    deg = min(2, len(ns) - 1)
    coef = np.polyfit(np.asarray(ns, float), np.asarray(ts, float), deg)
    return lambda n: float(np.polyval(coef, n))


def peak_rss_of_job(config_paths: Sequence[str], task: str, n: int,
                    ckpts: dict[str, dict[int, Path | None]], root: Path) -> float:
    """Peak RSS in MB of a fresh interpreter running one new job (every policy of ``ckpts``)."""
    spec = json.dumps({"config": list(config_paths), "task": task, "n": n, "root": str(root),
                       "ckpts": {v: {str(s): (None if p is None else str(p))
                                     for s, p in seeds.items()} for v, seeds in ckpts.items()}})
    code = ("import json, resource, sys; from swarmscale.bench.eval import _child_job; "
            "_child_job(json.loads(sys.argv[1])); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)")
    proc = subprocess.run([sys.executable, "-c", code, spec], check=True, capture_output=True,
                          text=True)
    return float(proc.stdout.strip().splitlines()[-1]) / 1024


def _child_job(spec: dict[str, Any]) -> None:
    """Body of :func:`peak_rss_of_job`'s child: one new job, as the DAG's script runs it."""
    from swarmscale.evaluation.evaluate import evaluate_task

    study = validate_config(load_config(spec["config"]))
    ckpts = {v: {int(s): p for s, p in seeds.items()} for v, seeds in spec["ckpts"].items()}
    outs = job_outputs(Path(spec["root"]), ckpts, int(spec["n"]))
    evaluate_task(study, spec["task"], outs,
                  {(v, s): p for v, seeds in ckpts.items() for s, p in seeds.items()}, threads=1)


def run(study: StudyConfig, config_paths: Sequence[str], sizes: Sequence[int], rounds: int,
        policies: Path | None, rss: Callable[..., float] | None = None) -> dict[str, Any]:
    """Measure both sides on every (task, size); see the module docstring.

    ``rss`` measures the peak RSS of one job (default :func:`peak_rss_of_job`, which
    needs ``config_paths``, the files ``study`` was validated from).

    Returns:
        ``rows``: one dict per (task, N, side, round) with the :func:`time_job`
        parts; ``compare``: per (task, N) the :func:`compare_outputs` counts of
        the first round; ``rss_mb``, ``rss_self_mb``; ``load`` (before, after).
    """
    torch.set_num_threads(1)
    variants = [*study.variants, *study.baselines]
    rows: list[dict[str, Any]] = []
    compare: dict[tuple[str, int], dict[str, int]] = {}
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        ckpts = {t: {v: checkpoints(study, t, v, root, policies) for v in variants}
                 for t in study.tasks}
        for r in range(rounds):
            for t in study.tasks:
                for i, n in enumerate(sizes):
                    order = SIDES if (r + i) % 2 == 0 else SIDES[::-1]
                    for side in order:
                        parts = time_job(side, study, t, n, ckpts[t], root / f"r{r}/{side}/{t}")
                        rows.append({"task": t, "n": n, "side": side, "round": r, **parts})
                    if r == 0:
                        compare[(t, n)] = compare_outputs(
                            root / f"r0/reference/{t}", root / f"r0/new/{t}", ckpts[t], n)
                    for side in SIDES:  # keep the disk small: each size's files go
                        _remove(root / f"r{r}/{side}/{t}")
        rss = rss or peak_rss_of_job
        rss_job = max(rss(config_paths, t, max(sizes), ckpts[t], root / f"rss/{t}")
                      for t in study.tasks)
    return {"rows": rows, "compare": compare, "rss_mb": rss_job,
            "rss_self_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "load": (load_before, os.getloadavg()[0])}


def _remove(path: Path) -> None:
    import shutil

    shutil.rmtree(path, ignore_errors=True)


def report(study: StudyConfig, res: dict[str, Any], sizes: Sequence[int], cores: int,
           efficiency: float, fixed: dict[str, float]) -> dict[str, Any]:
    """Print the tables and ratios of :func:`run`; return the summary numbers."""
    df = pd.DataFrame(res["rows"])
    ev = study.evaluate
    variants = [*study.variants, *study.baselines]
    mean = df.reindex(columns=[*df.columns, *[c for c in PARTS if c not in df]]).groupby(
        ["task", "n", "side"])[["cpu", "wall", *PARTS]].mean().fillna(0.0)
    print(f"load average before/after: {res['load'][0]:.1f} / {res['load'][1]:.1f} on "
          f"{os.cpu_count()} CPUs; one torch thread; CPU s of the process, means over "
          f"{df['round'].nunique()} rounds, sides alternated; policies {variants} x "
          f"{len(study.seeds)} seeds x {ev.episodes} episodes per N")
    print(f"{'task':<20}{'N':>4}{'ref cpu':>9}{'new cpu':>9}{'ratio':>7}   CPU s by part, "
          f"ref / new:" + "".join(f"{k:>16}" for k in PARTS) + "   identical files")
    for (t, n), cmp in res["compare"].items():
        a, b = mean.loc[(t, n, "reference")], mean.loc[(t, n, "new")]
        parts = "".join(f"{f'{a[k]:.2f} / {b[k]:.2f}':>16}" for k in PARTS)
        print(f"{t:<20}{n:>4}{a.cpu:>9.2f}{b.cpu:>9.2f}{a.cpu / b.cpu:>6.2f}x   "
              f"{'':>19}{parts}   {cmp['identical']} of {cmp['files']}"
              + (f" ({cmp['different_rows']} of {cmp['episode_rows']} episode rows differ)"
                 if cmp["different_rows"] else ""))
    by_side = mean.groupby(level="side")[["cpu", "wall"]].sum()
    ratio_cpu = by_side.loc["reference", "cpu"] / by_side.loc["new", "cpu"]
    ratio_wall = by_side.loc["reference", "wall"] / by_side.loc["new", "wall"]
    print(f"everything measured: new is {ratio_cpu:.2f}x faster per CPU second "
          f"({ratio_wall:.2f}x per wall second) than the jobs of 31661be")

    steps = {t: study.task_config(t, None).for_evaluation().max_steps for t in study.tasks}
    per_n = len(study.seeds) * len(variants) * ev.episodes  # episodes written per (task, N)
    mcap = mean.groupby(level="side")["mcap"].sum()
    env_steps = sum(per_n * (steps[t] + 1) for t, _n, _ in mean.index) / len(SIDES)
    agent_steps = sum(per_n * (steps[t] + 1) * n for t, n, _ in mean.index) / len(SIDES)
    us = {s_: 1e6 * mcap[s_] / env_steps for s_ in SIDES}
    us_agent = {s_: 1e6 * mcap[s_] / agent_steps for s_ in SIDES}
    print(f"MCAP writer (messages built, encoded, logged, compressed), per env step written "
          f"(one step of one episode of one file): reference {us['reference']:.0f} us, new "
          f"{us['new']:.0f} us ({us['reference'] / us['new']:.2f}x); per agent-step "
          f"{us_agent['reference']:.2f} / {us_agent['new']:.2f} us (CPU time; the greedy "
          f"files of all seeds come from one recording)")

    all_sizes = sorted(set(ev.n_agents))
    projected = {side: 0.0 for side in SIDES}
    for t in study.tasks:
        for side in SIDES:
            f = _fit(sizes, [mean.loc[(t, n, side)].cpu for n in sizes])
            jobs = 1 if side == "new" else len(variants)
            projected[side] += sum(f(n) for n in all_sizes) + jobs * fixed["cpu"]
    rate = cores * efficiency
    print(f"projected, the paper's evaluation at every N of evaluate.n_agents "
          f"({len(all_sizes)} sizes; fitted a + b N + c N^2 from N = {list(sizes)}, plus "
          f"{fixed['cpu']:.1f} CPU s of interpreter and imports per job: "
          f"{len(study.tasks)} new jobs, {len(study.tasks) * len(variants)} reference jobs): "
          f"reference {projected['reference']:.0f} CPU s, new {projected['new']:.0f} CPU s "
          f"({projected['reference'] / projected['new']:.2f}x); on {cores} cores at "
          f"efficiency {efficiency:.2f}: {projected['reference'] / rate / 60:.1f} -> "
          f"{projected['new'] / rate / 60:.1f} min")
    print(f"peak RSS: the largest new job (a task's main evaluation, N = {max(sizes)}) alone "
          f"in a fresh interpreter {res['rss_mb']:.0f} MB; this process (both sides, every "
          f"job) {res['rss_self_mb']:.0f} MB")
    return {"ratio_cpu": ratio_cpu, "ratio_wall": ratio_wall, "projected_cpu": projected,
            "mcap_us_per_env_step": us, "rss_mb": res["rss_mb"],
            "identical_files": sum(c["identical"] for c in res["compare"].values()),
            "files": sum(c["files"] for c in res["compare"].values()),
            "different_rows": sum(c["different_rows"] for c in res["compare"].values())}


def command(args: argparse.Namespace) -> int:
    """``swarmscale bench eval``: time both sides, compare their files, print the ratios.

    Args:
        args: The parsed flags of :func:`swarmscale.cli.build_parser`'s ``bench eval``
            (``config``, ``sizes``, ``rounds``, ``policies``, ``cores``,
            ``efficiency``, ``json``).
    """
    study = validate_config(load_config(args.config))
    all_sizes = sorted(set(study.evaluate.n_agents))
    sizes = sorted(set(args.sizes or [all_sizes[0], all_sizes[len(all_sizes) // 2],
                                      all_sizes[-1]]))
    bad = [n for n in sizes if n < 2]
    if bad:
        args.bench_parser.error(f"--sizes: a swarm needs at least 2 agents, got {bad}")
    if args.rounds < 1:
        args.bench_parser.error(f"--rounds: must be >= 1, got {args.rounds}")
    policies = Path(args.policies) if args.policies else None
    if policies is not None and not policies.is_dir():
        args.bench_parser.error(f"--policies: {policies} is not a directory")
    fixed = fixed_overhead()
    res = run(study, args.config, sizes, args.rounds, policies)
    summary = report(study, res, sizes, args.cores, args.efficiency, fixed)
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
    return 0
