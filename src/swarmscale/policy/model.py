"""The graph Q-network of DGQL (Section 4): K message-passing layers + an MLP head.

The message-passing layers are PyTorch Geometric's own, chosen by name
through :data:`CONV_REGISTRY`; the head maps every agent's final embedding to
9 Q-values. All agents share the parameters, and nothing depends on the swarm
size, so the same weights run on any N (the zero-shot contract).

================  =========================================================
``aggregator``    layer (PyG)
================  =========================================================
``gat``           ``GATConv(heads=1, add_self_loops=self_loops)`` (paper)
``gcn``           ``GCNConv(add_self_loops=self_loops)``
``sage``          ``SAGEConv(aggr="max", project=True)``: GraphSAGE's pooling
                  aggregator, ``W1 x_i + W2 max_j relu(P x_j + c)``
                  (GraphSAGE-mean would equal ``mean``, i.e. GraphConv(mean))
``mean|max|sum``  ``GraphConv(aggr=...)``: ``W1 x_i + W2 AGG_j x_j``
``none``          ``Linear``: no communication (the ``mlp`` ablation)
================  =========================================================
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from torch import Tensor, nn
from torch_geometric.nn import GATConv, GCNConv, GraphConv, SAGEConv

from swarmscale.config import ModelConfig


def _gat(cin: int, cout: int, cfg: ModelConfig) -> nn.Module:
    return GATConv(cin, cout, heads=1, add_self_loops=cfg.self_loops)


def _gcn(cin: int, cout: int, cfg: ModelConfig) -> nn.Module:
    return GCNConv(cin, cout, add_self_loops=cfg.self_loops)


def _sage(cin: int, cout: int, cfg: ModelConfig) -> nn.Module:
    # the pooling aggregator: SAGEConv(aggr="mean") is the same function as GraphConv(mean)
    return SAGEConv(cin, cout, aggr="max", project=True)


def _graph(aggr: str) -> Callable[[int, int, ModelConfig], nn.Module]:
    def make(cin: int, cout: int, cfg: ModelConfig) -> nn.Module:
        return GraphConv(cin, cout, aggr="add" if aggr == "sum" else aggr)

    return make


CONV_REGISTRY: dict[str, Callable[[int, int, ModelConfig], nn.Module]] = {
    "gat": _gat,
    "gcn": _gcn,
    "sage": _sage,
    "mean": _graph("mean"),
    "max": _graph("max"),
    "sum": _graph("sum"),
    "none": lambda cin, cout, cfg: nn.Linear(cin, cout),
}
"""Aggregator name -> factory ``(in_channels, out_channels, cfg) -> layer``."""

ACTIVATIONS: dict[str, Callable[[], nn.Module]] = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU}
"""Activation name -> module class."""


class GraphQNetwork(nn.Module):
    """Shared-parameter graph Q-network: ``Q(o, G)_i[a]`` for every agent i.

    Args:
        cfg: Architecture (aggregator, widths, K, dropout).

    Shapes:
        x: (num_nodes, n_obs); edge_index: (2, num_edges) -> q: (num_nodes, n_actions)
    """

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        self.communicates = cfg.aggregator != "none"
        make = CONV_REGISTRY[cfg.aggregator]
        widths = [cfg.n_obs] + [cfg.hidden] * cfg.layers
        pairs = zip(widths[:-1], widths[1:], strict=True)
        self.convs = nn.ModuleList(make(a, b, cfg) for a, b in pairs)
        self.act = ACTIVATIONS[cfg.activation]()
        self.dropout = nn.Dropout(cfg.dropout)
        head: list[nn.Module] = []
        width = cfg.hidden
        for _ in range(cfg.head_layers):
            head += [nn.Linear(width, cfg.head_hidden), nn.ReLU()]
            width = cfg.head_hidden
        head.append(nn.Linear(width, cfg.n_actions))
        self.head = nn.Sequential(*head)

    def layer(
        self, index: int, h: Tensor, edge_index: Tensor, mask: Tensor | None = None
    ) -> Tensor:
        """One message-passing round: conv, activation, dropout.

        Args:
            index: Layer index.
            h: Node embeddings.
            edge_index: Edges (ignored without communication).
            mask: Explicit dropout mask (scaled by 1 / (1 - p)); None applies
                ``self.dropout`` (identity in eval mode).

        Shapes:
            h: (num_nodes, width_in); edge_index: (2, num_edges); mask: (num_nodes, hidden)
            -> (num_nodes, hidden)
        """
        conv = self.convs[index]
        out = self.act(conv(h) if not self.communicates else conv(h, edge_index))
        return self.dropout(out) if mask is None else out * mask

    def embed(self, x: Tensor, edge_index: Tensor, masks: Sequence[Tensor] | None = None) -> Tensor:
        """Final embeddings h^(K) after K message-passing rounds.

        Shapes:
            x: (num_nodes, n_obs); edge_index: (2, num_edges) -> (num_nodes, hidden)
        """
        h = x
        for i in range(len(self.convs)):
            h = self.layer(i, h, edge_index, None if masks is None else masks[i])
        return h

    def forward(
        self, x: Tensor, edge_index: Tensor, masks: Sequence[Tensor] | None = None
    ) -> Tensor:
        """Q-values of every agent (centralised, batched forward pass).

        Args:
            x: Node observations.
            edge_index: Edges ``[source, target]``.
            masks: Explicit dropout masks, one per layer (see :meth:`layer`).

        Shapes:
            x: (num_nodes, n_obs); edge_index: (2, num_edges) -> (num_nodes, n_actions)
        """
        return self.head(self.embed(x, edge_index, masks))
