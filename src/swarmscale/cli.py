"""The ``swarmscale`` command line: validate configs, run one job, run benchmarks.

The Snakemake DAG is the normal way to run the study; these commands run one
piece of it by hand (``swarmscale train --task go_to_position --seed 0``) with
the same validation, so a bad value fails here exactly as it fails in the DAG.
"""

from __future__ import annotations

import argparse
import importlib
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
"""``swarmscale bench NAME`` -> module whose ``main(argv)`` runs it."""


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
    from swarmscale.evaluation.evaluate import evaluate_job

    study = _study(args)
    evaluate_job(
        study, args.task, args.variant, args.seed, args.n,
        policy_path=args.policy, out_dir=Path(args.out), threads=args.threads,
    )
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    import torch

    from swarmscale.evaluation.evaluate import episode_seeds, resolve_policy, rollout
    from swarmscale.evaluation.viewer import stream

    study = _study(args)
    if args.n < 2:
        raise ConfigError(f"--n: a swarm needs at least 2 agents, got {args.n}")
    if args.episodes < 1:
        raise ConfigError(f"--episodes: must be >= 1, got {args.episodes}")
    policy, run, _ = resolve_policy(study, args.task, args.variant, args.seed, args.policy)
    task = study.task_config(args.task, args.variant).for_evaluation()
    torch.set_num_threads(1)
    positions, _ = rollout(policy, task, args.n, episode_seeds(study.evaluate.seed, args.episodes),
                           run.model.k)
    sent = stream(
        positions.numpy(), dt=task.dt, agent_radius=task.agent_radius, goal=task.goal,
        goal_radius=study.evaluate.goal_radius, obstacle_center=task.obstacle_center,
        obstacle_radius=task.obstacle_radius, port=args.port, speed=args.speed,
        loops=args.loops, on_start=lambda url: print(f"open {url}", flush=True),
    )
    print(f"streamed {sent} steps")
    return 0


def _cmd_bench(args: argparse.Namespace, rest: list[str]) -> int:
    module = importlib.import_module(BENCHES[args.name])
    return int(module.main(rest) or 0)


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

    p = sub.add_parser("bench", help="benchmarks: train | eval | cost (extra args pass through)")
    p.add_argument("name", choices=sorted(BENCHES))
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``swarmscale`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if rest and args.command != "bench":
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
    )
    try:
        if args.command == "bench":
            return _cmd_bench(args, rest)
        return {"validate": _cmd_validate, "train": _cmd_train, "evaluate": _cmd_evaluate,
                "view": _cmd_view}[args.command](args)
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
