"""Evaluation jobs: schema, determinism, bad inputs, aggregation."""


import pandas as pd
import pyarrow.parquet as pq
import pytest
import torch

from swarmscale.aggregate import aggregate
from swarmscale.config import ConfigError, validate_config
from swarmscale.evaluation.evaluate import episode_seeds, evaluate_group, job_paths
from swarmscale.evaluation.trajectories import read_episode
from swarmscale.evaluation.trajectories import read_metadata as read_mcap_metadata
from swarmscale.policy.checkpoint import CheckpointError, save_policy
from swarmscale.policy.model import GraphQNetwork
from swarmscale.tables import EVAL_SCHEMA, POSITIONS_SCHEMA, SchemaError, read_metadata

EPISODES, RECORD, STEPS = 3, 2, 4


@pytest.fixture(scope="module")
def study(paper_config):
    cfg = paper_config()
    cfg["env"]["max_steps"] = STEPS
    cfg["evaluate"].update(episodes=EPISODES, record_episodes=RECORD)
    return validate_config(cfg)


@pytest.fixture(scope="module")
def policy(study, tmp_path_factory):
    run = study.run("obstacle_avoidance", "dgql", 0)
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("train") / "policy.pt"
    save_policy(path, GraphQNetwork(run.model), run, best_episode=0, val_return=0.0)
    return path


def run_eval(study, root, variant="dgql", policy_path=None, n=5, task="obstacle_avoidance",
             seed=0):
    """One (seed, N) job written to ``root`` under the DAG's names; its episodes table."""
    out = evaluate_group(study, task, variant, {(seed, n): job_paths(root)}, {seed: policy_path})
    return out[(seed, n)]


def test_outputs_schema_and_values(study, policy, tmp_path):
    run_eval(study, tmp_path, policy_path=policy)
    table = pq.read_table(tmp_path / "episodes.parquet")
    assert table.schema.names == EVAL_SCHEMA.names
    assert [f.type for f in table.schema] == [f.type for f in EVAL_SCHEMA]
    df = table.to_pandas()
    assert len(df) == EPISODES
    assert (df.task == "obstacle_avoidance").all() and (df.variant == "dgql").all()
    assert (df.n_agents == 5).all() and (df.k == 5).all() and (df.aggregator == "gat").all()
    assert df.episode_seed.tolist() == episode_seeds(study.evaluate.seed, EPISODES)
    assert df.obstacle_contacts.notna().all()
    pos = pq.read_table(tmp_path / "positions.parquet")
    assert pos.schema.names == POSITIONS_SCHEMA.names
    assert pos.num_rows == RECORD * (STEPS + 1) * 5
    meta = read_metadata(tmp_path / "episodes.parquet")
    assert "swarmscale.config_hash" in meta and "swarmscale.policy_sha256" in meta
    # positions.parquet and the MCAP agree
    mc = read_episode(tmp_path / "trajectories.mcap", 1)
    pdf = pos.to_pandas()
    ep1 = pdf[pdf.episode == 1].sort_values(["step", "agent"]).reset_index(drop=True)
    assert (mc.x - ep1.x.astype(float)).abs().max() < 2e-6


def test_deterministic(study, policy, tmp_path):
    for name in ("a", "b"):
        run_eval(study, tmp_path / name, policy_path=policy)
    for f in ("episodes.parquet", "positions.parquet"):
        a = pd.read_parquet(tmp_path / "a" / f)
        b = pd.read_parquet(tmp_path / "b" / f)
        pd.testing.assert_frame_equal(a, b)


@pytest.mark.parametrize("variant", ["random", "greedy"])
def test_baselines_same_start_states(study, policy, tmp_path, variant):
    df = run_eval(study, tmp_path / variant, variant=variant, seed=3)
    ref = run_eval(study, tmp_path / "dgql", policy_path=policy)
    assert (df.aggregator == "none").all() and (df.variant == variant).all()
    assert (df.seed == 3).all() and (df.n_train == study.train.n_agents).all()
    assert df.episode_seed.tolist() == ref.episode_seed.tolist()
    assert df.initial_distance.tolist() == ref.initial_distance.tolist()


