"""Communication graphs, batched over environments.

The paper's graph (``knn``): each agent receives messages from its
``min(k, N - 1)`` nearest other agents of the same environment (itself
excluded; whether a layer adds a self-loop is the layer's choice, see
:mod:`swarmscale.policy.model`). Edges are in PyG ``edge_index`` form ``[source,
target]``: messages flow from neighbour ``j = edge_index[0]`` to agent
``i = edge_index[1]``.

Ties in distance are broken by the smaller agent index, deterministically:
distances are compared as ``(distance, index)`` pairs via a stable sort.

The authors' public code built two other graphs, mirrored here for the
``config/authors_protocol.yaml`` profile:

* **training** (:func:`complete_neighbours`): fully connected over ``i != j``,
  independent of positions, plus one extra edge ``(0, 0)``: agent 0 is the
  only node with a self-loop. The in-degree varies (N for agent 0, N - 1 for
  the rest), so the neighbour lists are padded with ``-1``
  (:data:`PAD`), which the dense layers mask.
* **test** (:func:`authors_test_edge_index`): for every agent i its k nearest
  agents *including itself*, every such edge added in both directions (so
  edges repeat and each node has a double self-loop), plus the extra
  ``(0, 0)`` edge. Duplicate edges count twice in PyG's layers.

Ties in the authors' test graph (``model.test_ties``): ``index`` breaks them
as above (a stable sort of ``torch.cdist`` distances); ``topk`` is the authors'
own selection, step for step: each agent's distances ``||p_j - p_i||`` by
:func:`torch.linalg.vector_norm` of ``p_j - p_i`` (their float32 values), its
``k`` nearest by ``torch.topk(largest=False)`` in the order ``topk`` returns
them, and the edges in their order (per agent ``i``, per neighbour ``j``:
``i -> j`` then ``j -> i``; the ``(0, 0)`` edge last). Which of two equal
distances ``topk`` returns first is an implementation detail of torch; this
mode calls ``topk`` itself, so it equals it by construction, and
``tests/policy/test_graph.py`` shows on a planted tie of the start grid that it
differs from the index order and equals a one-agent-at-a-time ``topk``.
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


PAD = -1
"""Neighbour index of an empty slot in a padded neighbour list."""


def complete_neighbours(batch: int, n_agents: int, device: torch.device | str = "cpu") -> Tensor:
    """The authors' training graph: everyone else, plus agent 0 hearing itself.

    Row ``i`` lists every agent ``j != i`` in index order; agent 0's last slot
    is ``0`` (the extra ``(0, 0)`` edge), every other agent's last slot is
    :data:`PAD`.

    Shapes:
        output: (batch, n_agents, n_agents) int64

    Raises:
        ValueError: If N < 2.
    """
    n = int(n_agents)
    if n < 2:
        raise ValueError(f"n_agents: a graph needs at least 2 agents, got {n}")
    idx = torch.arange(n, device=device)
    others = idx.view(1, n).expand(n, n)[~torch.eye(n, dtype=torch.bool, device=device)]
    rows = others.view(n, n - 1)
    last = torch.full((n, 1), PAD, dtype=torch.long, device=device)
    last[0, 0] = 0
    return torch.cat([rows, last], dim=1).unsqueeze(0).expand(int(batch), n, n).contiguous()


def training_neighbours(pos: Tensor, k: int, graph: str) -> Tensor:
    """Neighbour lists of the training graph ``graph`` (``knn`` or ``complete``).

    Shapes:
        pos: (B, N, 2) -> (B, N, kk) int64 (``complete``: kk = N, padded with :data:`PAD`)

    Raises:
        ValueError: For an unknown graph name.
    """
    if graph == "knn":
        return knn_neighbours(pos, k)
    if graph == "complete":
        return complete_neighbours(pos.shape[0], pos.shape[1], pos.device)
    raise ValueError(f"graph: expected knn | complete, got {graph!r}")


def padded_to_edge_index(nbr: Tensor) -> Tensor:
    """:func:`neighbours_to_edge_index` of a padded neighbour list (:data:`PAD` slots dropped).

    Shapes:
        nbr: (B, N, kk) -> edge_index (2, E), E = number of non-PAD slots
    """
    edges = neighbours_to_edge_index(nbr.clamp(min=0))
    return edges[:, nbr.reshape(-1) != PAD]


TIES = ("index", "topk")
"""Tie rules of the authors' test graph (``model.test_ties``)."""


