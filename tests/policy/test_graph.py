import pytest
import torch

from swarmscale.policy.graph import knn_edge_index, knn_neighbours


def test_tiny_line_graph_exact():
    # agents on a line at x = 0, 1, 3, 6: nearest other agents by hand
    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [6.0, 0.0]]])
    nbr = knn_neighbours(pos, 2)
    assert nbr[0].tolist() == [[1, 2], [0, 2], [1, 0], [2, 1]]
    ei = knn_edge_index(pos, 2)
    assert ei[:, :2].tolist() == [[1, 2], [0, 0]]  # sources -> target 0


def test_ties_break_by_lower_index():
    # agent 0 is equidistant to agents 1, 2 and 3
    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]])
    assert knn_neighbours(pos, 2)[0, 0].tolist() == [1, 2]


@pytest.mark.parametrize("n,k", [(2, 5), (6, 5), (10, 5), (30, 8), (7, 1)])
def test_in_degree_and_no_cross_edges(n, k):
    b = 4
    pos = torch.rand(b, n, 2, generator=torch.Generator().manual_seed(n))
    ei = knn_edge_index(pos, k)
    kk = min(k, n - 1)
    assert ei.shape == (2, b * n * kk)
    indeg = torch.bincount(ei[1], minlength=b * n)
    assert torch.all(indeg == kk)
    batch = torch.arange(b).repeat_interleave(n)  # node b * N + i belongs to graph b
    assert torch.equal(batch[ei[0]], batch[ei[1]]), "edge crosses environments"
    assert not torch.any(ei[0] == ei[1]), "self-loop in the k-NN graph"


def test_permutation_equivariance():
    n, k = 12, 5
    pos = torch.rand(1, n, 2, generator=torch.Generator().manual_seed(3))
    perm = torch.randperm(n, generator=torch.Generator().manual_seed(4))
    ei = knn_edge_index(pos, k)
    ei_p = knn_edge_index(pos[:, perm], k)
    # new index j holds old agent perm[j]; map the permuted graph back to old labels
    back = perm[ei_p]
    as_set = lambda e: set(map(tuple, e.t().tolist()))  # noqa: E731
    assert as_set(back) == as_set(ei)


def test_deterministic():
    pos = torch.rand(3, 20, 2, generator=torch.Generator().manual_seed(0))
    assert torch.equal(knn_edge_index(pos, 5), knn_edge_index(pos.clone(), 5))


def test_bad_input():
    with pytest.raises(ValueError, match="k: must be >= 1"):
        knn_neighbours(torch.rand(1, 4, 2), 0)
    with pytest.raises(ValueError, match="at least 2 agents"):
        knn_neighbours(torch.rand(1, 1, 2), 3)
    with pytest.raises(ValueError, match=r"\(B, N, 2\)"):
        knn_neighbours(torch.rand(4, 2), 3)


def test_complete_training_graph_with_the_extra_self_edge():
    from swarmscale.policy.graph import PAD, complete_neighbours, padded_to_edge_index

    nbr = complete_neighbours(2, 4)
    assert nbr.shape == (2, 4, 4)
    assert nbr[1].tolist() == [[1, 2, 3, 0], [0, 2, 3, PAD], [0, 1, 3, PAD], [0, 1, 2, PAD]]
    e = padded_to_edge_index(nbr)
    assert e.shape == (2, 2 * (4 * 3 + 1))  # all ordered pairs i != j, plus (0, 0), per env
    pairs = set(map(tuple, e.t().tolist()))
    assert (0, 0) in pairs and (4, 4) in pairs and (1, 1) not in pairs and (5, 5) not in pairs
    with pytest.raises(ValueError, match="at least 2"):
        complete_neighbours(1, 1)


def test_authors_test_graph_by_hand():
    """Three agents on a line at x = 0, 1, 3 with k = 2 (self included, both directions)."""
    from collections import Counter

    from swarmscale.policy.graph import authors_test_edge_index

    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]])
    e = authors_test_edge_index(pos, 2)
    edges = Counter(map(tuple, e.t().tolist()))
    assert sum(edges.values()) == 2 * 3 * 2 + 1
    assert edges[(0, 0)] == 3  # a double self-loop plus the extra (0, 0)
    assert edges[(1, 1)] == 2 and edges[(2, 2)] == 2  # double self-loops
    assert edges[(1, 0)] == 2 and edges[(0, 1)] == 2 and edges[(2, 1)] == 1
    assert edges[(1, 2)] == 1 and edges[(0, 2)] == 0 and edges[(2, 0)] == 0
    indegree = Counter(dst for (_, dst), c in edges.items() for _ in range(c))
    assert [indegree[i] for i in range(3)] == [5, 5, 3]