def test_go_to_position_nan_obstacle(study, tmp_path):
    df = run_eval(study, tmp_path, variant="greedy", task="go_to_position")
    assert df.obstacle_collisions.isna().all() and df.mean_min_obstacle_distance.isna().all()


def assert_nothing_written(root):
    assert not root.exists() or list(root.iterdir()) == []


def test_n_below_two(study, policy, tmp_path):
    with pytest.raises(ValueError, match="at least 2 agents"):
        run_eval(study, tmp_path / "out", policy_path=policy, n=1)
    assert_nothing_written(tmp_path / "out")


def test_missing_checkpoint(study, tmp_path):
    missing = tmp_path / "nope" / "policy.pt"
    with pytest.raises(CheckpointError, match=str(missing)):
        run_eval(study, tmp_path / "out", policy_path=missing)
    assert_nothing_written(tmp_path / "out")


def test_checkpoint_of_other_task(study, policy, tmp_path):
    with pytest.raises(CheckpointError, match=rf"{policy}.*obstacle_avoidance"):
        run_eval(study, tmp_path / "out", policy_path=policy, task="go_to_position")
    assert_nothing_written(tmp_path / "out")


def test_error_leaves_existing_outputs_untouched(study, policy, tmp_path):
    run_eval(study, tmp_path, variant="greedy")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(CheckpointError):
        run_eval(study, tmp_path, policy_path=tmp_path / "missing.pt")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_aggregate(study, policy, tmp_path):
    paths = []
    for variant in ("dgql", "greedy"):
        run_eval(study, tmp_path / variant, variant=variant, policy_path=policy)
        paths.append(tmp_path / variant / "episodes.parquet")
    out = tmp_path / "tables" / "eval.parquet"
    aggregate(paths, out, "eval")
    df = pd.read_parquet(out)
    assert len(df) == 2 * EPISODES and df.variant.tolist()[::EPISODES] == ["dgql", "greedy"]
    meta = read_metadata(out)
    assert "swarmscale.inputs" in meta and str(paths[0]) in meta["swarmscale.inputs"]
    pos_paths = [tmp_path / v / "positions.parquet" for v in ("dgql", "greedy")]
    aggregate(pos_paths, tmp_path / "tables" / "positions.parquet", "positions",
              variants=["dgql"])
    assert set(pd.read_parquet(tmp_path / "tables" / "positions.parquet").variant) == {"dgql"}
    with pytest.raises(SchemaError, match="positions.parquet"):
        aggregate(pos_paths[:1], tmp_path / "bad.parquet", "eval")
    assert not (tmp_path / "bad.parquet").exists()


def test_episode_seed_formula():
    assert episode_seeds(1_000_000, 3) == [1_000_000, 1_000_001, 1_000_002]
    with pytest.raises(ConfigError, match="evaluate.episodes"):
        episode_seeds(1_000_000, 0)


def test_episodes_are_paired_across_sizes(study, tmp_path):
    """Episode e starts from the same centre at every N; the grid around it has N agents."""
    from swarmscale.sim.tasks import grid_offsets, start_centre

    outs = {(0, n): job_paths(tmp_path / str(n)) for n in (4, 9)}
    frames = evaluate_group(study, "go_to_position", "greedy", outs, {0: None})
    a, b = frames[(0, 4)], frames[(0, 9)]
    assert a.episode_seed.tolist() == b.episode_seed.tolist()
    assert a[["start_x", "start_y"]].to_numpy().tolist() == b[["start_x", "start_y"]].to_numpy(
    ).tolist()
    assert a.start_x.nunique() == EPISODES  # the episodes differ from each other
    task = study.task_configs["go_to_position"]
    c0 = start_centre(task, int(a.episode_seed[0]))
    assert c0.tolist() == pytest.approx([a.start_x[0], a.start_y[0]])
    # the recorded start state is the N-agent grid laid around that centre
    pos = pd.read_parquet(outs[(0, 9)][1])
    first = pos[(pos.episode == 0) & (pos.step == 0)].sort_values("agent")[["x", "y"]].to_numpy()
    expected = (c0 + grid_offsets(9, task.spacing)).numpy()
    assert first == pytest.approx(expected, abs=1e-6)


