"""The authors' published layout: import gives their Q-values, export round-trips, bad files fail.

The reference is a module of their layout built by hand from PyG parts
(tests/_authors.py: conv1 = GATConv(7, 32, add_self_loops=False), tanh, lin1,
ReLU, lin2), not the suite's own network.
"""

from __future__ import annotations

import math

import pytest
import torch
from _authors import AuthorsLayoutNet, authors_state_dict

from swarmscale.cli import main
from swarmscale.config import ModelConfig, load_config, validate_config
from swarmscale.policy.authors import (
    AUTHORS_KEYS,
    PolicyImportError,
    export_policy,
    from_authors,
    import_policies,
    import_policy,
    read_authors_state_dict,
    to_authors,
)
from swarmscale.policy.checkpoint import load_policy, read_checkpoint
from swarmscale.policy.graph import authors_test_edge_index
from swarmscale.sim.tasks import grid_offsets

PROFILE = ["config/config.yaml", "config/published_policies.yaml"]


@pytest.fixture(scope="module")
def study():
    """The published-policies profile (importing one file needs no imports.dir)."""
    return validate_config(load_config(PROFILE))


@pytest.fixture
def authors_file(tmp_path):
    path = tmp_path / "experiment_GoTo-seed_3.pth"
    torch.save(authors_state_dict(3), path)
    return path


def _obs(b=3, n=12, seed=0):
    """Observations of swarms on the start grid (with equal distances) plus some noise."""
    g = torch.Generator().manual_seed(seed)
    pos = torch.tensor([0.9, -0.9]) + grid_offsets(n, 0.15, "float64")
    pos = pos + torch.randn(b, n, 2, generator=g) * torch.tensor([0.0, 0.02, 0.05]).view(b, 1, 1)
    vel = torch.randn(b, n, 2, generator=g) * 0.1
    goal = torch.tensor([-0.8, 0.8]).expand(b, n, 2)
    idx = torch.arange(n, dtype=torch.float32).view(1, n, 1).expand(b, n, 1)
    return torch.cat([pos, vel, goal, idx], dim=-1)


def test_import_gives_the_hand_built_modules_q_values(study, authors_file, tmp_path):
    run = study.run("go_to_position", "dgql", 3)
    out = import_policy(authors_file, run, tmp_path / "policy.pt")
    model, run_back, meta = load_policy(out, task="go_to_position", variant="dgql")
    ref = AuthorsLayoutNet().eval()
    ref.load_state_dict(torch.load(authors_file, weights_only=True))
    obs = _obs()
    b, n, d = obs.shape
    for ties in ("index", "topk"):
        edges = authors_test_edge_index(obs[..., :2], 5, ties=ties)
        with torch.no_grad():
            want = ref(obs.reshape(b * n, d), edges)
            got = model(obs.reshape(b * n, d), edges)
        assert torch.equal(got, want), ties
    # the network really is the authors': a wrong activation would change the values
    assert run_back == run and run.model.activation == "tanh"
    assert meta["best_episode"] == -1 and math.isnan(meta["val_return"])
    source = meta["extra"]["imported"]
    assert source["format"] == "authors" and source["name"] == "experiment_GoTo-seed_3.pth"
    from swarmscale.tables import sha256_file
    assert source["sha256"] == sha256_file(authors_file)


