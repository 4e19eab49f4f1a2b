"""Dense k-NN forms of the message-passing layers of :mod:`swarmscale.policy.model`.

The PyG layers scatter messages over an ``edge_index``. A k-NN graph has a
fixed in-degree: every agent receives exactly ``kk = min(k, N - 1)`` messages,
so the same computation can be written as a *gather* over a neighbour index
tensor ``nbr (B, N, kk)`` (as returned by :func:`swarmscale.policy.graph.knn_neighbours`)
on ``(B, N, d)`` tensors. Every shape is then fixed by ``(B, N, kk)``: no
data-dependent sizes, no ``edge_index`` construction and no scatter in the
forward, so :mod:`swarmscale.learn.step` can differentiate, ``vmap`` over seeds and
compile these functions as one graph.

Every dense layer reads **the PyG module's own parameters** (no copies), so
``torch.func.functional_call`` can swap in any other weights of the same
architecture (a seed's flat parameter vector, the target network's), and a
:class:`~swarmscale.policy.model.GraphQNetwork` trained through :func:`dense_q` is
the same network that :meth:`GraphQNetwork.forward` evaluates;
``tests/policy/test_dense.py`` checks outputs and gradients against the PyG path for
every aggregator.

===========  ==================================================================
aggregator   dense form (``x_j`` gathered through ``nbr``, slot by slot)
===========  ==================================================================
``gat``      ``z = W h``; ``e_ij = leaky_relu(a_src.z_j + a_dst.z_i, 0.2)`` over
             the slots ``j`` of ``N(i)`` (plus ``j = i`` with self-loops);
             softmax over the slots; ``sum_j alpha_ij z_j + b``
``gcn``      ``z = W h``; ``sum_{j in N(i) (+ i)} z_j / sqrt(deg_j deg_i) + b``
             with ``deg = kk (+ 1)``, the in-degree, equal for every k-NN node
``sage``     ``lin_l(max_j relu(lin(h_j))) + lin_r(h_i)`` (GraphSAGE-pool; also mean, sum)
``mean``     ``lin_rel(mean_j h_j) + lin_root(h_i)`` (``max``, ``sum`` alike)
``none``     ``Linear(h_i)``
===========  ==================================================================

Each neighbour slot is one edge, so a neighbour listed twice counts twice,
exactly as PyG's scatter counts a duplicate edge (GAT's softmax included).
That is why the GAT form gathers per slot instead of writing attention
weights into an ``(N, N)`` matrix: an ``index_put`` would keep only one of
two duplicate edges. Graphs whose in-degree varies (a padded neighbour list)
need one more input, a validity mask ``(B, N, kk)``: invalid slots get
``-inf`` logits (GAT), zero weight in sums and means, ``-inf`` in max, and a
per-node degree (GCN). The functions are written slot-wise so that mask is a
local change to each of them.

A layer configuration without a dense form raises :class:`NoDenseFormError`
naming the aggregator; :func:`has_dense_form` asks without computing.
Nothing falls back to PyG silently: PyG's layers have data-dependent shapes
(``remove_self_loops``) and cannot be traced into a static graph.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch_geometric.nn import GATConv, GCNConv, GraphConv, SAGEConv

__all__ = [
    "DENSE_LAYERS", "NoDenseFormError", "dense_embed", "dense_layer", "dense_q",
    "dense_form_error", "gather_neighbours", "has_dense_form", "slot_sum",
]


class NoDenseFormError(NotImplementedError):
    """A layer (configuration) has no dense k-NN form; the message names it."""


def flat_neighbour_index(nbr: Tensor) -> Tensor:
    """Neighbour indices into the flattened ``(B * N)`` node axis.

    Shapes:
        nbr: (B, N, kk) -> (B * N * kk,) int64
    """
    b, n, _ = nbr.shape
    return (nbr + (torch.arange(b, device=nbr.device) * n).view(b, 1, 1)).reshape(-1)


def gather_neighbours(x: Tensor, nbr: Tensor) -> Tensor:
    """Features of each agent's neighbours (``index_select`` on the flat node axis).

    Shapes:
        x: (B, N, d); nbr: (B, N, kk) int64 -> (B, N, kk, d)
    """
    b, n, kk = nbr.shape
    d = x.shape[-1]
    return x.reshape(b * n, d).index_select(0, flat_neighbour_index(nbr)).view(b, n, kk, d)


def slot_sum(x: Tensor, weights: Tensor | None = None) -> Tensor:
    """Sum over the neighbour slots, optionally weighted, written slot by slot.

    ``((w_0 x_0 + w_1 x_1) + w_2 x_2) + ...``: every add is pointwise over the
    feature axis. Why not ``(w.unsqueeze(-1) * x).sum(dim=2)``: for a slot axis
    of 8 or more (the AVX2 width of fp32; ``k = 8``, or the complete training
    graph at N = 10), inductor's CPU code generator vectorises that reduction
    *across the slots* and then fetches each lane through the neighbour index
    one element at a time; the compiled target forward of a ``k = 8`` training
    ran 4x slower than slot by slot, and the gradient step 1.8x
    (docs/PERFORMANCE.md). The order is the sequential one: bitwise the same as
    ``.sum(dim=2)`` in eager mode (up to 17 slots, where ATen's cascade sum
    starts) and in compiled code below 8 slots, so the paper config (k = 5)
    trains to the same bits as before.

    Shapes:
        x: (B, N, S, d); weights: (B, N, S) or None -> (B, N, d)
    """
    def term(j: int) -> Tensor:
        return x[:, :, j] if weights is None else weights[..., j:j + 1] * x[:, :, j]

    out = term(0)
    for j in range(1, x.shape[2]):
        out = out + term(j)
    return out


def _sources(nbr: Tensor, self_loops: bool) -> Tensor:
    """Message sources of every agent: its neighbours, then itself with self-loops.

    PyG's ``add_self_loops`` first removes existing self-loops; k-NN lists
    never hold the agent itself, so appending one slot is the same.

    Shapes:
        nbr: (B, N, kk) -> (B, N, S), S = kk + self_loops
    """
    if not self_loops:
        return nbr
    b, n, _ = nbr.shape
    own = torch.arange(n, device=nbr.device).view(1, n, 1).expand(b, n, 1)
    return torch.cat([nbr, own], dim=-1)


def _gat(conv: GATConv, h: Tensor, nbr: Tensor, mask: Tensor | None = None) -> Tensor:
    if conv.heads != 1 or conv.lin is None or conv.res is not None or conv.lin_edge is not None:
        raise NoDenseFormError("gat: the dense form needs heads=1, a shared lin, no residual or "
                               "edge_dim")
    if conv.dropout > 0:  # its masks would have to be inputs, like the feature dropout's
        raise NoDenseFormError("gat: attention dropout has no dense form")
    z = conv.lin(h)  # (B, N, C)
    a_src = (z * conv.att_src.view(-1)).sum(-1)  # (B, N)
    a_dst = (z * conv.att_dst.view(-1)).sum(-1)  # (B, N)
    src = _sources(nbr, conv.add_self_loops)  # (B, N, S)
    logits = F.leaky_relu(
        gather_neighbours(a_src.unsqueeze(-1), src).squeeze(-1) + a_dst.unsqueeze(-1),
        conv.negative_slope)
    if mask is not None:  # empty slots take no attention
        logits = logits.masked_fill(~_sources_mask(mask, nbr, conv.add_self_loops),
                                     float("-inf"))
    alpha = torch.softmax(logits, dim=-1)  # (B, N, S)
    out = slot_sum(gather_neighbours(z, src), alpha)
    if conv.bias is not None:
        out = out + conv.bias
    return out


def _without_self(mask: Tensor, nbr: Tensor) -> Tensor:
    """``mask`` with the slots that hold the node itself cleared.

    PyG's ``add_self_loops`` removes existing self-loops before adding one per
    node (the authors' extra ``(0, 0)`` edge among them); a padded list may
    hold such a slot, a k-NN list never does.
    """
    own = torch.arange(nbr.shape[1], device=nbr.device).view(1, -1, 1)
    return mask & (nbr != own)


def _sources_mask(mask: Tensor, nbr: Tensor, self_loops: bool) -> Tensor:
    """The validity of :func:`_sources`' slots: the neighbours', then the (valid) self slot."""
    if not self_loops:
        return mask
    mask = _without_self(mask, nbr)
    return torch.cat([mask, torch.ones_like(mask[..., :1])], dim=-1)


def _gcn(conv: GCNConv, h: Tensor, nbr: Tensor, mask: Tensor | None = None) -> Tensor:
    if not conv.normalize or conv.improved:
        raise NoDenseFormError("gcn: the dense form needs normalize=True, improved=False")
    z = conv.lin(h)
    loops = int(conv.add_self_loops)
    if mask is None:  # every k-NN node has the same in-degree
        agg = slot_sum(gather_neighbours(z, nbr))
        deg = nbr.shape[-1] + loops
        if loops:
            agg = agg + z
        out = agg / deg  # 1/sqrt(deg_j deg_i) with equal in-degrees
    else:  # in-degrees differ: 1/sqrt(deg_j deg_i) per edge, as PyG's gcn_norm
        w = (_without_self(mask, nbr) if loops else mask).to(z.dtype)
        deg = w.sum(-1) + loops  # (B, N) in-degree of each node
        inv = deg.clamp(min=1).rsqrt()
        w = w * gather_neighbours(inv.unsqueeze(-1), nbr).squeeze(-1) * inv.unsqueeze(-1)
        out = slot_sum(gather_neighbours(z, nbr), w)
        if loops:
            out = out + z * (inv * inv).unsqueeze(-1)
    if conv.bias is not None:
        out = out + conv.bias
    return out


def _masked_mean(x: Tensor, mask: Tensor | None) -> Tensor:
    """x: (B, N, kk, d) -> mean over the valid slots (B, N, d)."""
    if mask is None:
        return slot_sum(x) / x.shape[2]  # what x.mean(dim=2) computes: the sum, then / kk
    w = mask.to(x.dtype)
    return slot_sum(x, w) / w.sum(dim=2, keepdim=True).clamp(min=1)


def _sage(conv: SAGEConv, h: Tensor, nbr: Tensor, mask: Tensor | None = None) -> Tensor:
    aggr = str(conv.aggr)
    if conv.normalize or not conv.root_weight or aggr not in _AGGRS:
        raise NoDenseFormError("sage: the dense form needs aggr mean|max|sum, root_weight, no "
                               "normalize")
    src = F.relu(conv.lin(h)) if conv.project else h  # the pooling aggregator's projection
    out = conv.lin_l(_reduce(aggr, gather_neighbours(src, nbr), mask))
    return out + conv.lin_r(h)


def _reduce(aggr: str, x: Tensor, mask: Tensor | None) -> Tensor:
    """x: (B, N, kk, d) -> the aggregation over the valid slots (B, N, d)."""
    if aggr == "mean":
        return _masked_mean(x, mask)
    if mask is not None:
        fill = float("-inf") if aggr == "max" else 0.0
        x = x.masked_fill(~mask.unsqueeze(-1), fill)
    return x.amax(dim=2) if aggr == "max" else slot_sum(x)


_AGGRS = ("mean", "add", "sum", "max")


def _graph(conv: GraphConv, h: Tensor, nbr: Tensor, mask: Tensor | None = None) -> Tensor:
    aggr = str(conv.aggr)
    if aggr not in _AGGRS:
        raise NoDenseFormError(f"{aggr}: GraphConv has no dense form for aggr {aggr!r}")
    out = conv.lin_rel(_reduce(aggr, gather_neighbours(h, nbr), mask))
    return out + conv.lin_root(h)


def _linear(conv: nn.Linear, h: Tensor, nbr: Tensor, mask: Tensor | None = None) -> Tensor:
    return conv(h)


DENSE_FORMS: dict[type, Callable[..., Tensor]] = {
    GATConv: _gat, GCNConv: _gcn, SAGEConv: _sage, GraphConv: _graph, nn.Linear: _linear,
}
"""Layer class -> its dense form ``(conv, h, nbr, mask=None) -> out`` (exact class only)."""

DENSE_LAYERS = ("gat", "gcn", "sage", "mean", "max", "sum", "none")
"""Aggregators with a dense form here (all of :data:`swarmscale.config.AGGREGATORS`)."""


def _aggregator_name(model: nn.Module) -> str:
    cfg = getattr(model, "cfg", None)
    return str(getattr(cfg, "aggregator", type(model).__name__))


def dense_layer(conv: nn.Module, h: Tensor, nbr: Tensor, mask: Tensor | None = None) -> Tensor:
    """One message-passing layer (before activation/dropout) in dense k-NN form.

    Args:
        conv: A layer built by :data:`swarmscale.policy.model.CONV_REGISTRY` (its
            parameters are used as they are).
        h: Node embeddings per environment.
        nbr: Neighbour indices within each environment (no PAD slots: clamp them).
        mask: Which slots of ``nbr`` are edges (None: all of them).

    Shapes:
        h: (B, N, d_in); nbr: (B, N, kk) int64; mask: (B, N, kk) bool -> (B, N, d_out)

    Raises:
        NoDenseFormError: The layer type or configuration has no dense form.
    """
    form = DENSE_FORMS.get(type(conv))
    if form is None:
        raise NoDenseFormError(f"{type(conv).__name__}: no dense form for this layer type")
    return form(conv, h, nbr, mask)


def dense_form_error(model: nn.Module) -> str | None:
    """Why :func:`dense_q` cannot evaluate ``model``, or None (tried on a 1 x 2-agent input)."""
    try:
        with torch.no_grad():
            dense_q(model, torch.zeros(1, 2, model.cfg.n_obs), torch.tensor([[[1], [0]]]))
    except NoDenseFormError as err:
        return str(err)
    return None


def has_dense_form(model: nn.Module) -> bool:
    """Whether :func:`dense_q` can evaluate ``model``."""
    return dense_form_error(model) is None


def dense_embed(
    model: nn.Module, x: Tensor, nbr: Tensor, masks: Sequence[Tensor] | None = None
) -> Tensor:
    """Compute the final embeddings h^(K), as :meth:`GraphQNetwork.embed` on the graph of ``nbr``.

    Args:
        model: A :class:`~swarmscale.policy.model.GraphQNetwork`.
        x: Observations per environment.
        nbr: Neighbour indices; with a padded training graph (``train_graph``
            not ``knn``) its :data:`swarmscale.policy.graph.PAD` slots are masked.
        masks: Explicit dropout masks, one per layer, already scaled by
            ``1 / (1 - p)``; ``None`` applies ``model.dropout`` (identity in
            eval mode). With masks no random number is drawn here, which is
            what a traced or ``vmap``-ed learning step needs.

    Shapes:
        x: (B, N, n_obs); nbr: (B, N, kk); masks: K x (B, N, hidden) -> (B, N, hidden)
    """
    slots = None
    if getattr(getattr(model, "cfg", None), "train_graph", "knn") != "knn":
        slots = nbr >= 0  # a padded list (graph.PAD = -1 marks an empty slot)
        nbr = nbr.clamp(min=0)
    h = x
    for i, conv in enumerate(model.convs):
        h = model.act(dense_layer(conv, h, nbr, slots))
        h = model.dropout(h) if masks is None else h * masks[i]
    return h


def dense_q(
    model: nn.Module, obs: Tensor, nbr: Tensor, masks: Sequence[Tensor] | None = None
) -> Tensor:
    """Q-values of every agent, equal to the PyG forward on ``knn`` edges.

    Args:
        model: A :class:`~swarmscale.policy.model.GraphQNetwork` (train/eval mode is
            respected when ``masks`` is None: dropout is active in training mode).
        obs: Observations per environment.
        nbr: Neighbour indices, e.g. ``knn_neighbours(obs[..., :2], k)``.
        masks: Explicit dropout masks (see :func:`dense_embed`).

    Shapes:
        obs: (B, N, n_obs); nbr: (B, N, kk) int64 -> (B, N, n_actions)

    Raises:
        NoDenseFormError: A layer of ``model`` has no dense form (names the aggregator).
    """
    try:
        return model.head(dense_embed(model, obs, nbr, masks))
    except NoDenseFormError as err:
        raise NoDenseFormError(f"aggregator {_aggregator_name(model)!r}: {err}") from None
