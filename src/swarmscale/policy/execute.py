"""Decentralised execution of a trained graph Q-network (Algorithm 2).

At every environment step each agent ``i``

1. senses the positions of the others and picks its neighbours ``N(i)``: its
   ``kk = min(k, N - 1)`` nearest agents (the same rule as training,
   :func:`swarmscale.policy.graph.knn_neighbours`, applied to row ``i`` only);
2. sets ``h_i^(0) = o_i`` (the layers read the raw observation; ``f`` = identity);
3. for each round ``k = 1..K``: receives ``h_j^(k-1)`` from every ``j in N(i)``
   (plus, for GCN, the edge feature ``e_ji = deg_j``, the neighbour's in-degree,
   which symmetric normalisation needs), and computes its own ``h_i^(k)`` on
   its **ego-graph** ``{i} U N(i)`` (a star with edges ``j -> i``) with the
   shared layer;
4. takes ``argmax_a Head(h_i^(K))[a]``.

Vectorisation: the ``B x N`` ego-graphs are batched as ``B x N`` separate
small graphs (node 0 of each is the ego agent), so agent ``i``'s computation
only ever touches the tensors of its own ego-graph. The only cross-agent
operation is message delivery (a gather of the senders' embeddings), which
stands for the radio.

:func:`centralised_actions` is the batched PyG forward on the whole k-NN
graph; ``tests/policy/test_execute.py`` checks that both pick the same actions.

Communication accounting (last call of :meth:`DecentralisedPolicy.act`):
every agent receives ``kk`` messages per round, so ``K * kk`` messages; a
round-``k`` message carries ``h^(k-1)`` as float32, i.e. ``n_obs`` floats in
round 1 and ``hidden`` floats afterwards, plus one float32 degree for GCN.
"""

from __future__ import annotations

import torch
from torch import Tensor
from torch_geometric.nn import GCNConv

from swarmscale.policy.dense import gather_neighbours
from swarmscale.policy.graph import knn_edge_index, knn_neighbours
from swarmscale.policy.model import GraphQNetwork

FLOAT_BYTES = 4
"""Bytes per transmitted float (float32)."""


def _ego_edge_index(num_graphs: int, kk: int, device: torch.device) -> Tensor:
    """Star edges leaf -> centre of ``num_graphs`` ego-graphs of ``1 + kk`` nodes.

    Shapes:
        output: (2, num_graphs * kk)
    """
    base = torch.arange(num_graphs, device=device).view(-1, 1) * (1 + kk)
    src = (base + torch.arange(1, kk + 1, device=device).view(1, -1)).reshape(-1)
    dst = base.expand(num_graphs, kk).reshape(-1)
    return torch.stack([src, dst])


