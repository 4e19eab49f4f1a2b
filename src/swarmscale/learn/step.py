"""DGQL's learner for S seeds at once: one generic fused gradient step, vmap over seeds.

:class:`SeedLearner` holds, for every seed ``s`` of a job, the online, target
and frozen (validated) parameters and Adam's moments as rows of ``(S, P)``
tensors (the flat layout of :mod:`swarmscale.learn.optim`). One gradient step of
all seeds is one tensor function:

1. turn each seed's dropout uniforms into masks (the random numbers are
   drawn outside, from each seed's own generator);
2. ``torch.func.grad_and_value`` of the TD loss of
   ``torch.func.functional_call(Q, views of the flat vector, ...)`` with
   respect to the flat vector, so the gradient comes back flat;
3. clipping as ``clip_grad_norm_`` (optional) and Adam
   (:func:`swarmscale.learn.optim.adam_update`);

all of it ``torch.func.vmap``-ed over the seed axis and written back in
place. ``Q`` is the dense k-NN form (:func:`swarmscale.policy.dense.dense_q`) of
*any* :class:`~swarmscale.policy.model.GraphQNetwork`: nothing here knows the
aggregator, K, the activation or the self-loop setting, so every model
change that has a dense form gets the same step. The target, acting and
validation forwards are the same ``functional_call`` without gradients.

With ``compile=True`` both functions are traced once per input shape and
compiled by inductor (:class:`swarmscale.learn.inductor.ShapeCompiled`); eager, the
very same Python function runs, a debugging twin for every model. A model
without a dense form is an error naming its aggregator when compiling; eager
(``train.compile: false``) it runs through the PyG layers instead, seed by
seed (PyG's layers have data-dependent shapes, so they are not ``vmap``-ed),
as does ``train.backend: pyg``.

Seeds do not interact: every operation is per seed (vmap), so a seed's
numbers do not depend on which other seeds share the job
(``tests/learn/test_train.py`` checks a seed alone against the same seed inside 8).
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Callable, Sequence

import torch
from torch import Tensor, nn
from torch.func import functional_call, grad_and_value, vmap

from swarmscale.learn.inductor import ShapeCompiled
from swarmscale.learn.optim import (
    adam_update,
    clip_coefficient,
    flatten_parameters,
    parameter_layout,
)
from swarmscale.policy.dense import NoDenseFormError, dense_form_error, dense_q
from swarmscale.policy.graph import padded_to_edge_index
from swarmscale.policy.model import GraphQNetwork

log = logging.getLogger(__name__)

__all__ = ["DenseQ", "PygQ", "SeedLearner", "init_parameters", "seeded_init", "td_loss"]


def td_loss(q: Tensor, actions: Tensor, target: Tensor) -> Tensor:
    """Mean over batch and agents of ``(Q_i[a_i] - y_i)^2``.

    Shapes:
        q: (batch, N, n_actions); actions: (batch, N) int64; target: (batch, N) -> ()
    """
    q_a = q.gather(-1, actions.unsqueeze(-1)).squeeze(-1)
    return torch.nn.functional.mse_loss(q_a, target)


class _QView(nn.Module):
    """A Q-network seen as ``(obs, nbr, masks, train) -> Q``, its parameters prefixed ``net.``.

    The learner calls its views through ``torch.func.functional_call`` with
    flat parameters, so a view holds the network only as a template.

    Shapes:
        obs: (B, N, n_obs); nbr: (B, N, kk); masks: K x (B, N, hidden) -> (B, N, n_actions)
    """

    def __init__(self, net: GraphQNetwork):
        super().__init__()
        self.net = net


class DenseQ(_QView):
    """The dense k-NN view of a graph Q-network (the fast path)."""

    def forward(self, obs: Tensor, nbr: Tensor, masks: Sequence[Tensor] | None = None,
                train: bool = False) -> Tensor:
        """Q-values through :func:`swarmscale.policy.dense.dense_q`.

        ``train`` changes nothing: the dense forms draw no random numbers (a
        layer with its own dropout has no dense form).
        """
        return dense_q(self.net, obs, nbr, masks)


class PygQ(_QView):
    """The PyG view of a graph Q-network on the k-NN graph of ``nbr`` (the reference)."""

    def forward(self, obs: Tensor, nbr: Tensor, masks: Sequence[Tensor] | None = None,
                train: bool = False) -> Tensor:
        """Q-values through the PyG layers on ``nbr``'s edges.

        ``train`` runs the layers in training mode, so that a layer's own
        dropout (e.g. GAT attention dropout) is active in the loss, drawn from
        the global generator; the feature dropout comes in as ``masks``.
        """
        b, n, d = obs.shape
        flat_masks = None if masks is None else [m.reshape(b * n, -1) for m in masks]
        self.net.train(train)
        try:
            q = self.net(obs.reshape(b * n, d), padded_to_edge_index(nbr), masks=flat_masks)
        finally:
            self.net.eval()
        return q.view(b, n, -1)


def seeded_init(net: GraphQNetwork, seed: int) -> tuple[Tensor, torch.Generator]:
    """Seed ``seed``'s initial flat parameters of ``net``'s architecture and the rest of its stream.

    PyG and torch initialise layers from the global generator, so it is
    forked, seeded with ``seed`` and restored: the weights depend on the seed
    alone, not on what ran before or beside it in the process. The returned
    generator continues that seeded stream where initialisation left it
    (what ``torch.manual_seed(seed)`` followed by building the network leaves
    in the global generator).

    Shapes:
        output: (P,), generator
    """
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(seed))
        fresh = GraphQNetwork(net.cfg)
        rest = torch.Generator()
        rest.set_state(torch.get_rng_state())
    return flatten_parameters(fresh), rest


def init_parameters(net: GraphQNetwork, seed: int) -> Tensor:
    """Seed ``seed``'s initial flat parameters (:func:`seeded_init` without the stream).

    Shapes:
        output: (P,)
    """
    return seeded_init(net, seed)[0]


class SeedLearner:
    """Online, target and frozen networks and Adam of S seeds, stepped together.

    Args:
        net: A network of the architecture (its weights are not used).
        init: Initial flat parameters, one row per seed.
        lr: Adam learning rate.
        grad_clip: Gradient-norm clip (as ``clip_grad_norm_``), or None.
        compile: Compile the step and the forwards with inductor.
        backend: ``dense`` (the dense k-NN form) or ``pyg`` (the PyG layers;
            eager only).
        betas: Adam's (beta1, beta2).
        eps: Adam's epsilon.

    Raises:
        NoDenseFormError: ``compile`` and a layer without a dense form (names the aggregator).
        ValueError: ``compile`` with ``backend: pyg``, or ``init`` of the wrong width.

    Shapes:
        init: (S, P)
    """

    def __init__(
        self, net: GraphQNetwork, init: Tensor, lr: float, grad_clip: float | None = None,
        compile: bool = False, backend: str = "dense", betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
    ):
        template = copy.deepcopy(net).eval()  # weights come from the flat rows; eval: no nn.Dropout
        for p in template.parameters():
            p.requires_grad_(False)
        self.aggregator = net.cfg.aggregator
        if backend not in ("dense", "pyg"):
            raise ValueError(f"backend: unknown backend {backend!r}")
        why = dense_form_error(template) if backend == "dense" else None
        if why is not None:
            if compile:
                raise NoDenseFormError(
                    f"{why}; without a dense k-NN form it cannot take the compiled learning "
                    "step: set train.compile: false to train it eagerly through its PyG layers"
                )
            log.warning("%s: training eagerly through the PyG layers", why)
            backend = "pyg"
        if backend == "pyg" and compile:
            raise ValueError("train.backend: pyg runs eager only; set train.compile: false")
        self.backend, self.compiled = backend, compile
        self.module: nn.Module = DenseQ(template) if backend == "dense" else PygQ(template)
        self.layout = parameter_layout(self.module)
        if init.dim() != 2 or init.shape[1] != self.layout.size:
            raise ValueError(f"init: need (S, {self.layout.size}), got {tuple(init.shape)}")
        self.seeds = init.shape[0]
        self.online = init.detach().clone().contiguous()
        self.target = self.online.clone()
        self.frozen = self.online.clone()
        self.exp_avg = torch.zeros_like(self.online)
        self.exp_avg_sq = torch.zeros_like(self.online)
        self.lr, self.betas, self.eps, self.grad_clip = lr, betas, eps, grad_clip
        self.p_drop = float(net.cfg.dropout)
        self.hidden = [int(net.cfg.hidden)] * int(net.cfg.layers)
        self.steps = 0
        self._update: Callable[..., Tensor] = self._update_eager
        self._q: Callable[..., Tensor] = self._q_eager
        if compile:
            self._update = ShapeCompiled(self._update_eager, f"{self.aggregator} gradient step")
            self._q = ShapeCompiled(self._q_eager, f"{self.aggregator} Q forward")

    # ------------------------------------------------------------ per-seed functions
    def _q_one(self, flat: Tensor, obs: Tensor, nbr: Tensor, masks=None,
               train: bool = False) -> Tensor:
        return functional_call(self.module, self.layout.views(flat), (obs, nbr),
                               {"masks": masks, "train": train})

    def _loss_one(self, flat: Tensor, obs: Tensor, nbr: Tensor, actions: Tensor, target: Tensor,
                  masks) -> Tensor:
        return td_loss(self._q_one(flat, obs, nbr, masks, train=True), actions, target)

    def _step_one(self, flat, exp_avg, exp_avg_sq, step_size, bc2_sqrt, obs, nbr, actions,
                  target, *uniforms):
        masks = None
        if uniforms:
            keep = 1.0 - self.p_drop
            masks = [(u >= self.p_drop).to(obs.dtype).div(keep) for u in uniforms]
        grad, loss = grad_and_value(self._loss_one)(flat, obs, nbr, actions, target, masks)
        if self.grad_clip is not None:
            grad = grad * clip_coefficient(grad.split(self.layout.numels), self.grad_clip)
        flat, exp_avg, exp_avg_sq = adam_update(flat, exp_avg, exp_avg_sq, grad, step_size,
                                                bc2_sqrt, self.betas, self.eps)
        return flat, exp_avg, exp_avg_sq, loss

    def _map_seeds(self, fn: Callable, args: tuple, batched: Sequence[bool]):
        """``fn`` per seed: ``vmap`` over axis 0 of the batched args (dense), or a loop (PyG)."""
        if self.backend == "dense":
            return vmap(fn, in_dims=tuple(0 if b else None for b in batched))(*args)
        outs = [fn(*(a[s] if b else a for a, b in zip(args, batched, strict=True)))
                for s in range(self.seeds)]
        if isinstance(outs[0], tuple):
            return tuple(torch.stack(parts) for parts in zip(*outs, strict=True))
        return torch.stack(outs)

    # ------------------------------------------------------------ stacked functions
    def _update_eager(self, flat, exp_avg, exp_avg_sq, step_size, bc2_sqrt, obs, nbr, actions,
                      target, *uniforms):
        args = (flat, exp_avg, exp_avg_sq, step_size, bc2_sqrt, obs, nbr.long(), actions.long(),
                target, *uniforms)
        batched = (True, True, True, False, False, True, True, True, True) + (True,) * len(uniforms)
        new, m, v, loss = self._map_seeds(self._step_one, args, batched)
        flat.copy_(new)
        exp_avg.copy_(m)
        exp_avg_sq.copy_(v)
        return loss

    def _q_eager(self, flat: Tensor, obs: Tensor, nbr: Tensor) -> Tensor:
        return self._map_seeds(self._q_one, (flat, obs, nbr.long()), (True, True, True))

    # ------------------------------------------------------------ public API
    def draw_uniforms(self, count: int, b: int, n: int,
                      generators: Sequence[torch.Generator]) -> list[Tensor] | None:
        """Dropout uniforms of ``count`` steps, each seed from its own generator.

        Seed ``s`` draws one ``(count, B, N, hidden)`` block per layer from
        ``generators[s]``, whatever the other seeds do. Step ``c`` of layer
        ``l`` keeps unit ``u`` of seed ``s`` where ``out[l][c, s, u] >= p``.

        Returns:
            One (count, S, B, N, hidden) tensor per layer, or None without dropout.
        """
        if self.p_drop == 0:
            return None
        if len(generators) != self.seeds:
            raise ValueError(f"generators: need {self.seeds}, got {len(generators)}")
        return [
            torch.stack([torch.rand(count, b, n, h, generator=g) for g in generators], dim=1)
            for h in self.hidden
        ]

    @torch.no_grad()
    def step(self, obs: Tensor, nbr: Tensor, actions: Tensor, target: Tensor,
             uniforms: Sequence[Tensor] | None = None) -> Tensor:
        """One gradient step of every seed; returns each seed's (pre-update) TD loss.

        Args:
            obs: Observations of each seed's batch.
            nbr: Neighbour indices within each swarm (any integer dtype).
            actions: Taken actions.
            target: TD targets y.
            uniforms: This step's dropout uniforms, one (S, B, N, hidden) per
                layer (a step of :meth:`draw_uniforms`); None without dropout.

        Shapes:
            obs: (S, B, N, n_obs); nbr: (S, B, N, kk); actions, target: (S, B, N) -> (S,)
        """
        if (uniforms is None) != (self.p_drop == 0):
            raise ValueError("uniforms: needed exactly when the model has dropout")
        self.steps += 1
        beta1, beta2 = self.betas
        step_size = torch.tensor(self.lr / (1 - beta1 ** self.steps))
        bc2_sqrt = torch.tensor((1 - beta2 ** self.steps) ** 0.5)
        return self._update(self.online, self.exp_avg, self.exp_avg_sq, step_size, bc2_sqrt,
                            obs.contiguous(), nbr.contiguous(), actions.contiguous(),
                            target.contiguous(), *[u.contiguous() for u in uniforms or ()])

    @torch.no_grad()
    def q_values(self, flat: Tensor, obs: Tensor, nbr: Tensor) -> Tensor:
        """Q-values (no dropout) of every seed's network whose flat parameters are ``flat``.

        Args:
            flat: :attr:`online`, :attr:`target` or :attr:`frozen`.
            obs: Observations per seed.
            nbr: Neighbour indices (any integer dtype).

        Shapes:
            flat: (S, P); obs: (S, B, N, n_obs); nbr: (S, B, N, kk) -> (S, B, N, n_actions)
        """
        return self._q(flat, obs.contiguous(), nbr.contiguous())

    def sync_target(self) -> None:
        """theta^- <- theta for every seed."""
        self.target.copy_(self.online)

    def freeze(self) -> None:
        """Keep the current online weights of every seed for validation."""
        self.frozen.copy_(self.online)

    def state_dict(self, flat: Tensor, seed_index: int) -> dict[str, Tensor]:
        """The :class:`GraphQNetwork` ``state_dict`` of one row of ``flat`` (a copy)."""
        prefix = "net."
        return {name[len(prefix):]: view.clone()
                for name, view in self.layout.views(flat[seed_index]).items()}