def test_export_then_import_round_trips_every_weight(study, tmp_path):
    run = study.run("obstacle_avoidance", "dgql", 1)
    first = import_policy_from(tmp_path, run, seed=7)
    pth = export_policy(first, tmp_path / "exported.pth")
    state = torch.load(pth, weights_only=True)
    assert list(state) == [t for t, _ in AUTHORS_KEYS]  # their keys, in their order
    AuthorsLayoutNet().load_state_dict(state)  # loads into a module of their layout, strictly
    again = import_policy(pth, run, tmp_path / "again.pt")
    a = read_checkpoint(first)["state_dict"]
    b = read_checkpoint(again)["state_dict"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    # ours -> theirs -> ours in memory too
    assert all(torch.equal(v, from_authors(to_authors(a, run.model), run.model)[k])
               for k, v in a.items())


def import_policy_from(tmp_path, run, seed):
    src = tmp_path / f"src{seed}.pth"
    torch.save(authors_state_dict(seed), src)
    return import_policy(src, run, tmp_path / f"policy{seed}.pt")


def _corrupt(path, how):
    state = torch.load(path, weights_only=True)
    if how == "missing":
        del state["lin2.bias"]
    elif how == "extra":
        state["conv2.bias"] = torch.zeros(32)
    elif how == "shape":
        state["conv1.lin.weight"] = torch.zeros(32, 6)
    elif how == "dtype":
        state["lin1.weight"] = state["lin1.weight"].double()
    elif how == "nan":
        state["lin2.weight"][0, 0] = float("nan")
    torch.save(state, path)


@pytest.mark.parametrize("how,needle", [
    ("missing", "missing keys ['lin2.bias']"),
    ("extra", "unexpected keys ['conv2.bias']"),
    ("shape", "conv1.lin.weight has shape (32, 6), the study's model needs (32, 7)"),
    ("dtype", "lin1.weight is torch.float64"),
    ("nan", "lin2.weight holds non-finite values"),
])
def test_a_file_of_another_layout_is_named_and_nothing_is_written(study, authors_file, tmp_path,
                                                                   how, needle):
    _corrupt(authors_file, how)
    out = tmp_path / "policy.pt"
    with pytest.raises(PolicyImportError, match="experiment_GoTo-seed_3.pth") as err:
        import_policy(authors_file, study.run("go_to_position", "dgql", 3), out)
    assert needle in str(err.value)
    assert not out.exists() and not list(tmp_path.glob(".policy.pt.tmp*"))


def test_truncated_foreign_and_own_files_are_named(study, authors_file, tmp_path):
    run = study.run("go_to_position", "dgql", 3)
    data = authors_file.read_bytes()
    cut = tmp_path / "cut.pth"
    cut.write_bytes(data[: len(data) // 2])
    text = tmp_path / "notes.pth"
    text.write_text("not a tensor file\n")
    for bad, needle in ((cut, "not a readable PyTorch state dict"),
                        (text, "not a readable PyTorch state dict"),
                        (tmp_path / "absent.pth", "file not found")):
        with pytest.raises(PolicyImportError, match=needle) as err:
            import_policy(bad, run, tmp_path / "out.pt")
        assert bad.name in str(err.value)
    ours = import_policy(authors_file, run, tmp_path / "ours.pt")
    with pytest.raises(PolicyImportError, match="a swarmscale policy.pt, not a state dict"):
        read_authors_state_dict(ours)
    torch.save([torch.zeros(3)], tmp_path / "list.pth")
    with pytest.raises(PolicyImportError, match="not a state dict .* got list"):
        read_authors_state_dict(tmp_path / "list.pth")
    assert not (tmp_path / "out.pt").exists()


def test_an_existing_policy_survives_a_failed_import(study, authors_file, tmp_path):
    run = study.run("go_to_position", "dgql", 3)
    out = import_policy(authors_file, run, tmp_path / "policy.pt")
    before = out.read_bytes()
    bad = tmp_path / "bad.pth"
    torch.save(authors_state_dict(1), bad)
    _corrupt(bad, "missing")
    with pytest.raises(PolicyImportError, match="bad.pth"):
        import_policies([(authors_file, run, tmp_path / "first.pt"), (bad, run, out)])
    assert out.read_bytes() == before  # untouched
    assert not (tmp_path / "first.pt").exists()  # every file is checked before any is written


def test_the_paper_model_is_not_the_authors_layout(authors_file, tmp_path):
    study = validate_config(load_config(["config/config.yaml"]))
    with pytest.raises(PolicyImportError) as err:
        import_policy(authors_file, study.run("go_to_position", "dgql", 3), tmp_path / "p.pt")
    text = str(err.value)
    for needle in ("model.activation: the authors' network has 'tanh', this config 'relu'",
                   "model.head_layers", "model.self_loops", "model.n_obs",
                   "config/published_policies.yaml"):
        assert needle in text
    assert not (tmp_path / "p.pt").exists()
    with pytest.raises(PolicyImportError, match="model.aggregator"):
        to_authors({}, ModelConfig(aggregator="gcn"))


def test_cli_import_and_export(authors_file, tmp_path, capsys):
    out = tmp_path / "policy.pt"
    args = ["import-policy", "--format", "authors", str(authors_file), "--task", "go_to_position",
            "--seed", "3", "--configfile", "config/published_policies.yaml", "--out", str(out)]
    assert main(args) == 0 and out.is_file()
    assert "imported" in capsys.readouterr().out
    pth = tmp_path / "back.pth"
    assert main(["export-policy", "--format", "authors", str(out), "--out", str(pth)]) == 0
    original = torch.load(authors_file, weights_only=True)
    back = torch.load(pth, weights_only=True)
    assert original.keys() == back.keys()
    assert all(torch.equal(original[k], back[k]) for k in original)
    # a truncated file: exit status 2, the file named, nothing written
    cut = tmp_path / "cut.pth"
    cut.write_bytes(authors_file.read_bytes()[:100])
    bad = [*args[:3], str(cut), *args[4:-1], str(tmp_path / "new.pt")]
    assert main(bad) == 2
    assert "cut.pth: not a readable PyTorch state dict" in capsys.readouterr().err
    assert not (tmp_path / "new.pt").exists()
    # the paper's model (no --configfile): the mismatch is named with the profile to use
    paper = ["import-policy", "--format", "authors", str(authors_file), "--task",
             "go_to_position", "--seed", "3", "--out", str(tmp_path / "paper.pt")]
    assert main(paper) == 2
    err = capsys.readouterr().err
    assert "model.activation" in err and "config/published_policies.yaml" in err
    assert not (tmp_path / "paper.pt").exists()


def test_the_authors_graph_policy_follows_the_configs_tie_rule(study, authors_file, tmp_path,
                                                               monkeypatch):
    import swarmscale.policy.graph as graph
    from swarmscale.policy.execute import AuthorsGraphPolicy, execution_policy

    run = study.run("go_to_position", "dgql", 3)
    assert run.model.test_graph == "authors" and run.model.test_ties == "topk"
    model, _, _ = load_policy(import_policy(authors_file, run, tmp_path / "p.pt"))
    policy = execution_policy(model)
    assert isinstance(policy, AuthorsGraphPolicy)
    seen = []
    real = graph.authors_test_edge_index
    monkeypatch.setattr(graph, "authors_test_edge_index",
                        lambda pos, k, ties="index": seen.append(ties) or real(pos, k, ties))
    obs = _obs()
    actions = policy.act(obs, 5)
    b, n, d = obs.shape
    with torch.no_grad():
        q = model(obs.reshape(b * n, d), real(obs[..., :2], 5, ties="topk")).view(b, n, -1)
    assert seen == ["topk"] and torch.equal(actions, q.argmax(-1))