def test_authors_test_graph_edge_count_n10_k5():
    from swarmscale.policy.graph import authors_test_edge_index

    e = authors_test_edge_index(torch.rand(3, 10, 2), 5)
    assert e.shape == (2, 3 * 101)  # 2 * N * k + 1 per environment
    assert (e // 10)[0].tolist() == (e // 10)[1].tolist()  # no edge crosses environments


# --- the authors' tie order (model.test_ties: topk)


def _authors_reference(pos, k):
    """Their test graph of ONE swarm written out by hand: per agent i, torch.topk over its own
    1-D row of distances ||p_j - p_i||, edges i -> j then j -> i in topk's order, then (0, 0)."""
    src, dst = [], []
    for i in range(pos.shape[0]):
        d = torch.linalg.norm(pos - pos[i], dim=1)
        for j in torch.topk(d, k, largest=False).indices.tolist():
            src += [i, j]
            dst += [j, i]
    return torch.tensor([src + [0], dst + [0]])


def _grid(n, centre=(1.09122467, -1.16718519)):
    """The start grid the authors build (float32 centre + double offsets), shape (n, 2)."""
    from swarmscale.sim.tasks import grid_offsets

    return torch.tensor(centre, dtype=torch.float32) + grid_offsets(n, 0.15, "float64")


def test_planted_grid_tie_picks_the_neighbour_topk_picks():
    """N = 12 at the authors' first Go-to-Position start: agent 4 has two others at the same
    float32 distance where its 5 nearest (itself included) end, agents 1 and 9; topk keeps 9,
    the index order keeps 1."""
    from swarmscale.policy.graph import authors_nearest, authors_test_edge_index

    pos = _grid(12)
    d = torch.linalg.vector_norm(pos - pos[4], dim=1)
    assert d[1] == d[9] and torch.sort(d).values[4] == d[1]  # the tie sits on the k-th place
    by_topk = set(torch.topk(d, 5, largest=False).indices.tolist())
    by_index = set(torch.sort(d, stable=True).indices[:5].tolist())
    assert 9 in by_topk and 1 in by_index and by_topk != by_index, (
        "torch.topk broke this tie toward the lower index on this torch version")
    assert set(authors_nearest(pos[None], 5)[0, 4].tolist()) == by_topk
    topk = authors_test_edge_index(pos[None], 5, ties="topk")
    index = authors_test_edge_index(pos[None], 5, ties="index")
    from collections import Counter

    count = lambda e: Counter(map(tuple, e.t().tolist()))  # noqa: E731
    t, i = count(topk), count(index)
    # agent 4's own pick moves one edge pair from agent 1 to agent 9; nothing else of 4 changes
    assert t[(9, 4)] == i[(9, 4)] + 1 and t[(4, 9)] == i[(4, 9)] + 1
    assert t[(1, 4)] == i[(1, 4)] - 1 and t[(4, 1)] == i[(4, 1)] - 1


@pytest.mark.parametrize("n", [5, 6, 9, 10, 12, 16, 25, 30])
def test_topk_mode_is_the_authors_graph_edge_for_edge(n):
    """Batched over environments, equal to the one-swarm, one-agent-at-a-time reference, in
    order, on the exact grid (ties) and on jittered swarms."""
    from swarmscale.policy.graph import authors_test_edge_index

    g = torch.Generator().manual_seed(n)
    exact = _grid(n)
    pos = torch.stack([exact, exact + 0.01 * torch.randn(n, 2, generator=g),
                       torch.rand(n, 2, generator=g)])
    k = min(5, n)
    got = authors_test_edge_index(pos, 5, ties="topk")
    per_env = 2 * n * k + 1
    assert got.shape == (2, 3 * per_env)
    for b in range(3):
        want = _authors_reference(pos[b], k) + b * n
        assert torch.equal(got[:, b * per_env:(b + 1) * per_env], want), b
    # the same multiset of edges as the index rule wherever no tie is at stake (N = k)
    if n == k:
        index = authors_test_edge_index(pos, 5, ties="index")
        as_sorted = lambda e: sorted(map(tuple, e.t().tolist()))  # noqa: E731
        assert as_sorted(got) == as_sorted(index)


def test_unknown_tie_rule_is_named():
    from swarmscale.policy.graph import authors_test_edge_index

    with pytest.raises(ValueError, match="ties: expected one of"):
        authors_test_edge_index(torch.rand(1, 4, 2), 2, ties="random")