def authors_nearest(pos: Tensor, k: int) -> Tensor:
    """Each agent's ``min(k, N)`` nearest agents, itself included, as the authors pick them.

    ``torch.topk(d_i, k, largest=False)`` over ``d_i[j] = ||p_j - p_i||``
    (:func:`torch.linalg.vector_norm` of the difference, float32), in the order
    ``topk`` returns them. Batched over environments and agents; equal, index
    for index, to calling ``topk`` on one agent's 1-D distance row at a time
    (tested), which is how the authors' code calls it.

    Shapes:
        pos: (B, N, 2) -> (B, N, min(k, N)) int64
    """
    dist = torch.linalg.vector_norm(pos.unsqueeze(-3) - pos.unsqueeze(-2), dim=-1)  # [b, i, j]
    return torch.topk(dist, min(int(k), pos.shape[1]), dim=-1, largest=False).indices


def authors_test_edge_index(pos: Tensor, k: int, ties: str = "index") -> Tensor:
    """The authors' test graph of a batch of swarms as one disjoint PyG graph.

    For each agent ``i`` the set ``S_i`` of its ``min(k, N)`` nearest agents
    by distance, itself included; for every ``j`` in ``S_i`` both edges
    ``j -> i`` and ``i -> j``; then one extra ``0 -> 0`` edge per environment.
    Node ``b * N + i`` is agent ``i`` of environment ``b``.

    ``ties="index"``: ``S_i`` from a stable sort of ``torch.cdist`` distances
    (ties to the lower index); per environment all ``j -> i`` edges, then all
    ``i -> j``, then ``0 -> 0``. ``ties="topk"``: the authors' selection
    (:func:`authors_nearest`) and their edge order, per agent ``i`` and
    neighbour ``j`` in ``topk``'s order ``i -> j`` then ``j -> i``, then
    ``0 -> 0`` (the order fixes the order of PyG's per-node sums, hence their
    float rounding).

    Shapes:
        pos: (B, N, 2) -> edge_index (2, B * (2 * N * min(k, N) + 1)) int64

    Raises:
        ValueError: If k < 1, N < 2 or ``ties`` is unknown.
    """
    if k < 1:
        raise ValueError(f"k: must be >= 1, got {k}")
    b, n, _ = pos.shape
    if n < 2:
        raise ValueError(f"pos: a graph needs at least 2 agents, got {n}")
    if ties not in TIES:
        raise ValueError(f"ties: expected one of {TIES}, got {ties!r}")
    kk = min(int(k), n)
    if ties == "topk":
        offset = (torch.arange(b, device=pos.device) * n).view(b, 1, 1)
        j = authors_nearest(pos, kk) + offset  # (B, N, kk)
        i = torch.arange(n, device=pos.device).view(1, n, 1).expand(b, n, kk) + offset
        zero = offset.view(b, 1)
        src = torch.cat([torch.stack([i, j], dim=-1).reshape(b, -1), zero], dim=1)
        dst = torch.cat([torch.stack([j, i], dim=-1).reshape(b, -1), zero], dim=1)
        return torch.stack([src.reshape(-1), dst.reshape(-1)])
    dist = torch.cdist(pos, pos)  # (B, N, N); the agent itself at distance 0
    nearest = torch.sort(dist, dim=-1, stable=True).indices[..., :kk]  # (B, N, kk), i included
    offset = (torch.arange(b, device=pos.device) * n).view(b, 1, 1)
    j = (nearest + offset).reshape(b, -1)  # neighbour j of ...
    i = (torch.arange(n, device=pos.device).view(1, n, 1).expand(b, n, kk) + offset).reshape(b,
                                                                                            -1)
    zero = (torch.arange(b, device=pos.device) * n).view(b, 1)
    src = torch.cat([j, i, zero], dim=1).reshape(-1)  # j -> i, i -> j, 0 -> 0
    dst = torch.cat([i, j, zero], dim=1).reshape(-1)
    return torch.stack([src, dst])
