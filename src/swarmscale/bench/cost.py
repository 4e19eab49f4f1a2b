"""Cost-scaling microbenchmarks of the graph Q-network (paper Section 4.3, Fig. 1).

Section 4.3 states that one forward pass of a K-layer message-passing GNN of
width d on a graph with |V| nodes and |E| edges costs ``O(K (|V| d^2 + |E| d))``,
that a k-NN graph has ``|E| = k N`` edges, and that decentralised execution
costs each agent ``K k`` messages of d floats per environment step,
independently of the swarm size N. This module measures that claim.

What is timed (``method`` column; ``path`` is centralised or decentralised):

============  ===============  ===============================================
path          method           one timed call
============  ===============  ===============================================
centralised   ``batched``      ``GraphQNetwork.forward(x, edge_index)`` on the
                               whole swarm's k-NN graph (PyG layers)
decentralised ``swarm``        :meth:`swarmscale.policy.execute.DecentralisedPolicy.act`
                               on the whole swarm (every agent's ego-graph,
                               vectorised), **sensing excluded**: the policy's
                               neighbour search is replaced by the prebuilt
                               neighbour lists for the timing
decentralised ``act``          the same call end to end, the policy's own
                               neighbour search (O(N^2) ``cdist``) included;
                               only at ``bench.decentralised_n``
decentralised ``ego``          one agent's Algorithm 2 step: receive its kk
                               neighbours' ``h^(k-1)`` (a gather from the
                               swarm's embeddings, standing for the radio), K
                               ego-graph rounds (the policy's own per-round
                               update on a single ego-graph), head, argmax;
                               the call cycles over up to
                               ``bench.max_agents_timed`` sampled agents
decentralised ``ego_batch``    the same step for ``bench.batch_agents`` agents
                               drawn with replacement (the same count for
                               every N), vectorised as independent
                               ego-graphs: the per-call overhead is amortised,
                               so its per-agent time shows whether the
                               per-agent arithmetic and memory traffic grow
                               with N
============  ===============  ===============================================

``median_s`` and ``iqr_s`` are per timed call; ``per_agent_s = median_s /
agents_timed`` (``agents_timed`` = N for whole-swarm calls, 1 for ``ego``,
``batch_agents`` for ``ego_batch``). On cpu the thread's CPU time is measured
too (``cpu_median_s``): on a machine shared with other jobs it excludes the
time the benchmark is descheduled.
``theory_cost = K (|V| d^2 + |E| d)`` with |V|, |E| the agents updated and
edges used by the timed call (``ego``: 1 and kk; ``ego_batch``: batch_agents
and batch_agents kk). The fit ``median_s = a theory_cost + b`` is ordinary
least squares on the raw times, per (path, method, device), so the largest
calls dominate it (:mod:`swarmscale.bench.cost_fit`, whose :func:`summarise
<swarmscale.bench.cost_fit.summarise>` adds per-axis R^2, local exponents and
a two-constant fit that separate the terms).

Grid: one-factor-at-a-time sweeps around a base point (``sweep`` column:
n, d, k, K). The base point is the study's model (paper: d = 32, k = 5,
K = 1) at ``bench.base_n_agents`` agents. A configuration shared by several
sweeps (the base point) is measured once and appears once per sweep; the
theory fit uses each configuration once. With ``tie_head_width`` the MLP
head's hidden width follows d (the paper ties both at 32), so that "width d"
means the whole network's width; the first layer reads the 6 raw
observation floats (``h^(0) = o``), so with K = 1 the d^2 term comes from
the head.

Benchmark graph: agents uniformly at random in a square, k-NN by scipy's
KD-tree (the same graph as :func:`swarmscale.policy.graph.knn_edge_index` up to
distance ties; that function's ``cdist`` is O(N^2) in time and memory and
cannot build N = 100 000). Graph construction is timed only in ``act``.

Communication per agent per step: the formula columns (``messages_per_agent
= K kk``, ``bytes_per_agent = K kk d * 4``, Section 4.3) and the counters of
:class:`~swarmscale.policy.execute.DecentralisedPolicy` after a ``swarm`` call
(``messages_counted``, ``bytes_counted``). They differ by design in the
payload: round 1 sends the raw observation (6 floats, not d) and GCN adds the
sender's degree (one float), see :func:`counted_bytes_formula`.

Timing (:mod:`swarmscale.bench.timing`): every case is prepared and warmed
up (``warmup`` untimed calls), then the whole grid is measured in ``rounds``
interleaved rounds, so that a burst of load from other jobs spreads over the
grid instead of biasing one point. Median and interquartile range over the
pooled blocks, under :func:`torch.inference_mode`, with ``threads`` torch
threads (the rule's ``threads``), on CPU and on CUDA when available and
listed in ``bench.devices``.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import logging
from collections.abc import Callable, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np
import pandas as pd
import torch
from torch import Tensor

from swarmscale.bench.cost_fit import add_fit, format_summary, full_summary
from swarmscale.bench.timing import Case, machine_description, versions
from swarmscale.config import BenchConfig, ModelConfig
from swarmscale.policy.graph import neighbours_to_edge_index
from swarmscale.policy.model import GraphQNetwork

log = logging.getLogger(__name__)

FLOAT_BYTES = 4
"""Bytes per transmitted float (float32)."""

SWEEPS = ("n", "d", "k", "K")
"""Sweep axes: swarm size N, width d, neighbours k, layers K."""

COLUMNS: dict[str, str] = {
    "path": "centralised (batched PyG forward) or decentralised (Algorithm 2)",
    "method": "batched | swarm (sensing excluded) | act (sensing included) | ego (one agent) | "
              "ego_batch (batch_agents agents' ego steps at once)",
    "device": "cpu or cuda",
    "n_agents": "swarm size N (agents)",
    "hidden": "message-passing width d (and head width when tie_head_width)",
    "k": "requested neighbours per agent; the graph uses kk = min(k, N - 1)",
    "layers": "message-passing layers / communication rounds K",
    "aggregator": "message-passing layer (gat = paper)",
    "sweep": "axis this row belongs to: n | d | k | K",
    "median_s": "median wall time of one timed call (s)",
    "iqr_s": "interquartile range of the per-call times (s)",
    "min_s": "fastest measured block's per-call wall time (s)",
    "cpu_median_s": "median per-call CPU time of the calling thread (s; NaN on cuda)",
    "cpu_iqr_s": "interquartile range of the per-call CPU times (s)",
    "n_repeats": "measured blocks behind median_s and iqr_s (pooled over rounds)",
    "per_agent_s": "median_s / agents_timed (s per agent)",
    "agents_timed": "agents one timed call computes (N; 1 for ego; batch_agents for ego_batch)",
    "agents_sampled": "distinct agents drawn (ego: cycled over; ego_batch: at most N; else N)",
    "n_edges": "edges used by one timed call (agents_timed * kk)",
    "theory_cost": "K (|V| d^2 + |E| d) of the timed call (multiply-adds, up to a constant)",
    "messages_per_agent": "formula K kk (messages received per agent per step)",
    "bytes_per_agent": "formula K kk d * 4 (payload bytes per agent per step)",
    "messages_counted": "DecentralisedPolicy.messages_per_agent after the swarm call",
    "bytes_counted": "DecentralisedPolicy.bytes_per_agent after the swarm call",
    "fit_a": "slope a of median_s = a theory_cost + b over this (path, method, device)",
    "fit_b": "intercept b of that fit (s), the fixed per-call cost",
    "fit_r2": "R^2 of that fit",
    "residual": "median_s - (fit_a theory_cost + fit_b) (s)",
    "residual_rel": "residual / median_s",
    "threads": "torch intra-op threads",
    "machine": "platform, processor, cpu count (and GPU name on cuda)",
    "torch_version": "torch.__version__",
    "pyg_version": "torch_geometric.__version__",
}
"""Every column of ``results/bench/cost.parquet`` with its meaning and unit."""


@dataclass(frozen=True)
class GridPoint:
    """One configuration of the grid and the sweep it belongs to."""

    sweep: str
    """Axis: n, d, k or K."""
    n_agents: int
    """Swarm size N."""
    hidden: int
    """Width d."""
    k: int
    """Requested neighbours per agent."""
    layers: int
    """Layers K."""

    @property
    def key(self) -> tuple[int, int, int, int]:
        """The configuration without its sweep label."""
        return (self.n_agents, self.hidden, self.k, self.layers)


def grid(bench: BenchConfig, model: ModelConfig) -> list[GridPoint]:
    """One-factor-at-a-time sweeps around the base point (N0, d0, k0, K0).

    The base point is ``(bench.base_n_agents, model.hidden, model.k, model.layers)``.
    """
    n0, d0, k0, l0 = bench.base_n_agents, model.hidden, model.k, model.layers
    points = [GridPoint("n", int(n), d0, k0, l0) for n in bench.n_agents]
    points += [GridPoint("d", n0, int(d), k0, l0) for d in bench.hidden]
    points += [GridPoint("k", n0, d0, int(k), l0) for k in bench.k]
    points += [GridPoint("K", n0, d0, k0, int(layers)) for layers in bench.layers]
    return points


def theory_cost(n_nodes: int, n_edges: int, hidden: int, layers: int) -> float:
    """Section 4.3's forward cost ``K (|V| d^2 + |E| d)`` (without its constant).

    Args:
        n_nodes: Nodes |V| whose embeddings are updated.
        n_edges: Edges |E| that carry a message.
        hidden: Width d.
        layers: Layers K.

    """
    return float(layers) * (float(n_nodes) * hidden**2 + float(n_edges) * hidden)


def message_formula(k: int, hidden: int, layers: int) -> tuple[int, int]:
    """Section 4.3's communication per agent per step: ``(K k, K k d * 4)``.

    Args:
        k: Neighbours per agent (kk = min(k, N - 1) in a swarm of N).
        hidden: Message width d (floats).
        layers: Rounds K.

    Returns:
        (messages received, payload bytes received) per agent per step.

    """
    return layers * k, layers * k * hidden * FLOAT_BYTES


def counted_bytes_formula(k: int, hidden: int, layers: int, n_obs: int = 6,
                          aggregator: str = "gat") -> int:
    """Payload bytes that :class:`~swarmscale.policy.execute.DecentralisedPolicy` actually sends.

    Round 1 carries ``h^(0) = o`` (``n_obs`` floats), rounds 2..K carry d floats,
    and GCN adds the sender's degree (one float) to every message; ``none`` sends
    nothing.
    """
    if aggregator == "none":
        return 0
    extra = 1 if aggregator == "gcn" else 0
    floats = [n_obs] + [hidden] * (layers - 1)
    return k * FLOAT_BYTES * sum(f + extra for f in floats)


def benchmark_graph(n: int, k: int, seed: int) -> tuple[Tensor, Tensor]:
    """Random positions in a square and their k-NN neighbour lists (scipy KD-tree).

    Positions have the start grid's density (0.15 m spacing). Neighbours are
    each agent's kk = min(k, N - 1) nearest others, nearest first.

    Shapes:
        output: pos (N, 2) float32; nbr (N, kk) int64
    """
    from scipy.spatial import cKDTree

    kk = min(k, n - 1)
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 0.15 * np.sqrt(n), size=(n, 2))
    _, idx = cKDTree(pos).query(pos, k=kk + 1)
    idx = np.asarray(idx).reshape(n, kk + 1)
    # Drop the agent itself: move it last (stable), keep the first kk (robust to duplicates).
    is_self = idx == np.arange(n)[:, None]
    order = np.argsort(is_self, axis=1, kind="stable")
    nbr = np.take_along_axis(idx, order, axis=1)[:, :kk].astype(np.int64)
    return torch.as_tensor(pos, dtype=torch.float32), torch.as_tensor(nbr)


def _bench_model(model: ModelConfig, point: GridPoint, tie_head: bool) -> ModelConfig:
    return dataclasses.replace(
        model, hidden=point.hidden, k=point.k, layers=point.layers,
        head_hidden=point.hidden if tie_head else model.head_hidden,
    )


def _layer_inputs(net: GraphQNetwork, x: Tensor, edge_index: Tensor) -> list[Tensor]:
    """Every agent's h^(l) for l = 0..K-1: the messages of round l + 1.

    Shapes:
        x: (N, n_obs) -> list of K tensors (N, width_l)
    """
    hs = [x]
    for index in range(len(net.convs) - 1):
        hs.append(net.layer(index, hs[-1], edge_index))
    return hs


def ego_step_fn(policy: Any, hs: list[Tensor], nbr: Tensor, agents: Sequence[int]
                ) -> Callable[[], Tensor]:
    """Build a callable that runs one agent's Algorithm 2 step, cycling over ``agents``.

    Each call takes the next agent i, receives its neighbours' ``h^(l)`` from
    ``hs`` (the radio), runs the policy's per-round ego-graph update on the
    single ego-graph ``{i} U N(i)`` for l = 1..K, the head, and the argmax.

    Shapes:
        hs: K tensors (N, width_l); nbr: (N, kk) -> each call returns (1, 1) int64
    """
    from torch_geometric.nn import GCNConv

    net = policy.model
    kk = nbr.shape[1]
    order = itertools.cycle([int(a) for a in agents])
    gcn = [isinstance(conv, GCNConv) for conv in net.convs]
    degs = [
        torch.full((1, 1, kk), float(kk + int(conv.add_self_loops)), device=nbr.device)
        if g else None for conv, g in zip(net.convs, gcn, strict=True)
    ]

    def step() -> Tensor:
        i = next(order)
        h = hs[0][i].view(1, 1, -1)
        for index in range(len(net.convs)):
            if net.communicates:
                recv = hs[index][nbr[i]].view(1, 1, kk, -1)  # h_j^(l) received from j in N(i)
                h = policy._ego_round(index, h, recv, degs[index])
            else:
                h = net.layer(index, h.view(1, -1), None).view(1, 1, -1)
        return net.head(h).argmax(dim=-1)

    return step


def ego_batch_fn(policy: Any, hs: list[Tensor], nbr: Tensor, agents: Tensor
                 ) -> Callable[[], Tensor]:
    """Build a callable that runs the Algorithm 2 steps of ``M`` agents at once (vectorised).

    The same per-agent computation as :func:`ego_step_fn` (receive from the
    swarm's embeddings, K ego-graph rounds, head, argmax) for M agents drawn
    from a swarm of N, batched as M independent ego-graphs so that the fixed
    per-call overhead is amortised: its per-agent time shows whether the
    per-agent *arithmetic and memory traffic* depend on N.

    Shapes:
        hs: K tensors (N, width_l); nbr: (N, kk); agents: (M,) -> each call returns (1, M)
    """
    from torch_geometric.nn import GCNConv

    net = policy.model
    m, kk = agents.numel(), nbr.shape[1]
    senders = nbr[agents]  # (M, kk): who sends to each of the M agents
    degs = [
        torch.full((1, m, kk), float(kk + int(conv.add_self_loops)), device=nbr.device)
        if isinstance(conv, GCNConv) else None for conv in net.convs
    ]

    def step() -> Tensor:
        h = hs[0][agents].unsqueeze(0)  # (1, M, n_obs)
        for index in range(len(net.convs)):
            if net.communicates:
                recv = hs[index][senders].unsqueeze(0)  # (1, M, kk, width): the radio
                h = policy._ego_round(index, h, recv, degs[index])
            else:
                h = net.layer(index, h.view(m, -1), None).view(1, m, -1)
        return net.head(h).argmax(dim=-1)

    return step


def run_cost_bench(bench: BenchConfig, model: ModelConfig, threads: int = 1) -> pd.DataFrame:
    """Time every grid point on every available device; fit the theory per method.

    Every (configuration, device, method) is prepared once and warmed up, then
    measured in ``bench.rounds`` interleaved rounds over the whole grid; the
    per-call times of all rounds are pooled into the median and IQR.

    Args:
        bench: Grid and timing protocol.
        model: The base network (aggregator, head, activation, self-loops; its
            hidden, k and layers are the base point of the sweeps).
        threads: Torch intra-op threads for the measurements.

    Returns:
        One row per (grid point, device, method), the columns of :data:`COLUMNS`.

    """
    torch.set_num_threads(threads)
    try:
        from swarmscale.policy.execute import DecentralisedPolicy
    except ImportError:  # pragma: no cover - execute.py is part of the package
        DecentralisedPolicy = None
        log.warning("swarmscale.policy.execute is missing: decentralised path skipped")
    devices = [d for d in bench.devices if d == "cpu" or torch.cuda.is_available()]
    skipped = sorted(set(bench.devices) - set(devices))
    if skipped:
        log.info("devices %s not available: skipped", skipped)
    torch_version, pyg_version = versions()
    points = grid(bench, model)
    sensing = _Sensing()
    prepared: list[tuple[dict[str, Any], Case]] = []
    rows: list[dict[str, Any]] = []
    with torch.inference_mode(), sensing.patched():
        for device in devices:
            machine = machine_description(device)
            cases: dict[tuple[int, int, int, int], list[tuple[dict[str, Any], Case]]] = {}
            for point in points:
                if point.key not in cases:
                    cases[point.key] = _prepare_point(
                        point, bench, model, device, DecentralisedPolicy, sensing
                    )
                    prepared += cases[point.key]
                for rec, case in cases[point.key]:
                    rows.append({
                        **rec, "sweep": point.sweep, "threads": threads, "machine": machine,
                        "torch_version": torch_version, "pyg_version": pyg_version,
                        "_case": case,
                    })
        for _, case in prepared:
            case.warm(bench.warmup, bench.min_run_time)
        per_round = -(-bench.min_repeats // bench.rounds)
        for index in range(bench.rounds):
            for _, case in prepared:
                case.measure_round(min_run_time=bench.min_run_time,
                                   max_run_time=bench.max_run_time / bench.rounds,
                                   calls=bench.min_repeats, per_round=per_round,
                                   threads=threads)
            log.info("round %d/%d done (%d cases)", index + 1, bench.rounds, len(prepared))
    timings = {id(case): case.timing() for _, case in prepared}
    for row in rows:
        case = row.pop("_case")
        t = timings[id(case)]
        row.update({
            "median_s": t.median_s, "iqr_s": t.iqr_s, "min_s": t.min_s,
            "cpu_median_s": t.cpu_median_s, "cpu_iqr_s": t.cpu_iqr_s,
            "n_repeats": t.n_repeats, "per_agent_s": t.median_s / row["agents_timed"],
        })
    for rec, case in prepared:
        if rec["method"] == "batched":
            log.info("%s: %.3g s", case.label, timings[id(case)].median_s)
    df = add_fit(pd.DataFrame(rows))
    return df[list(COLUMNS)]


class _Sensing:
    """The policy's neighbour search, replaceable by prebuilt lists per call.

    While :meth:`patched` is active, ``swarmscale.policy.execute.knn_neighbours``
    returns ``self.nbr`` when it is set (sensing not timed: ``swarm``) and runs
    the real search otherwise (``act``).
    """

    def __init__(self) -> None:
        self.nbr: Tensor | None = None

    @contextmanager
    def patched(self):
        """Patch the policy module's neighbour search for the duration."""
        from swarmscale.policy import execute

        real = execute.knn_neighbours

        def lookup(pos: Tensor, k: int) -> Tensor:
            if self.nbr is None:
                return real(pos, k)
            if pos.shape[:2] != self.nbr.shape[:2]:
                raise RuntimeError("bench: presensed neighbours do not match the observations")
            return self.nbr

        with mock.patch.object(execute, "knn_neighbours", lookup):
            yield self


def _prepare_point(point: GridPoint, bench: BenchConfig, model: ModelConfig, device: str,
                   policy_cls: Any, sensing: _Sensing) -> list[tuple[dict[str, Any], Case]]:
    """Build one configuration's network, graph and inputs, and one case per method."""
    cfg = _bench_model(model, point, bench.tie_head_width)
    n = point.n_agents
    torch.manual_seed(bench.seed)
    net = GraphQNetwork(cfg).to(device).eval()
    pos, nbr = benchmark_graph(n, point.k, bench.seed)
    kk = nbr.shape[1]
    gen = torch.Generator().manual_seed(bench.seed)
    obs = torch.randn(1, n, cfg.n_obs, generator=gen)
    obs[0, :, :2] = pos
    obs, nbr = obs.to(device), nbr.to(device)
    x = obs[0]
    nbr_b = nbr.unsqueeze(0)
    edge_index = neighbours_to_edge_index(nbr_b)
    messages, payload = message_formula(kk, cfg.hidden, cfg.layers)
    if not net.communicates:
        messages, payload = 0, 0
    base = {
        "device": device, "n_agents": n, "hidden": cfg.hidden, "k": point.k,
        "layers": cfg.layers, "aggregator": cfg.aggregator,
        "messages_per_agent": messages, "bytes_per_agent": payload,
        "messages_counted": pd.NA, "bytes_counted": pd.NA,
    }
    label = f"N={n} d={cfg.hidden} k={point.k} K={cfg.layers} {device}"

    def record(path: str, method: str, agents: int, sampled: int) -> dict[str, Any]:
        edges = agents * kk
        return {
            **base, "path": path, "method": method, "agents_timed": agents,
            "agents_sampled": sampled, "n_edges": edges,
            "theory_cost": theory_cost(agents, edges, cfg.hidden, cfg.layers),
        }

    out = [(record("centralised", "batched", n, n),
            Case(lambda: net(x, edge_index), device, f"batched {label}"))]
    if policy_cls is None:
        return out
    policy = policy_cls(net)

    def swarm() -> Tensor:
        sensing.nbr = nbr_b
        try:
            return policy.act(obs, point.k)
        finally:
            sensing.nbr = None

    swarm()  # fills the policy's message counters
    counted = {"messages_counted": int(policy.messages_per_agent),
               "bytes_counted": int(policy.bytes_per_agent)}
    base.update(counted)
    out[0][0].update(counted)
    out.append((record("decentralised", "swarm", n, n), Case(swarm, device, f"swarm {label}")))
    if n in bench.decentralised_n:
        out.append((record("decentralised", "act", n, n),
                    Case(lambda: policy.act(obs, point.k), device, f"act {label}")))
    rng = np.random.default_rng(bench.seed)
    sampled = min(n, bench.max_agents_timed)
    agents = rng.choice(n, size=sampled, replace=False)
    hs = _layer_inputs(net, x, edge_index)
    step = ego_step_fn(policy, hs, nbr, agents)
    out.append((record("decentralised", "ego", 1, sampled), Case(step, device, f"ego {label}")))
    many = torch.as_tensor(rng.integers(0, n, size=bench.batch_agents), device=nbr.device)
    batch = ego_batch_fn(policy, hs, nbr, many)
    distinct = int(torch.unique(many).numel())
    out.append((record("decentralised", "ego_batch", bench.batch_agents, distinct),
                Case(batch, device, f"ego_batch {label}")))
    return out


def write_cost_table(df: pd.DataFrame, path: str | Path, config: Mapping[str, Any] | None,
                     summary: Mapping[str, Any] | None = None) -> Path:
    """Write the cost table with provenance (and the summary) in its metadata."""
    from swarmscale.tables import provenance, write_parquet

    extra = {"columns": COLUMNS}
    if summary is not None:
        extra["bench_summary"] = summary
    return write_parquet(df, path, provenance(config, **extra))


SMOKE_CONFIG = Path("config/smoke.yaml")
"""The config whose ``bench:`` section ``--quick`` uses: a tiny grid that runs in seconds."""


def quick_overrides() -> dict[str, Any]:
    """The ``bench:`` section of :data:`SMOKE_CONFIG` (the repository's, else the cwd's)."""
    from swarmscale.config import load_config

    path = Path(__file__).resolve().parents[3] / SMOKE_CONFIG
    return dict(load_config([path if path.is_file() else SMOKE_CONFIG]).get("bench") or {})


def command(args: argparse.Namespace) -> int:
    """``swarmscale bench cost``: run the grid, write the table and print the summary.

    Args:
        args: The parsed flags of :func:`swarmscale.cli.build_parser`'s ``bench cost``
            (``configfile``, ``out``, ``quick``, ``threads``, ``device``).

    Raises:
        ConfigError: A bad config or ``bench:`` section, before anything is timed.
    """
    from swarmscale.config import load_config, validate_config

    cfg = load_config(args.configfile)
    study = validate_config(cfg)
    raw = dataclasses.asdict(study.bench)
    if args.quick:
        raw.update(quick_overrides())
    if args.device:
        raw["devices"] = args.device
    bench = BenchConfig.from_dict(raw)
    df = run_cost_bench(bench, study.model, threads=args.threads)
    summaries = full_summary(df)
    write_cost_table(df, args.out, cfg, summaries)
    for summary in summaries.values():
        print(format_summary(summary))
    print(f"wrote {args.out} ({len(df)} rows)")
    return 0
