"""Dense k-NN forms of the message-passing layers of :mod:`swarmscale.model`.

The PyG layers scatter messages over an ``edge_index``. A k-NN graph has a
fixed in-degree: every agent receives exactly ``kk = min(k, N - 1)`` messages,
so the same computation can be written as a *gather* over a neighbour index
tensor ``nbr (B, N, kk)`` (as returned by :func:`swarmscale.graph.knn_neighbours`)
on ``(B, N, d)`` tensors. That removes the scatter/softmax-by-index machinery
and the ``edge_index`` construction from the learning step, which is
overhead-dominated at the paper's sizes (batch 32 x 10 agents).

Every dense layer reads **the PyG module's own parameters** (no copies), so a
:class:`~swarmscale.model.GraphQNetwork` trained through :func:`dense_q` is the
same network that :meth:`GraphQNetwork.forward` evaluates; ``tests/test_dense.py``
checks outputs and gradients against the PyG path for every aggregator.

===========  ==================================================================
aggregator   dense form (``x_j`` gathered through ``nbr``)
===========  ==================================================================
``gat``      ``z = W h``; ``e_ij = leaky_relu(a_src.z_j + a_dst.z_i, 0.2)`` over
             ``j in N(i)`` (plus ``j = i`` with self-loops); softmax over j;
             ``sum_j alpha_ij z_j + b``
``gcn``      ``z = W h``; ``sum_{j in N(i) (+ i)} z_j / sqrt(deg_j deg_i) + b``
             with ``deg = kk (+ 1)``, the in-degree, equal for every k-NN node
``sage``     ``lin_l(mean_j h_j) + lin_r(h_i)``
``mean``     ``lin_rel(mean_j h_j) + lin_root(h_i)`` (``max``, ``sum`` alike)
``none``     ``Linear(h_i)``
===========  ==================================================================

A layer type without a dense form (a future registry entry) falls back to
the PyG layer on the equivalent ``edge_index`` inside :func:`dense_layer`.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor
from torch_geometric.nn import GATConv, GCNConv, GraphConv, SAGEConv

from swarmscale.graph import neighbours_to_edge_index

__all__ = ["DENSE_LAYERS", "dense_embed", "dense_layer", "dense_q", "gather_neighbours"]

DENSE_LAYERS = ("gat", "gcn", "sage", "mean", "max", "sum", "none")
"""Aggregators with a dense form here (all of :data:`swarmscale.config.AGGREGATORS`)."""


def gather_neighbours(x: Tensor, nbr: Tensor) -> Tensor:
    """Features of each agent's neighbours.

    Shapes:
        x: (B, N, d); nbr: (B, N, kk) int64 -> (B, N, kk, d)
    """
    b, n, kk = nbr.shape
    d = x.shape[-1]
    idx = nbr.reshape(b, n * kk, 1).expand(b, n * kk, d)
    return torch.gather(x, 1, idx).view(b, n, kk, d)


def _gather_scalar(s: Tensor, nbr: Tensor) -> Tensor:
    """Per-node scalars of each agent's neighbours: (B, N), (B, N, kk) -> (B, N, kk)."""
    b, n, kk = nbr.shape
    return torch.gather(s, 1, nbr.reshape(b, n * kk)).view(b, n, kk)


def _gat(conv: GATConv, h: Tensor, nbr: Tensor) -> Tensor:
    if conv.heads != 1 or conv.lin is None or conv.res is not None or conv.lin_edge is not None:
        raise NotImplementedError("dense GAT supports heads=1, shared lin, no residual/edge_dim")
    z = conv.lin(h)  # (B, N, C)
    att_src = conv.att_src.view(-1)
    att_dst = conv.att_dst.view(-1)
    a_src = z @ att_src  # (B, N)
    a_dst = z @ att_dst  # (B, N)
    z_j = gather_neighbours(z, nbr)  # (B, N, kk, C)
    logits = _gather_scalar(a_src, nbr) + a_dst.unsqueeze(-1)  # (B, N, kk)
    if conv.add_self_loops:
        z_j = torch.cat([z_j, z.unsqueeze(2)], dim=2)
        logits = torch.cat([logits, (a_src + a_dst).unsqueeze(-1)], dim=-1)
    logits = F.leaky_relu(logits, conv.negative_slope)
    alpha = torch.softmax(logits, dim=-1)
    alpha = F.dropout(alpha, p=conv.dropout, training=conv.training)
    out = (alpha.unsqueeze(-1) * z_j).sum(dim=2)
    if conv.bias is not None:
        out = out + conv.bias
    return out


