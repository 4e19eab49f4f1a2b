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


def _gather_scalar(s: Tensor, nbr: Tensor) -> Tensor:
    """Per-node scalars of each agent's neighbours: (B, N), (B, N, kk) -> (B, N, kk)."""
    b, n, kk = nbr.shape
    return s.reshape(b * n).index_select(0, flat_neighbour_index(nbr)).view(b, n, kk)


def _sources(nbr: Tensor, self_loops: bool) -> Tensor:
    """Message sources of every agent: its neighbours, then itself with self-loops.

    Shapes:
        nbr: (B, N, kk) -> (B, N, S), S = kk + self_loops
    """
    if not self_loops:
        return nbr
    b, n, _ = nbr.shape
    own = torch.arange(n, device=nbr.device).view(1, n, 1).expand(b, n, 1)
    return torch.cat([nbr, own], dim=-1)


def _dense_positions(src: Tensor) -> Tensor:
    """Flat positions of the edges (i <- j) in per-swarm (N x N) weight matrices.

    Shapes:
        src: (B, N, S) -> (B * N * S,) into a (B * N * N) vector
    """
    b, n, s = src.shape
    rows = torch.arange(b * n, device=src.device).view(b, n, 1) * n
    return (rows + src).reshape(-1)


def _softmax(x: Tensor) -> Tensor:
    """Softmax over the last (short) axis; faster than ``torch.softmax`` for widths ~6 on CPU."""
    e = torch.exp(x - x.amax(dim=-1, keepdim=True))
    return e / e.sum(dim=-1, keepdim=True)


def _gat(conv: GATConv, h: Tensor, nbr: Tensor) -> Tensor:
    if conv.heads != 1 or conv.lin is None or conv.res is not None or conv.lin_edge is not None:
        raise NotImplementedError("dense GAT supports heads=1, shared lin, no residual/edge_dim")
    b, n, _ = h.shape
    z = conv.lin(h)  # (B, N, C)
    a_src = z @ conv.att_src.view(-1)  # (B, N)
    a_dst = z @ conv.att_dst.view(-1)  # (B, N)
    src = _sources(nbr, conv.add_self_loops)  # (B, N, S)
    logits = _gather_scalar(a_src, src) + a_dst.unsqueeze(-1)  # (B, N, S)
    alpha = _softmax(F.leaky_relu(logits, conv.negative_slope))
    alpha = F.dropout(alpha, p=conv.dropout, training=conv.training)
    # attention as one (N x N) weight matrix per swarm: out = A z (bmm, no per-edge copies)
    weights = torch.zeros(b * n * n, dtype=z.dtype, device=z.device)
    weights = weights.index_put((_dense_positions(src),), alpha.reshape(-1)).view(b, n, n)
    out = torch.bmm(weights, z)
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


_ACT_GRAD = {
    # derivative of the activation written in terms of its output y
    "ReLU": torch.sign,  # y >= 0: sign(y) is 1 where y > 0, else 0
    "Tanh": lambda y: 1.0 - y * y,
    "ELU": lambda y: torch.where(y > 0, torch.ones_like(y), y + 1.0),
}