@pytest.mark.slow
def test_several_sizes_in_one_call_equal_one_job_per_size(study, policy, tmp_path):
    outs = {(0, n): job_paths(tmp_path / "group" / str(n)) for n in (4, 6)}
    evaluate_group(study, "obstacle_avoidance", "dgql", outs, {0: policy})
    for n in (4, 6):
        run_eval(study, tmp_path / "single" / str(n), policy_path=policy, n=n)
        for f in ("episodes.parquet", "positions.parquet"):
            pd.testing.assert_frame_equal(
                pd.read_parquet(tmp_path / "group" / str(n) / f),
                pd.read_parquet(tmp_path / "single" / str(n) / f),
            )


def test_every_size_is_validated_before_any_work(study, policy, tmp_path):
    outs = {(0, n): job_paths(tmp_path / str(n)) for n in (4, 1)}
    with pytest.raises(ValueError, match=r"at least 2 agents, got \[1\]"):
        evaluate_group(study, "obstacle_avoidance", "dgql", outs, {0: policy})
    assert list(tmp_path.iterdir()) == []


def checkpoints(study, root, seeds=(0, 1, 2)):
    """One checkpoint per seed, each network initialised from its own seed (different weights)."""
    paths = {}
    for s in seeds:
        run = study.run("obstacle_avoidance", "dgql", s)
        torch.manual_seed(s)
        paths[s] = save_policy(root / f"p{s}.pt", GraphQNetwork(run.model), run, 0, 0.0)
    return paths


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["dgql", "random", "greedy"])
def test_seed_inside_a_stacked_job_equals_the_seed_alone(study, tmp_path, variant, monkeypatch):
    """The acceptance test of the seed-stacked evaluation: same rows, same files, bit for bit."""
    from swarmscale.evaluation import stacked

    calls = []
    real_act = stacked.StackedPolicy.act
    monkeypatch.setattr(stacked.StackedPolicy, "act",
                        lambda self, obs, k: calls.append(self.seeds) or real_act(self, obs, k))
    paths = checkpoints(study, tmp_path)
    if variant != "dgql":
        paths = dict.fromkeys(paths)
    outs = {(s, n): job_paths(tmp_path / "group" / f"{s}-{n}") for s in paths for n in (3, 5)}
    evaluate_group(study, "obstacle_avoidance", variant, outs, paths)
    # dgql: every step of both sizes is one forward of the three seeds' networks
    assert calls == ([3] * 2 * STEPS if variant == "dgql" else [])
    for s, n in outs:
        one = run_eval(study, tmp_path / "single" / f"{s}-{n}", variant=variant,
                       policy_path=paths[s], n=n, seed=s)
        grouped = pd.read_parquet(tmp_path / "group" / f"{s}-{n}" / "episodes.parquet")
        pd.testing.assert_frame_equal(grouped, one, check_exact=True)
        pd.testing.assert_frame_equal(
            pd.read_parquet(tmp_path / "group" / f"{s}-{n}" / "positions.parquet"),
            pd.read_parquet(tmp_path / "single" / f"{s}-{n}" / "positions.parquet"),
            check_exact=True,
        )
        assert ((tmp_path / "group" / f"{s}-{n}" / "trajectories.mcap").read_bytes()
                == (tmp_path / "single" / f"{s}-{n}" / "trajectories.mcap").read_bytes())


def test_greedy_is_played_once_per_size_and_written_for_every_seed(study, tmp_path, monkeypatch):
    from swarmscale.evaluation import evaluate

    played = []
    real = evaluate.rollout_players
    monkeypatch.setattr(evaluate, "rollout_players",
                        lambda players, *a, **kw: played.append(sum(p.blocks for p in players))
                        or real(players, *a, **kw))
    outs = {(s, n): job_paths(tmp_path / f"{s}-{n}") for s in (0, 4, 7) for n in (3, 5)}
    frames = evaluate_group(study, "go_to_position", "greedy", outs, dict.fromkeys((0, 4, 7)))
    assert played == [1, 1]  # one block of E episodes per size, not one per seed
    for n in (3, 5):
        a, b = frames[(0, n)], frames[(7, n)]
        assert (a.seed == 0).all() and (b.seed == 7).all()
        pd.testing.assert_frame_equal(a.drop(columns="seed"), b.drop(columns="seed"),
                                      check_exact=True)
        pos = [pd.read_parquet(outs[(s, n)][1]) for s in (0, 7)]
        pd.testing.assert_frame_equal(pos[0].drop(columns="seed"), pos[1].drop(columns="seed"))
        meta = [read_mcap_metadata(outs[(s, n)][2]) for s in (0, 7)]
        assert (meta[0]["seed"], meta[1]["seed"]) == (0, 7)