def _gcn(conv: GCNConv, h: Tensor, nbr: Tensor) -> Tensor:
    if not conv.normalize or conv.improved:
        raise NotImplementedError("dense GCN supports normalize=True, improved=False")
    z = conv.lin(h)
    agg = gather_neighbours(z, nbr).sum(dim=2)
    deg = nbr.shape[-1]
    if conv.add_self_loops:
        agg = agg + z
        deg += 1
    out = agg / deg  # 1/sqrt(deg_j deg_i) with equal in-degrees
    if conv.bias is not None:
        out = out + conv.bias
    return out


def _sage(conv: SAGEConv, h: Tensor, nbr: Tensor) -> Tensor:
    if conv.project or conv.normalize or not conv.root_weight or str(conv.aggr) != "mean":
        raise NotImplementedError("dense SAGE: aggr=mean, root_weight, no project/normalize")
    out = conv.lin_l(gather_neighbours(h, nbr).mean(dim=2))
    return out + conv.lin_r(h)


_REDUCE = {"mean": lambda t: t.mean(dim=2), "add": lambda t: t.sum(dim=2),
           "sum": lambda t: t.sum(dim=2), "max": lambda t: t.amax(dim=2)}


def _graph(conv: GraphConv, h: Tensor, nbr: Tensor) -> Tensor:
    reduce = _REDUCE.get(str(conv.aggr))
    if reduce is None:
        raise NotImplementedError(f"dense GraphConv: unsupported aggr {conv.aggr!r}")
    out = conv.lin_rel(reduce(gather_neighbours(h, nbr)))
    return out + conv.lin_root(h)


def _pyg_fallback(conv: torch.nn.Module, h: Tensor, nbr: Tensor) -> Tensor:
    b, n, d = h.shape
    out = conv(h.reshape(b * n, d), neighbours_to_edge_index(nbr))
    return out.view(b, n, -1)


def dense_layer(conv: torch.nn.Module, h: Tensor, nbr: Tensor) -> Tensor:
    """One message-passing layer (before activation/dropout) in dense k-NN form.

    Args:
        conv: A layer built by :data:`swarmscale.model.CONV_REGISTRY` (its
            parameters are used as they are).
        h: Node embeddings per environment.
        nbr: Neighbour indices within each environment (no self-index).

    Shapes:
        h: (B, N, d_in); nbr: (B, N, kk) int64 -> (B, N, d_out)

    """
    if isinstance(conv, GATConv):
        try:
            return _gat(conv, h, nbr)
        except NotImplementedError:
            return _pyg_fallback(conv, h, nbr)
    if isinstance(conv, GCNConv):
        try:
            return _gcn(conv, h, nbr)
        except NotImplementedError:
            return _pyg_fallback(conv, h, nbr)
    if isinstance(conv, SAGEConv):
        try:
            return _sage(conv, h, nbr)
        except NotImplementedError:
            return _pyg_fallback(conv, h, nbr)
    if isinstance(conv, GraphConv):
        try:
            return _graph(conv, h, nbr)
        except NotImplementedError:
            return _pyg_fallback(conv, h, nbr)
    if isinstance(conv, torch.nn.Linear):
        return conv(h)
    return _pyg_fallback(conv, h, nbr)


def dense_embed(model: torch.nn.Module, x: Tensor, nbr: Tensor) -> Tensor:
    """Compute the final embeddings h^(K), as :meth:`GraphQNetwork.embed` on the k-NN graph.

    Shapes:
        x: (B, N, n_obs); nbr: (B, N, kk) -> (B, N, hidden)
    """
    h = x
    for conv in model.convs:
        h = model.dropout(model.act(dense_layer(conv, h, nbr)))
    return h


def dense_q(model: torch.nn.Module, obs: Tensor, nbr: Tensor) -> Tensor:
    """Q-values of every agent, equal to the PyG forward on ``knn`` edges.

    Args:
        model: A :class:`~swarmscale.model.GraphQNetwork` (train/eval mode is
            respected: dropout is active in training mode).
        obs: Observations per environment.
        nbr: Neighbour indices, e.g. ``knn_neighbours(obs[..., :2], k)``.

    Shapes:
        obs: (B, N, n_obs); nbr: (B, N, kk) int64 -> (B, N, n_actions)

    """
    return model.head(dense_embed(model, obs, nbr))