class DecentralisedPolicy:
    """Per-agent execution of a :class:`GraphQNetwork` (Algorithm 2).

    Args:
        model: The trained network (used in eval mode; its mode is restored).

    Attributes:
        messages_per_agent: Messages each agent received in the last step (``K * kk``).
        bytes_per_agent: Payload bytes each agent received in the last step.
        messages_per_round: ``kk`` of the last step (messages per agent per round).
        payload_floats: Floats per message in each round of the last step.

    """

    def __init__(self, model: GraphQNetwork):
        self.model = model
        self.messages_per_agent = 0
        self.bytes_per_agent = 0
        self.messages_per_round = 0
        self.payload_floats: list[int] = []

    def _ego_round(self, index: int, h: Tensor, recv: Tensor, recv_deg: Tensor | None) -> Tensor:
        """Every agent's own update h_i^(k) from its ego-graph.

        Shapes:
            h: (B, N, d) own embeddings; recv: (B, N, kk, d) received;
            recv_deg: (B, N, kk) or None -> (B, N, hidden)
        """
        model = self.model
        b, n, kk, d = recv.shape
        conv = model.convs[index]
        ego = torch.cat([h.unsqueeze(2), recv], dim=2)  # (B, N, 1 + kk, d): node 0 = self
        if isinstance(conv, GCNConv):
            # Symmetric normalisation 1/sqrt(deg_j deg_i) with the received degrees.
            z = conv.lin(ego)  # (B, N, 1 + kk, C)
            own_deg = torch.full((b, n, 1), float(kk + int(conv.add_self_loops)), dtype=z.dtype,
                                 device=z.device)
            out = (z[:, :, 1:] / torch.sqrt(recv_deg * own_deg).unsqueeze(-1)).sum(dim=2)
            if conv.add_self_loops:
                out = out + z[:, :, 0] / own_deg
            if conv.bias is not None:
                out = out + conv.bias
            return model.dropout(model.act(out))
        x = ego.reshape(b * n * (1 + kk), d)
        edges = _ego_edge_index(b * n, kk, h.device)
        out = model.layer(index, x, edges)  # (B * N * (1 + kk), hidden)
        return out.view(b, n, 1 + kk, -1)[:, :, 0]

    @torch.no_grad()
    def act(self, obs: Tensor, k: int) -> Tensor:
        """Greedy decentralised actions of every agent.

        Args:
            obs: Local observations ``[x, y, vx, vy, gx, gy]``.
            k: Neighbours per agent.

        Shapes:
            obs: (B, N, 6) -> actions (B, N) int64

        """
        model = self.model
        was_training = model.training
        model.eval()
        try:
            b, n, _ = obs.shape
            h = obs
            self.payload_floats = []
            if model.communicates:
                nbr = knn_neighbours(obs[..., :2], k)  # row i: agent i's own sensing
                kk = nbr.shape[-1]
                is_gcn = isinstance(model.convs[0], GCNConv)
                for index in range(len(model.convs)):
                    # Radio: agent i receives h_j^(k-1) (and deg_j for GCN) from j in N(i).
                    recv = gather_neighbours(h, nbr)
                    recv_deg = None
                    if is_gcn:
                        deg = float(kk + int(model.convs[index].add_self_loops))
                        own = torch.full((b, n, 1), deg, dtype=h.dtype, device=h.device)
                        recv_deg = gather_neighbours(own, nbr).squeeze(-1)
                    self.payload_floats.append(h.shape[-1] + int(is_gcn))
                    h = self._ego_round(index, h, recv, recv_deg)
                self.messages_per_round = kk
            else:
                for index in range(len(model.convs)):
                    h = model.layer(index, h.reshape(b * n, -1), None).view(b, n, -1)
                self.messages_per_round = 0
            self.messages_per_agent = self.messages_per_round * len(self.payload_floats)
            self.bytes_per_agent = self.messages_per_round * FLOAT_BYTES * sum(self.payload_floats)
            return model.head(h).argmax(dim=-1)
        finally:
            model.train(was_training)


@torch.no_grad()
def centralised_q(model: GraphQNetwork, obs: Tensor, k: int) -> Tensor:
    """Q-values from the batched PyG forward on the whole k-NN graph (eval mode).

    Shapes:
        obs: (B, N, 6) -> (B, N, n_actions)
    """
    was_training = model.training
    model.eval()
    try:
        b, n, d = obs.shape
        edge_index = knn_edge_index(obs[..., :2], k)
        return model(obs.reshape(b * n, d), edge_index).view(b, n, -1)
    finally:
        model.train(was_training)


def centralised_actions(model: GraphQNetwork, obs: Tensor, k: int) -> Tensor:
    """Greedy actions from the batched PyG forward (ties to the lowest index).

    Shapes:
        obs: (B, N, 6) -> actions (B, N) int64
    """
    return centralised_q(model, obs, k).argmax(dim=-1)


class AuthorsGraphPolicy:
    """Greedy actions on the authors' test graph (``model.test_graph: authors``).

    The authors' code evaluated with a centrally built graph
    (:func:`swarmscale.policy.graph.authors_test_edge_index`: k nearest including
    self, every edge in both directions, plus ``(0, 0)``), whose edges repeat
    and whose in-degrees vary; the batched PyG forward on it is that
    protocol's execution. It is not Algorithm 2: an agent's neighbours
    include those that chose it, which it cannot sense alone. Ties between
    equal distances follow ``model.test_ties`` (``topk``: the authors' own
    ``torch.topk`` selection and edge order).

    Args:
        model: The trained network (used in eval mode; its mode is restored).
    """

    def __init__(self, model: GraphQNetwork):
        self.model = model

    @torch.no_grad()
    def act(self, obs: Tensor, k: int) -> Tensor:
        """Greedy actions of every agent.

        Shapes:
            obs: (B, N, n_obs) -> actions (B, N) int64
        """
        from swarmscale.policy.graph import authors_test_edge_index

        model = self.model
        was_training = model.training
        model.eval()
        try:
            b, n, d = obs.shape
            edge_index = authors_test_edge_index(obs[..., :2], k, ties=model.cfg.test_ties)
            return model(obs.reshape(b * n, d), edge_index).view(b, n, -1).argmax(dim=-1)
        finally:
            model.train(was_training)


def execution_policy(model: GraphQNetwork):
    """The evaluation policy of a trained network: Algorithm 2 or the authors' test graph."""
    if model.cfg.test_graph == "authors":
        return AuthorsGraphPolicy(model)
    return DecentralisedPolicy(model)
