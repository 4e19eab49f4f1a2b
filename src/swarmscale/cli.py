"""The ``swarmscale`` command line: validate configs, run one job, run benchmarks.

The Snakemake DAG is the normal way to run the study; these commands run one
piece of it by hand (``swarmscale train --task go_to_position --seed 0``) with
the same validation, so a bad value fails here exactly as it fails in the DAG.
``import-policy`` and ``export-policy`` convert between a ``policy.pt`` and the
authors' published state dicts (:mod:`swarmscale.policy.authors`).
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import logging
import sys
from pathlib import Path

from swarmscale.config import ConfigError, load_config, validate_config

DEFAULT_CONFIG = "config/config.yaml"
BENCHES = {
    "train": "swarmscale.bench.train",
    "eval": "swarmscale.bench.eval",
    "cost": "swarmscale.bench.cost",
}
"""``swarmscale bench NAME`` -> module whose ``command(args)`` runs it."""


def _add_config(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--configfile", action="append", default=None, metavar="YAML",
        help=f"config file(s), merged in order on top of {DEFAULT_CONFIG} (like snakemake)",
    )


def _study(args: argparse.Namespace):
    paths = [DEFAULT_CONFIG] + [p for p in (args.configfile or []) if p != DEFAULT_CONFIG]
    return validate_config(load_config(paths))


def _cmd_validate(args: argparse.Namespace) -> int:
    study = _study(args)
    study.check_imports()
    print(
        f"config OK: {len(study.tasks)} tasks, {len(study.train_jobs())} training jobs, "
        f"{len(study.eval_jobs())} evaluation jobs"
    )
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    from swarmscale.learn.train import train

    study = _study(args)
    run = study.run(args.task, args.variant, args.seed)
    out = Path(args.out)
    summary = train(run, out / "policy.pt", out / "curve.parquet", threads=args.threads)
    print(summary)
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from swarmscale.evaluation.evaluate import evaluate_group, job_paths

    study = _study(args)
    evaluate_group(
        study, args.task, args.variant, {(args.seed, args.n): job_paths(args.out)},
        {args.seed: args.policy}, threads=args.threads,
    )
    return 0


def _cmd_import_policy(args: argparse.Namespace) -> int:
    from swarmscale.policy.authors import import_policy

    study = _study(args)
    run = study.run(args.task, args.variant, args.seed)
    out = import_policy(args.file, run, args.out)
    print(f"imported {args.file} -> {out} ({run.task.name}, {run.variant}, seed {run.seed})")
    return 0


def _cmd_export_policy(args: argparse.Namespace) -> int:
    from swarmscale.policy.authors import export_policy

    out = export_policy(args.policy, args.out)
    print(f"exported {args.policy} -> {out} (the authors' layout)")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    import dataclasses

    import torch

    from swarmscale.evaluation.evaluate import episode_starts, resolve_policy, rollout
    from swarmscale.evaluation.trajectories import Scene
    from swarmscale.evaluation.viewer import stream

    study = _study(args)
    if args.n < 2:
        raise ConfigError(f"--n: a swarm needs at least 2 agents, got {args.n}")
    if args.episodes < 1:
        raise ConfigError(f"--episodes: must be >= 1, got {args.episodes}")
    policy, run, _ = resolve_policy(study, args.task, args.variant, args.seed, args.policy)
    task = study.task_config(args.task, args.variant).for_evaluation()
    torch.set_num_threads(1)
    ev = dataclasses.replace(study.evaluate, episodes=args.episodes)  # evaluate.starts applies
    seeds, centres = episode_starts(task, ev)
    positions, _ = rollout(policy, task, args.n, seeds, run.model.k, centres=centres)
    sent = stream(
        positions.numpy(), Scene.of(task, study.evaluate.goal_radius),
        port=args.port, speed=args.speed, loops=args.loops,
        on_start=lambda url: print(f"open {url}", flush=True),
    )
    print(f"streamed {sent} steps")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.name == "train":
        for flag, value in (("--episodes", args.episodes),
                            ("--reference-episodes", args.reference_episodes),
                            ("--seeds", args.seeds)):
            if value is not None and value < 1:
                args.bench_parser.error(f"{flag}: must be >= 1, got {value}")
    module = importlib.import_module(BENCHES[args.name])
    return int(module.command(args) or 0)


def _docstring(module: str) -> str:
    """A module's docstring, read from its source without importing it (torch stays unloaded)."""
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        return ""
    return ast.get_docstring(ast.parse(Path(spec.origin).read_text())) or ""


