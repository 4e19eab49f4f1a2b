"""The authors' published policies: their state-dict layout on the suite's network.

The authors' public code for the conference version of this study saves one
PyTorch state dict per task and seed (``experiment_GoTo-seed_{s}.pth``,
``experiment_ObstacleAvoidance-seed_{s}.pth``) of a module with
``conv1 = GATConv(7, 32, add_self_loops=False, bias=True)``, then ``tanh``,
``lin1 = Linear(32, 32)``, ReLU, ``lin2 = Linear(32, 9)``: the same function as
:class:`~swarmscale.policy.model.GraphQNetwork` under the authors' model
config (:data:`swarmscale.config.AUTHORS_MODEL`; ``config/published_policies.yaml``).
Only the parameter names differ:

=====================  =======================  ====================
the authors' key       ours                     shape (hidden = 32)
=====================  =======================  ====================
``conv1.att_src``      ``convs.0.att_src``      (1, 1, hidden)
``conv1.att_dst``      ``convs.0.att_dst``      (1, 1, hidden)
``conv1.bias``         ``convs.0.bias``         (hidden,)
``conv1.lin.weight``   ``convs.0.lin.weight``   (hidden, 7)
``lin1.weight``        ``head.0.weight``        (hidden, hidden)
``lin1.bias``          ``head.0.bias``          (hidden,)
``lin2.weight``        ``head.2.weight``        (9, hidden)
``lin2.bias``          ``head.2.bias``          (9,)
=====================  =======================  ====================

(``GATConv``'s own names are PyTorch Geometric's, ``lin.weight`` since 2.5;
the authors ran 2.5.3.) :func:`import_policy` reads such a file, checks every
key, shape, dtype and value before anything is written, and writes a normal
``policy.pt`` (:mod:`swarmscale.policy.checkpoint`) whose ``extra.imported``
records the source (format, file, name, sha256); an imported policy was not
validated here, so its ``best_episode`` is -1 and its ``val_return`` NaN.
:func:`export_policy` is the inverse: one of our policies of that architecture
as a state dict in the authors' layout (for their code, or a round trip).
"""

from __future__ import annotations

import logging
import math
from collections import OrderedDict
from collections.abc import Sequence
from pathlib import Path

import torch
from torch import Tensor

from swarmscale.config import ModelConfig, RunConfig, authors_model_mismatches
from swarmscale.policy.checkpoint import CheckpointError, load_policy, save_policy
from swarmscale.policy.model import GraphQNetwork

__all__ = ["AUTHORS_KEYS", "FORMAT", "PolicyImportError", "export_policy", "from_authors",
           "import_policies", "import_policy", "load_authors_policy", "read_authors_state_dict",
           "to_authors"]

log = logging.getLogger(__name__)

FORMAT = "authors"
"""Name of this layout (``imports.format``, ``--format``)."""

AUTHORS_KEYS: tuple[tuple[str, str], ...] = (
    ("conv1.att_src", "convs.0.att_src"),
    ("conv1.att_dst", "convs.0.att_dst"),
    ("conv1.bias", "convs.0.bias"),
    ("conv1.lin.weight", "convs.0.lin.weight"),
    ("lin1.weight", "head.0.weight"),
    ("lin1.bias", "head.0.bias"),
    ("lin2.weight", "head.2.weight"),
    ("lin2.bias", "head.2.bias"),
)
"""``(the authors' key, our key)`` of every parameter, in the order of their state dict."""


class PolicyImportError(CheckpointError):
    """A file is not a policy in the authors' layout, or does not fit the study's model."""



def _check_model(cfg: ModelConfig, where: str) -> None:
    bad = authors_model_mismatches(cfg)
    if bad:
        raise PolicyImportError(f"{where}: the authors' layout needs their network, but\n  "
                                + "\n  ".join(bad)
                                + "\n(use --configfile config/published_policies.yaml)")


def _our_shapes(cfg: ModelConfig) -> dict[str, tuple[int, ...]]:
    """Our parameter names and shapes for ``cfg``; each must have an authors' counterpart."""
    shapes = {k: tuple(v.shape) for k, v in GraphQNetwork(cfg).state_dict().items()}
    ours = {o for _, o in AUTHORS_KEYS}
    if set(shapes) != ours:  # a PyG that renames GATConv's parameters again lands here
        raise PolicyImportError(f"this PyTorch Geometric names the network's parameters "
                                f"{sorted(shapes)}; the authors' layout maps {sorted(ours)}")
    return shapes


def read_authors_state_dict(path: str | Path) -> dict[str, Tensor]:
    """Read a ``.pth`` file saved with ``torch.save(model.state_dict())``, tensors only.

    Raises:
        PolicyImportError: Naming the file if it is missing, unreadable or truncated, a
            swarmscale ``policy.pt``, or not a mapping of names to tensors.
    """
    path = Path(path)
    if not path.is_file():
        raise PolicyImportError(f"{path}: file not found")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # truncated zip, foreign bytes, a pickled module
        raise PolicyImportError(
            f"{path}: not a readable PyTorch state dict (truncated, corrupt or not saved with "
            f"torch.save(model.state_dict())?): {type(err).__name__}: {err}") from None
    if isinstance(data, dict) and data.get("format") == "swarmscale.policy":
        raise PolicyImportError(f"{path}: a swarmscale policy.pt, not a state dict in the "
                                "authors' layout (it needs no import)")
    if not isinstance(data, dict) or not all(
            isinstance(k, str) and isinstance(v, Tensor) for k, v in data.items()):
        raise PolicyImportError(f"{path}: not a state dict (a mapping of parameter names to "
                                f"tensors), got {type(data).__name__}")
    return dict(data)