@pytest.mark.slow
def test_variants_of_a_task_share_one_batch_and_write_what_each_alone_writes(
        study, tmp_path, monkeypatch):
    """evaluate_task: dgql, greedy and random of a task in one VMAS batch per size."""
    from swarmscale.evaluation import evaluate
    from swarmscale.evaluation.evaluate import evaluate_task

    batches = []
    real = evaluate.rollout_players
    monkeypatch.setattr(evaluate, "rollout_players",
                        lambda players, *a, **kw: batches.append(
                            [(type(p.policy).__name__, p.blocks) for p in players])
                        or real(players, *a, **kw))
    ckpts = checkpoints(study, tmp_path)
    variants = {"dgql": ckpts, "greedy": dict.fromkeys(ckpts), "random": dict.fromkeys(ckpts)}
    outs = {(v, s, n): job_paths(tmp_path / "task" / v / f"{s}-{n}")
            for v in variants for s in ckpts for n in (3, 5)}
    evaluate_task(study, "obstacle_avoidance", outs,
                  {(v, s): p for v, paths in variants.items() for s, p in paths.items()})
    # one batch per size: the three seeds' networks in one forward, greedy once, random per seed
    assert batches == [[("StackedPolicy", 3), ("GreedyPolicy", 1), ("RandomPolicy", 1),
                        ("RandomPolicy", 1), ("RandomPolicy", 1)]] * 2
    monkeypatch.setattr(evaluate, "rollout_players", real)
    for v, paths in variants.items():
        alone = {(s, n): job_paths(tmp_path / "alone" / v / f"{s}-{n}")
                 for s in ckpts for n in (3, 5)}
        evaluate_group(study, "obstacle_avoidance", v, alone, paths)
        for (s, n), files in alone.items():
            for mine, theirs in zip(outs[(v, s, n)], files, strict=True):
                assert mine.read_bytes() == theirs.read_bytes() if mine.suffix == ".mcap" else \
                    pd.read_parquet(mine).equals(pd.read_parquet(theirs)), (v, s, n, mine.name)


@pytest.mark.slow
def test_a_variant_with_its_own_task_gets_its_own_batch(paper_config, tmp_path, monkeypatch):
    """Variants whose evaluation tasks differ cannot share a VMAS world; sizes may differ too."""
    from swarmscale.evaluation import evaluate
    from swarmscale.evaluation.evaluate import evaluate_task

    cfg = paper_config()
    cfg["env"]["max_steps"] = STEPS
    cfg["evaluate"].update(episodes=EPISODES, record_episodes=RECORD)
    cfg["variants"]["small_obstacle"] = {"obstacle_radius": 0.05}
    study = validate_config(cfg)
    paths = {}
    for v in ("dgql", "small_obstacle"):
        run = study.run("obstacle_avoidance", v, 0)
        torch.manual_seed(0)
        paths[(v, 0)] = save_policy(tmp_path / f"{v}.pt", GraphQNetwork(run.model), run, 0, 0.0)
    batches = []
    real = evaluate.rollout_players
    monkeypatch.setattr(evaluate, "rollout_players", lambda players, task, n, *a: batches.append(
        (n, task.obstacle_radius, len(players))) or real(players, task, n, *a))
    outs = {("dgql", 0, 3): job_paths(tmp_path / "a3"), ("dgql", 0, 5): job_paths(tmp_path / "a5"),
            ("small_obstacle", 0, 5): job_paths(tmp_path / "b5")}
    frames = evaluate_task(study, "obstacle_avoidance", outs, paths)
    assert sorted(batches) == [(3, 0.2, 1), (5, 0.05, 1), (5, 0.2, 1)]
    monkeypatch.setattr(evaluate, "rollout_players", real)
    alone = evaluate_group(study, "obstacle_avoidance", "small_obstacle",
                           {(0, 5): job_paths(tmp_path / "alone")},
                           {0: paths[("small_obstacle", 0)]})
    pd.testing.assert_frame_equal(frames[("small_obstacle", 0, 5)], alone[(0, 5)])