def _add_bench(sub: argparse._SubParsersAction) -> None:
    """``swarmscale bench train | eval | cost`` and their flags."""
    bench = sub.add_parser("bench", help="benchmarks: train | eval | cost")
    names = bench.add_subparsers(dest="name", required=True, metavar="{cost,eval,train}")

    def add(name: str, help_: str) -> argparse.ArgumentParser:
        p = names.add_parser(name, help=help_, description=_docstring(BENCHES[name]),
                             formatter_class=argparse.RawDescriptionHelpFormatter,
                             prog=f"swarmscale bench {name}")
        p.set_defaults(bench_parser=p)
        return p

    p = add("cost", "Fig. 1 forward cost grid: table, theory fits, per-agent flatness")
    p.add_argument("--configfile", nargs="+", default=[DEFAULT_CONFIG],
                   help=f"config files, merged in order (default: {DEFAULT_CONFIG})")
    p.add_argument("--out", default="results/bench/cost.parquet", help="output Parquet")
    p.add_argument("--quick", action="store_true",
                   help="the tiny grid of config/smoke.yaml's bench section (seconds)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--device", action="append", choices=["cpu", "cuda"],
                   help="override bench.devices (repeatable)")

    p = add("train", "training throughput: DGQL loop vs a reference loop")
    p.add_argument("--episodes", type=int, default=None,
                   help="episodes per seed of the swarmscale runs (default: the config's "
                        "train.episodes, i.e. one full paper run)")
    p.add_argument("--reference-episodes", type=int, default=30,
                   help="episodes of the reference loop (default 30: its cost per "
                        "episode is constant)")
    p.add_argument("--seeds", type=int, default=8,
                   help="seeds of the stacked job (default 8, the paper's)")
    p.add_argument("--task", default="go_to_position")
    p.add_argument("--configfile", dest="config", action="append", default=None,
                   metavar="YAML",
                   help=f"config merged on top of {DEFAULT_CONFIG} (repeatable, as "
                        "snakemake --configfile)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)

    p = add("eval", "evaluation jobs vs the job of 31661be: ratio, MCAP cost, peak RSS")
    p.add_argument("--config", nargs="+", default=[DEFAULT_CONFIG])
    p.add_argument("--sizes", nargs="+", type=int, default=None,
                   help="sample swarm sizes (default: min, middle, max of evaluate.n_agents)")
    p.add_argument("--rounds", type=int, default=2,
                   help="times each side runs each job, alternating which goes first")
    p.add_argument("--policies", default=None, metavar="RESULTS_DIR",
                   help="trained checkpoints from a results tree (default: fresh networks)")
    p.add_argument("--cores", type=int, default=2)
    p.add_argument("--efficiency", type=float, default=0.75,
                   help="parallel efficiency of --cores one-thread jobs (docs/PERFORMANCE.md)")
    p.add_argument("--json", action="store_true", help="also print the summary as JSON")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``swarmscale``."""
    parser = argparse.ArgumentParser(prog="swarmscale", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("validate", help="validate the config (as the DAG does) and count jobs")
    _add_config(p)

    for name, help_ in (("train", "train one (task, variant, seed)"),
                        ("evaluate", "evaluate one (task, variant, seed, N)")):
        p = sub.add_parser(name, help=help_)
        _add_config(p)
        p.add_argument("--task", required=True)
        p.add_argument("--variant", default="dgql")
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("--threads", type=int, default=1)
        p.add_argument("--out", required=True, help="output directory")
        if name == "evaluate":
            p.add_argument("--n", type=int, required=True, help="swarm size N")
            p.add_argument("--policy", default=None, help="policy.pt (not for baselines)")

    p = sub.add_parser(
        "import-policy", help="write a published policy file as a policy.pt of the study",
        description="Map a state dict in the authors' layout (conv1 = GATConv, lin1, lin2) "
                    "onto the study's network and write policy.pt with its provenance. Every "
                    "key, shape and dtype is checked before anything is written.")
    _add_config(p)
    p.add_argument("file", help="the published file, e.g. experiment_GoTo-seed_0.pth")
    p.add_argument("--format", choices=["authors"], required=True, help="layout of FILE")
    p.add_argument("--task", required=True)
    p.add_argument("--variant", default="dgql")
    p.add_argument("--seed", type=int, required=True, help="the training seed of FILE")
    p.add_argument("--out", required=True, help="the policy.pt to write")

    p = sub.add_parser(
        "export-policy", help="write a policy.pt as a state dict in the authors' layout",
        description="The inverse of import-policy: one of our policies of the authors' "
                    "architecture as the state dict their code saves and loads.")
    p.add_argument("policy", help="a policy.pt of the authors' architecture")
    p.add_argument("--format", choices=["authors"], required=True, help="layout to write")
    p.add_argument("--out", required=True, help="the .pth file to write")

    p = sub.add_parser("view", help="stream greedy episodes live to the Foxglove app")
    _add_config(p)
    p.add_argument("--task", required=True)
    p.add_argument("--variant", default="dgql")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n", type=int, default=20, help="swarm size N")
    p.add_argument("--policy", default=None, help="policy.pt (not for baselines)")
    p.add_argument("--episodes", type=int, default=4, help="episodes to play (evaluation seeds)")
    p.add_argument("--port", type=int, default=8765, help="WebSocket port (0: any free port)")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed (inf: no pauses)")
    p.add_argument("--loops", type=int, default=0, help="times to play (0: until Ctrl-C)")

    _add_bench(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``swarmscale`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )
    try:
        return {"validate": _cmd_validate, "train": _cmd_train, "evaluate": _cmd_evaluate,
                "import-policy": _cmd_import_policy, "export-policy": _cmd_export_policy,
                "view": _cmd_view, "bench": _cmd_bench}[args.command](args)
    except ConfigError as err:
        print(f"swarmscale: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as err:  # a bad checkpoint is an input error too; import torch only then
        from swarmscale.policy.checkpoint import CheckpointError

        if isinstance(err, CheckpointError):
            print(f"swarmscale: error: {err}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    sys.exit(main())