def from_authors(state: dict[str, Tensor], cfg: ModelConfig,
                 where: str = "state dict") -> dict[str, Tensor]:
    """Map a state dict in the authors' layout onto :class:`GraphQNetwork` names.

    Args:
        state: The authors' state dict.
        cfg: The study's model config (the authors' architecture).
        where: How error messages name the source (a file name).

    Returns:
        Our state dict (the same tensors, cloned).

    Raises:
        PolicyImportError: Naming every missing or unexpected key, the first wrong shape,
            a dtype other than float32 or non-finite values.
    """
    _check_model(cfg, where)
    shapes = _our_shapes(cfg)
    theirs = {t for t, _ in AUTHORS_KEYS}
    missing, extra = sorted(theirs - set(state)), sorted(set(state) - theirs)
    if missing or extra:
        raise PolicyImportError(
            f"{where}: not the authors' layout (conv1 = GATConv, lin1, lin2): "
            + "; ".join(x for x in (f"missing keys {missing}" if missing else "",
                                    f"unexpected keys {extra}" if extra else "") if x))
    out = {}
    for t, o in AUTHORS_KEYS:
        value = state[t]
        if tuple(value.shape) != shapes[o]:
            raise PolicyImportError(f"{where}: {t} has shape {tuple(value.shape)}, the study's "
                                    f"model needs {shapes[o]} (model.hidden {cfg.hidden}, "
                                    f"n_obs {cfg.n_obs}, n_actions {cfg.n_actions})")
        if value.dtype != torch.float32:
            raise PolicyImportError(f"{where}: {t} is {value.dtype}, expected torch.float32")
        if not torch.isfinite(value).all():
            raise PolicyImportError(f"{where}: {t} holds non-finite values")
        out[o] = value.detach().clone()
    return out


def to_authors(state: dict[str, Tensor], cfg: ModelConfig) -> OrderedDict[str, Tensor]:
    """Our state dict of the authors' architecture in their layout (their key order).

    Raises:
        PolicyImportError: If ``cfg`` is not their architecture or keys do not fit.
    """
    _check_model(cfg, "policy")
    shapes = _our_shapes(cfg)
    if set(state) != set(shapes):
        raise PolicyImportError(f"policy: parameters {sorted(state)}, expected {sorted(shapes)}")
    return OrderedDict((t, state[o].detach().clone()) for t, o in AUTHORS_KEYS)


def load_authors_policy(path: str | Path, run: RunConfig) -> GraphQNetwork:
    """The network of ``run.model`` with the weights of the authors' file ``path`` (eval mode).

    Raises:
        PolicyImportError: On any problem with the file or the config (nothing is written).
    """
    path = Path(path)
    _check_model(run.model, str(path))  # a config problem: named before the file is read
    ours = from_authors(read_authors_state_dict(path), run.model, where=str(path))
    model = GraphQNetwork(run.model)
    model.load_state_dict(ours, strict=True)
    return model.eval()


def import_policies(jobs: Sequence[tuple[str | Path, RunConfig, str | Path]]) -> list[Path]:
    """Write each authors' file as a ``policy.pt``: ``(file, run config, out)`` per policy.

    Every file is read and checked against its run's model before any output is
    written, so one bad file leaves every output as it was; each output is
    written atomically (an existing one is replaced only by a complete file).

    Returns:
        The outputs, in order.

    Raises:
        PolicyImportError: On any problem with a file or the config, naming the file.
    """
    from swarmscale.tables import sha256_file

    models = [load_authors_policy(path, run) for path, run, _ in jobs]
    written = []
    for (path, run, out), model in zip(jobs, models, strict=True):
        path = Path(path)
        source = {"format": FORMAT, "file": str(path), "name": path.name,
                  "sha256": sha256_file(path)}
        written.append(save_policy(out, model, run, best_episode=-1, val_return=math.nan,
                                   extra={"imported": source}))
        log.info("imported %s -> %s (sha256 %s)", path, out, source["sha256"])
    return written


def import_policy(path: str | Path, run: RunConfig, out: str | Path) -> Path:
    """Write the authors' policy ``path`` as the ``policy.pt`` of ``run`` (:func:`import_policies`).

    Returns:
        ``out``.
    """
    return import_policies([(path, run, out)])[0]


def export_policy(policy: str | Path, out: str | Path) -> Path:
    """Write one of our ``policy.pt`` files as a state dict in the authors' layout.

    The file is what the authors' code saves (``torch.save(model.state_dict())``)
    and loads into its module; written atomically.

    Returns:
        ``out``.

    Raises:
        CheckpointError: For an unreadable policy; PolicyImportError if it is not
            of the authors' architecture.
    """
    from swarmscale.tables import atomic_path

    model, run, _ = load_policy(policy)
    state = to_authors(model.state_dict(), run.model)
    with atomic_path(Path(out)) as tmp:
        torch.save(state, tmp)
    return Path(out)