def test_evaluate_task_validates_every_variant_before_any_work(study, tmp_path):
    from swarmscale.evaluation.evaluate import evaluate_task

    outs = {(v, 0, 3): job_paths(tmp_path / v) for v in ("greedy", "dgql")}
    with pytest.raises(ValueError, match=r"no entry for \(variant, seed\) \[\('greedy', 0\)\]"):
        evaluate_task(study, "obstacle_avoidance", outs, {("dgql", 0): tmp_path / "x.pt"})
    with pytest.raises(CheckpointError, match="missing.pt"):
        evaluate_task(study, "obstacle_avoidance", outs,
                      {("greedy", 0): None, ("dgql", 0): tmp_path / "missing.pt"})
    assert list(tmp_path.iterdir()) == []


def test_random_baseline_is_played_per_seed(study, tmp_path):
    """The random baseline's generator is seeded per seed: its seeds' episodes differ."""
    outs = {(s, 5): job_paths(tmp_path / str(s)) for s in (0, 1)}
    frames = evaluate_group(study, "obstacle_avoidance", "random", outs, {0: None, 1: None})
    assert not frames[(0, 5)].terminal_distance.equals(frames[(1, 5)].terminal_distance)


def test_job_paths_are_the_dag_file_names(study, tmp_path):
    run_eval(study, tmp_path / "job", variant="greedy", n=3, task="go_to_position")
    names = sorted(p.name for p in (tmp_path / "job").iterdir())
    assert names == ["episodes.parquet", "positions.parquet", "trajectories.mcap"]


@pytest.mark.slow
def test_evaluation_episode_length_and_variant_task(study, tmp_path, paper_config):
    """eval_max_steps shortens test episodes; a variant is evaluated in its own task."""
    cfg = paper_config()
    cfg["env"]["max_steps"] = STEPS
    cfg["evaluate"].update(episodes=EPISODES, record_episodes=RECORD)
    cfg["tasks"]["go_to_position"]["eval_max_steps"] = 2
    short = validate_config(cfg)
    df = run_eval(short, tmp_path / "short", variant="greedy", task="go_to_position")
    pos = pd.read_parquet(tmp_path / "short" / "positions.parquet")
    assert pos.step.max() == 2 and len(df) == EPISODES
    full = run_eval(study, tmp_path / "full", variant="greedy", task="go_to_position")
    assert (df.first_step_distance == full.first_step_distance).all()
    assert not (df.terminal_distance == full.terminal_distance).all()
    cfg = paper_config()
    cfg["variants"]["small_obstacle"] = {"obstacle_radius": 0.05}
    assert validate_config(cfg).task_config("obstacle_avoidance",
                                            "small_obstacle").obstacle_radius == 0.05


def test_mcap_episodes_writes_the_first_episodes_only(paper_config, policy, study, tmp_path):
    """evaluate.mcap_episodes: the MCAP holds the first episodes, bit for bit those of the full
    file; the Parquet tables are unchanged."""
    cfg = paper_config()
    cfg["env"]["max_steps"] = STEPS
    cfg["evaluate"].update(episodes=EPISODES, record_episodes=RECORD, mcap_episodes=2)
    short = validate_config(cfg)
    run_eval(study, tmp_path / "all", policy_path=policy)
    run_eval(short, tmp_path / "two", policy_path=policy)
    full, cut = read_mcap_metadata(tmp_path / "all" / "trajectories.mcap"), read_mcap_metadata(
        tmp_path / "two" / "trajectories.mcap")
    assert full["episodes"] == EPISODES and cut["episodes"] == 2
    assert cut["episode_seeds"] == full["episode_seeds"][:2]
    for e in range(2):
        pd.testing.assert_frame_equal(read_episode(tmp_path / "two" / "trajectories.mcap", e),
                                      read_episode(tmp_path / "all" / "trajectories.mcap", e))
    with pytest.raises(ValueError):
        read_episode(tmp_path / "two" / "trajectories.mcap", 2)
    a = pd.read_parquet(tmp_path / "all" / "episodes.parquet")
    b = pd.read_parquet(tmp_path / "two" / "episodes.parquet")
    pd.testing.assert_frame_equal(a, b)


