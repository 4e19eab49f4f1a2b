"""k-nearest-neighbour communication graphs, batched over environments.

Each agent receives messages from its ``min(k, N - 1)`` nearest other agents
of the same environment (itself excluded; whether a layer adds a self-loop is
the layer's choice, see :mod:`swarmscale.model`). Edges are in PyG
``edge_index`` form ``[source, target]``: messages flow from neighbour
``j = edge_index[0]`` to agent ``i = edge_index[1]``.

Ties in distance are broken by the smaller agent index, deterministically:
distances are compared as ``(distance, index)`` pairs via a stable sort.
"""

from __future__ import annotations

import torch
from torch import Tensor


def knn_neighbours(pos: Tensor, k: int) -> Tensor:
    """Indices of each agent's k nearest other agents, nearest first.

    Args:
        pos: Agent positions per environment.
        k: Neighbours per agent; clipped to N - 1.

    Shapes:
        pos: (B, N, 2) -> (B, N, min(k, N - 1)) int64, indices within the environment

    Raises:
        ValueError: If k < 1 or N < 2.
    """
    if k < 1:
        raise ValueError(f"k: must be >= 1, got {k}")
    if pos.dim() != 3:
        raise ValueError(f"pos: expected shape (B, N, 2), got {tuple(pos.shape)}")
    n = pos.shape[1]
    if n < 2:
        raise ValueError(f"pos: a graph needs at least 2 agents, got {n}")
    kk = min(k, n - 1)
    dist = torch.cdist(pos, pos)  # (B, N, N)
    eye = torch.eye(n, dtype=torch.bool, device=pos.device)
    dist = dist.masked_fill(eye, float("inf"))
    order = torch.sort(dist, dim=-1, stable=True).indices  # ties: lower index first
    return order[..., :kk]


def knn_edge_index(pos: Tensor, k: int) -> Tensor:
    """k-NN graph of a batch of swarms as one disjoint PyG graph.

    Node ``b * N + i`` is agent ``i`` of environment ``b``; no edge crosses
    environments and every node has in-degree ``min(k, N - 1)``. Edges are
    ordered by target node, then by neighbour rank.

    Shapes:
        pos: (B, N, 2) -> edge_index (2, B * N * min(k, N - 1)) int64
    """
    nbr = knn_neighbours(pos, k)  # (B, N, kk)
    return neighbours_to_edge_index(nbr)


def neighbours_to_edge_index(nbr: Tensor) -> Tensor:
    """Turn per-environment neighbour lists into a batched ``edge_index``.

    Shapes:
        nbr: (B, N, kk) -> edge_index (2, B * N * kk)
    """
    b, n, kk = nbr.shape
    offset = (torch.arange(b, device=nbr.device) * n).view(b, 1, 1)
    src = (nbr + offset).reshape(-1)
    dst = (torch.arange(b * n, device=nbr.device).view(b, n, 1).expand(b, n, kk)).reshape(-1)
    return torch.stack([src, dst], dim=0)


def batch_vector(num_envs: int, n_agents: int, device: torch.device | str = "cpu") -> Tensor:
    """PyG ``batch`` vector assigning node ``b * N + i`` to graph ``b``.

    Shapes:
        output: (num_envs * n_agents,)
    """
    return torch.arange(num_envs, device=device).repeat_interleave(n_agents)
