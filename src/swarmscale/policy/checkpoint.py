"""Policy checkpoints: ``policy.pt`` written by training, read by evaluation.

A checkpoint is a plain dict that :func:`torch.load` opens with
``weights_only=True`` (only tensors, str, int, float, bool, None, dict, list):

==================  ===========================================================
key                 value
==================  ===========================================================
``format``          ``"swarmscale.policy"``
``format_version``  :data:`FORMAT_VERSION`
``state_dict``      the :class:`~swarmscale.policy.model.GraphQNetwork` parameters
``config``          ``RunConfig.to_dict()`` of the training job (tuples as lists)
``config_hash``     ``RunConfig.hash`` of that config
``task``            task name; ``variant``: variant name; ``seed``: training seed
``best_episode``    the training episode after which these weights were validated
``val_return``      their mean validation return (collective, per episode)
``versions``        package versions (:func:`swarmscale.tables.package_versions`)
``extra``           free-form JSON-like dict (may be empty); ``extra.imported``
                    of an imported policy: its source (format, file, name, sha256)
==================  ===========================================================

An imported policy (:mod:`swarmscale.policy.authors`, ``swarmscale
import-policy``) was not trained or validated here: ``best_episode`` is -1
and ``val_return`` NaN.

The file is written to a temporary sibling and renamed, so a killed job
never leaves a ``policy.pt`` that looks complete.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from swarmscale.config import RunConfig
from swarmscale.policy.model import GraphQNetwork

FORMAT = "swarmscale.policy"
"""Value of the ``format`` key."""
FORMAT_VERSION = 1
"""Version of the checkpoint layout; bumped on incompatible changes."""


class CheckpointError(ValueError):
    """A checkpoint is missing, unreadable, of another format, task or variant."""


def _plain(value: Any) -> Any:
    """Tuples -> lists, recursively (weights_only unpickling has no tuple issue, JSON does)."""
    return json.loads(json.dumps(value, default=list))


def save_policy(
    path: str | Path,
    model: GraphQNetwork,
    run: RunConfig,
    best_episode: int,
    val_return: float,
    extra: dict[str, Any] | None = None,
) -> Path:
    """Write a checkpoint atomically.

    Args:
        path: Destination ``policy.pt``; parent directories are created.
        model: The network whose ``state_dict`` is saved (copied to CPU).
        run: The job's resolved config.
        best_episode: Episode index after which the weights were validated.
        val_return: Their validation return.
        extra: Optional JSON-like dict stored under ``extra``.

    Returns:
        The destination path.

    """
    from swarmscale.tables import atomic_path, package_versions

    path = Path(path)
    payload = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "config": _plain(run.to_dict()),
        "config_hash": run.hash,
        "task": run.task.name,
        "variant": run.variant,
        "seed": int(run.seed),
        "best_episode": int(best_episode),
        "val_return": float(val_return),
        "versions": package_versions(),
        "extra": _plain(extra or {}),
    }
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return path


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read the raw checkpoint dict, validated for format only.

    Raises:
        CheckpointError: naming the file, if it is missing, unreadable or of
            another format.

    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint file not found")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # truncated zip, pickle error, foreign objects
        raise CheckpointError(
            f"{path}: not a readable checkpoint (truncated or corrupt?): "
            f"{type(err).__name__}: {err}"
        ) from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a swarmscale policy checkpoint (format key missing)")
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise CheckpointError(
            f"{path}: checkpoint format_version {version!r}, this code reads {FORMAT_VERSION}"
        )
    for key in ("state_dict", "config", "config_hash", "best_episode", "val_return"):
        if key not in data:
            raise CheckpointError(f"{path}: checkpoint lacks the key {key!r}")
    return data


def load_policy(
    path: str | Path,
    task: str | None = None,
    variant: str | None = None,
    config_hash: str | None = None,
) -> tuple[GraphQNetwork, RunConfig, dict[str, Any]]:
    """Load a trained policy for evaluation.

    Args:
        path: The ``policy.pt`` file.
        task: If given, the task the checkpoint must have been trained on.
        variant: If given, the variant it must belong to.
        config_hash: If given, the exact training config hash it must carry.

    Returns:
        ``(model in eval mode, run config, meta)`` where ``meta`` holds every
        key of the checkpoint except ``state_dict``.

    Raises:
        CheckpointError: naming the file and the mismatch.

    """
    data = read_checkpoint(path)
    try:
        run = RunConfig.from_dict(data["config"])
    except Exception as err:
        raise CheckpointError(f"{path}: stored config is invalid: {err}") from None
    if task is not None and run.task.name != task:
        raise CheckpointError(
            f"{path}: checkpoint is for task {run.task.name!r}, expected {task!r}"
        )
    if variant is not None and run.variant != variant:
        raise CheckpointError(
            f"{path}: checkpoint is of variant {run.variant!r}, expected {variant!r}"
        )
    if config_hash is not None and data["config_hash"] != config_hash:
        raise CheckpointError(
            f"{path}: checkpoint config_hash {data['config_hash']!r}, expected {config_hash!r}"
        )
    model = GraphQNetwork(run.model)
    try:
        model.load_state_dict(data["state_dict"])
    except Exception as err:
        raise CheckpointError(
            f"{path}: weights do not fit the stored model config: {err}"
        ) from None
    model.eval()
    meta = {k: v for k, v in data.items() if k != "state_dict"}
    return model, run, meta