def test_split_batches_near_equal_and_a_deterministic_baseline_whole():
    """65 blocks under a cap of 32: three batches of at most 22; greedy is one block."""
    from swarmscale.evaluation.evaluate import split_batches

    s16 = list(range(16))
    chosen = [("dgql", s16), ("mlp", s16), ("sum", s16), ("greedy", s16), ("random", s16)]
    batches = split_batches(chosen, 32)
    blocks = [sum(1 if v == "greedy" else len(ss) for v, ss in b) for b in batches]
    assert blocks == [22, 22, 21]
    assert batches[0] == [("dgql", s16), ("mlp", s16[:6])]
    assert batches[1] == [("mlp", s16[6:]), ("sum", s16[:12])]
    assert batches[2] == [("sum", s16[12:]), ("greedy", s16), ("random", s16)]
    # every (variant, seed) exactly once, in order
    flat = [(v, s) for b in batches for v, ss in b for s in ss]
    assert flat == [(v, s) for v, ss in chosen for s in ss]
    assert split_batches(chosen, 65) == [chosen]  # under the cap: one batch, as before
    assert split_batches([("greedy", s16)], 1) == [[("greedy", s16)]]
    assert [len(b) for b in split_batches([("dgql", [0, 1, 2])], 1)] == [1, 1, 1]
    assert split_batches([], 4) == []


@pytest.mark.slow
def test_batch_blocks_moves_no_value(study, tmp_path, monkeypatch):
    """A job played in batches of at most 2 blocks writes what one batch writes, byte for byte."""
    import dataclasses

    from swarmscale.evaluation import evaluate
    from swarmscale.evaluation.evaluate import evaluate_task

    ckpts = checkpoints(study, tmp_path)
    variants = {"dgql": ckpts, "greedy": dict.fromkeys(ckpts), "random": dict.fromkeys(ckpts)}
    policies = {(v, s): p for v, paths in variants.items() for s, p in paths.items()}
    files = {}
    for cap in (32, 2):
        small = dataclasses.replace(study, evaluate=dataclasses.replace(study.evaluate,
                                                                        batch_blocks=cap))
        batches: list[int] = []
        real = evaluate.rollout_players

        def counted(players, *a, _seen=batches, _real=real, **kw):
            _seen.append(sum(p.blocks for p in players))
            return _real(players, *a, **kw)

        monkeypatch.setattr(evaluate, "rollout_players", counted)
        outs = {(v, s, n): job_paths(tmp_path / str(cap) / v / f"{s}-{n}")
                for v in variants for s in ckpts for n in (3, 5)}
        evaluate_task(small, "obstacle_avoidance", outs, policies)
        monkeypatch.setattr(evaluate, "rollout_players", real)
        files[cap] = outs
        # 3 dgql seeds + greedy once + 3 random seeds = 7 blocks per size
        assert batches == ([7] * 2 if cap == 32 else [2, 2, 2, 1] * 2)
    from mcap.reader import make_reader

    def messages(path):
        with open(path, "rb") as f:
            return [(ch.topic, m.log_time, m.data)
                    for _, ch, m in make_reader(f).iter_messages(log_time_order=False)]

    for key, mine in files[2].items():
        episodes, positions, mcap = mine
        ref = files[32][key]
        pd.testing.assert_frame_equal(pd.read_parquet(episodes), pd.read_parquet(ref[0]),
                                      check_exact=True)
        pd.testing.assert_frame_equal(pd.read_parquet(positions), pd.read_parquet(ref[1]),
                                      check_exact=True)
        assert messages(mcap) == messages(ref[2]), key  # the metadata records the cap
        meta, meta_ref = read_mcap_metadata(mcap), read_mcap_metadata(ref[2])
        assert (meta["evaluate"]["batch_blocks"], meta_ref["evaluate"]["batch_blocks"]) == (2, 32)
        for m in (meta, meta_ref):
            del m["evaluate"]["batch_blocks"]
        assert meta == meta_ref