class GATTDStep:
    """Hand-derived forward + backward of the TD loss of a GAT graph Q-network.

    The same maths as ``td_loss(dense_q(model, obs, nbr), actions, y).backward()``
    (``tests/test_dense.py`` checks loss and every gradient against autograd),
    written as ~60 plain tensor ops without the autograd graph: at the paper's
    sizes (32 x 10 agents, d = 32) the learning step is dominated by per-op
    overhead, and this halves it. Supports ``GATConv(heads=1)`` layers (any
    K, with or without self-loops), relu/tanh/elu, dropout, any MLP head.

    Args:
        model: A :class:`~swarmscale.model.GraphQNetwork` with aggregator ``gat``.
    """

    def __init__(self, model: torch.nn.Module):
        if not self.supports(model):
            raise ValueError("GATTDStep: needs a GAT graph Q-network with heads=1")
        self.model = model
        self.act_name = type(model.act).__name__
        self.act_grad = _ACT_GRAD[self.act_name]
        self.convs = list(model.convs)
        self.linears = [m for m in model.head if isinstance(m, torch.nn.Linear)]
        self.params = [p for p in model.parameters()]
        slot = {id(p): i for i, p in enumerate(self.params)}
        # parameter positions per layer (plain ints: no id() lookups in compiled code)
        self._conv_slots = [
            (slot[id(c.lin.weight)], slot[id(c.att_src)], slot[id(c.att_dst)], slot[id(c.bias)])
            for c in self.convs
        ]
        self._lin_slots = [(slot[id(lin.weight)], slot[id(lin.bias)]) for lin in self.linears]

    @staticmethod
    def supports(model: torch.nn.Module) -> bool:
        """Whether ``model`` is a GAT network this class can differentiate."""
        convs = getattr(model, "convs", None)
        if not convs or not all(isinstance(c, GATConv) for c in convs):
            return False
        if type(getattr(model, "act", None)).__name__ not in _ACT_GRAD:
            return False
        ok_head = all(isinstance(m, torch.nn.Linear | torch.nn.ReLU) for m in model.head)
        return ok_head and all(
            c.heads == 1 and c.lin is not None and c.res is None and c.lin_edge is None
            and c.bias is not None and c.dropout == 0.0 for c in convs
        )

    def indices(self, nbr: Tensor) -> list[tuple[Tensor, Tensor]]:
        """Gather/scatter indices of a block of batches, computed once.

        Shapes:
            nbr: (count, B, N, kk) -> count x (index (B*N*S,), positions (B*N*S,))
        """
        c, b, n, kk = nbr.shape
        src = _sources(nbr.reshape(c * b, n, kk), self.convs[0].add_self_loops)
        src = src.view(c, b, n, -1)
        node = (torch.arange(b) * n).view(1, b, 1, 1)
        gidx = (src + node).reshape(c, -1)
        rows = (torch.arange(b * n) * n).view(1, b, n, 1)
        pos = (rows + src).reshape(c, -1)
        return list(zip(gidx.unbind(0), pos.unbind(0), strict=True))

    @torch.no_grad()
    def __call__(
        self, obs: Tensor, nbr: Tensor, actions: Tensor, target: Tensor,
        masks: list[Tensor] | None = None, index: tuple[Tensor, Tensor] | None = None,
    ) -> Tensor:
        """Compute the loss and write every parameter's gradient into ``p.grad``.

        Dropout follows ``model.training`` (masks drawn from the global RNG
        unless given).

        Args:
            obs: Observations.
            nbr: Neighbour indices within each swarm.
            actions: Taken actions.
            target: TD targets y.
            masks: Optional dropout masks (already scaled by 1 / (1 - p)), one
                per layer, shape (B * N, hidden).
            index: Optional precomputed ``indices(...)`` entry of this batch.

        Shapes:
            obs: (B, N, n_obs); nbr: (B, N, kk); actions: (B, N); target: (B, N) -> ()
        """
        model = self.model
        b, n, _ = obs.shape
        p_drop = model.dropout.p if model.training else 0.0
        if p_drop > 0 and masks is None:
            masks = [
                (torch.rand(b * n, conv.out_channels) >= p_drop).to(obs.dtype).div_(1 - p_drop)
                for conv in self.convs
            ]
        if p_drop == 0:
            masks = None
        if index is None:
            src = _sources(nbr, self.convs[0].add_self_loops)
            index = (flat_neighbour_index(src), _dense_positions(src))
        loss, new = self._grads(self.params, obs, index, actions, target, masks)
        if all(p.grad is not None for p in self.params):
            torch._foreach_copy_([p.grad for p in self.params], new)
        else:
            for p, g in zip(self.params, new, strict=True):
                p.grad = g.clone()
        return loss

    def _grads(
        self, params: list[Tensor], obs: Tensor, index: tuple[Tensor, Tensor], actions: Tensor,
        target: Tensor, masks: list[Tensor] | None,
    ) -> tuple[Tensor, list[Tensor]]:
        """Loss and gradients in parameter order (pure tensor code, compilable).

        Every weight is read from ``params`` (the model's parameters in
        ``model.parameters()`` order, or views of one flat vector), never from
        the modules, so a compiled caller can pass the weights as inputs.
        """
        b, n, _ = obs.shape
        m = b * n
        q, saved, head_in = self._forward(params, obs, index, masks)
        act_flat = actions.reshape(m, 1)
        diff = q.gather(1, act_flat).squeeze(1) - target.reshape(m)
        loss = (diff * diff).mean()
        # ---- backward
        grads: dict[int, Tensor] = {}
        n_lin = len(self._lin_slots)
        dq = torch.zeros_like(q).scatter_(1, act_flat, (diff * (2.0 / m)).unsqueeze(1))
        dx = dq
        for i in range(n_lin - 1, -1, -1):
            i_w, i_b = self._lin_slots[i]
            xin = head_in[i]
            grads[i_w] = dx.t() @ xin
            grads[i_b] = dx.sum(0)
            dx = dx @ params[i_w]
            if i > 0:
                dx = dx * torch.sign(xin)  # relu output: 1 where > 0, else 0
        dh = dx
        for li in range(len(self.convs) - 1, -1, -1):
            conv = self.convs[li]
            i_w, i_src, i_dst, i_b = self._conv_slots[li]
            h, z, att, gidx, pos, wmat, e, alpha, y_act, mask = saved[li]
            if mask is not None:
                dh = dh * mask
            d_out = dh * self.act_grad(y_act)  # (M, C)
            grads[i_b] = d_out.sum(0)
            d_out_b = d_out.view(b, n, -1)
            d_w = torch.bmm(d_out_b, z.view(b, n, -1).transpose(1, 2))  # (B, N, N)
            d_alpha = d_w.view(-1).index_select(0, pos).view(m, -1)  # (M, S)
            d_z = torch.bmm(wmat.transpose(1, 2), d_out_b).view(m, -1)  # (M, C)
            d_el = alpha * (d_alpha - (alpha * d_alpha).sum(-1, keepdim=True))
            d_e = torch.where(e > 0, d_el, d_el * conv.negative_slope)
            d_ad = d_e.sum(-1)
            d_as = torch.zeros(m, dtype=z.dtype, device=z.device)
            d_as = d_as.index_add_(0, gidx, d_e.reshape(-1))
            d_a = torch.stack([d_as, d_ad], dim=1)  # (M, 2)
            d_z = torch.addmm(d_z, d_a, att.t())
            g_att = z.t() @ d_a  # (C, 2)
            grads[i_src] = g_att[:, 0].reshape(params[i_src].shape)
            grads[i_dst] = g_att[:, 1].reshape(params[i_dst].shape)
            grads[i_w] = d_z.t() @ h
            if li > 0:
                dh = d_z @ params[i_w]
        return loss, [grads[i] for i in range(len(self.params))]

    def q_values(self, params: list[Tensor], obs: Tensor, index: tuple[Tensor, Tensor]) -> Tensor:
        """Q-values without dropout (acting, targets), weights read from ``params``.

        ``params`` may be another network's parameters of the same architecture
        (the target network), in ``parameters()`` order.

        Shapes:
            obs: (B, N, n_obs); index: as :meth:`indices` for (B, N) -> (B, N, n_actions)
        """
        b, n, _ = obs.shape
        q, _, _ = self._forward(params, obs, index, None)
        return q.view(b, n, -1)

    def _forward(
        self, params: list[Tensor], obs: Tensor, index: tuple[Tensor, Tensor],
        masks: list[Tensor] | None,
    ) -> tuple[Tensor, list[tuple], list[Tensor]]:
        """Forward pass, keeping what the backward needs.

        Returns:
            (q (M, A), per-layer saved tensors, inputs of the head's linears)
        """
        model = self.model
        b, n, _ = obs.shape
        m = b * n
        h = obs.reshape(m, -1)
        saved = []
        gidx, pos = index  # (M * S): sources in the flat node axis / in (B * N * N)
        s_ = gidx.shape[0] // m
        for li, conv in enumerate(self.convs):
            i_w, i_src, i_dst, i_b = self._conv_slots[li]
            w = params[i_w]
            att = torch.stack([params[i_src].view(-1), params[i_dst].view(-1)], dim=1)  # (C, 2)
            z = h @ w.t()  # (M, C)
            a = z @ att  # (M, 2)
            e = a[:, 0].index_select(0, gidx).view(m, s_) + a[:, 1].unsqueeze(1)
            alpha = _softmax(F.leaky_relu(e, conv.negative_slope))  # (M, S)
            wmat = torch.zeros(b * n * n, dtype=z.dtype, device=z.device)
            wmat.index_put_((pos,), alpha.reshape(-1))
            wmat = wmat.view(b, n, n)
            out = torch.bmm(wmat, z.view(b, n, -1)).view(m, -1) + params[i_b]
            y_act = model.act(out)
            if masks is not None:
                mask = masks[li]
                h_next = y_act * mask
            else:
                mask = None
                h_next = y_act
            saved.append((h, z, att, gidx, pos, wmat, e, alpha, y_act, mask))
            h = h_next
        head_in = [h]
        x = h
        for i, (i_w, i_b) in enumerate(self._lin_slots):
            x = torch.addmm(params[i_b], x, params[i_w].t())
            if i < len(self.linears) - 1:
                x = torch.relu(x)
                head_in.append(x)
        return x, saved, head_in  # x: q (M, A)
