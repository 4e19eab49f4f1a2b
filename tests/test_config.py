import copy
import dataclasses

import pytest
import yaml

from swarmscale.config import (
    AGGREGATORS,
    MODEL_KEYS,
    TASK_KEYS,
    TRAIN_KEYS,
    AblationsSection,
    BenchConfig,
    ConfigError,
    EvalConfig,
    ImportsSection,
    ModelConfig,
    ReportConfig,
    StudyConfig,
    StudySection,
    TaskConfig,
    TrainConfig,
    load_config,
    schema_from_dataclasses,
    schema_path,
    schema_yaml,
    validate_config,
)
from swarmscale.fields import BOUNDS, object_schema, setting, type_hints


@pytest.fixture(scope="module")
def paper_cfg():
    return load_config(["config/config.yaml"])


@pytest.fixture(scope="module")
def schema():
    with schema_path().open() as fh:
        return yaml.safe_load(fh)


def test_paper_defaults_are_table2(paper_cfg):
    study = validate_config(paper_cfg)
    run = study.run("obstacle_avoidance", "dgql", 0)
    assert (run.model.aggregator, run.model.hidden, run.model.layers) == ("gat", 32, 1)
    assert run.model.dropout == 0.1 and run.model.k == 5 and run.model.head_layers == 2
    t = run.train
    assert (t.episodes, t.n_agents, t.lr, t.buffer_capacity, t.batch_size) == (
        1000, 10, 1e-3, 1_000_000, 32)
    assert (t.gamma, t.target_update, t.eps_min, t.eps_decay) == (0.99, 200, 0.01, 1e-3)
    assert run.task.obstacle_radius == 0.2 and run.task.alpha == 2.5
    assert run.task.max_steps == 100
    assert study.seeds == tuple(range(8))
    assert study.evaluate.n_agents == (10, *range(15, 31))


def test_dataclass_defaults_match_paper_yaml(paper_cfg):
    # the dataclass defaults and config.yaml say the same thing (one value, one meaning)
    assert ModelConfig(**paper_cfg["model"]) == ModelConfig()
    assert TrainConfig(**paper_cfg["train"]) == TrainConfig()
    assert EvalConfig(**paper_cfg["evaluate"]) == EvalConfig()
    assert BenchConfig(**paper_cfg["bench"]) == BenchConfig()
    assert ReportConfig(**paper_cfg["report"]) == ReportConfig()


def test_bench_and_report_are_typed(paper_cfg):
    study = validate_config(load_config(["config/config.yaml", "config/smoke.yaml"]))
    assert study.report.seed == paper_cfg["report"]["seed"] and study.report.n_boot == 200
    assert study.report.kde_sizes == (15, 20) and study.report.claims == "config/claims.yaml"
    assert study.bench.n_agents == (10, 20, 40) and study.bench.devices == ("cpu", "cuda")
    assert study.results == "results"
    with pytest.raises(ConfigError, match="report: unknown key"):
        ReportConfig.from_dict({"seeds": 1})
    with pytest.raises(ConfigError, match="bench.devices"):
        BenchConfig.from_dict({"devices": ["tpu"]})


# --- the schema is written from the dataclasses: one declaration per value

CONFIG_CLASSES = (TaskConfig, ModelConfig, TrainConfig, EvalConfig, BenchConfig, ReportConfig,
                  StudySection, AblationsSection, ImportsSection)


def test_committed_schema_is_the_generated_one():
    assert schema_path().read_text() == schema_yaml(), "run `make schema` and commit the file"


def _field_schemas(schema):
    """Section dataclass -> its field schemas in the generated schema."""
    props = schema["properties"]
    task = props["tasks"]["properties"]["obstacle_avoidance"]["properties"]
    return {TaskConfig: {**task, **props["env"]["properties"]},
            ModelConfig: props["model"]["properties"], TrainConfig: props["train"]["properties"],
            EvalConfig: props["evaluate"]["properties"], BenchConfig: props["bench"]["properties"],
            ReportConfig: props["report"]["properties"],
            StudySection: props["study"]["properties"],
            AblationsSection: props["ablations"]["properties"],
            ImportsSection: props["imports"]["properties"]}


def _scalar(schema):
    """The schema of a value itself: of an item of an array, of the non-null branch."""
    while True:
        if "anyOf" in schema:
            schema = schema["anyOf"][0]
        elif schema.get("type") == "array":
            schema = schema["items"]
        elif schema.get("type") == "object" and "additionalProperties" in schema:
            schema = schema["additionalProperties"]
        else:
            return schema


@pytest.mark.parametrize("cls", CONFIG_CLASSES, ids=lambda c: c.__name__)
def test_every_field_is_in_the_schema_with_its_bounds_and_doc(cls):
    schemas = _field_schemas(schema_from_dataclasses())[cls]
    for f in dataclasses.fields(cls):
        if f.name == "name":
            continue
        assert f.name in schemas, f"{cls.__name__}.{f.name} missing from the schema"
        assert schemas[f.name]["description"], f"{cls.__name__}.{f.name} has no doc"
        scalar = _scalar(schemas[f.name])
        for key, (_, keyword) in BOUNDS.items():
            assert scalar.get(keyword) == f.metadata.get(key), (cls.__name__, f.name, key)


def _outside(meta):
    """Values just outside each declared bound."""
    return [{"ge": lambda b: b - 1, "gt": lambda b: b, "le": lambda b: b + 1,
             "lt": lambda b: b}[key](meta[key]) for key in BOUNDS if key in meta]


@pytest.mark.slow
@pytest.mark.parametrize("cls", [ModelConfig, TrainConfig, EvalConfig, BenchConfig, ReportConfig],
                         ids=lambda c: c.__name__)
def test_code_built_configs_get_the_schemas_bounds(paper_cfg, cls):
    """A bound rejects a value both in YAML (the schema) and in code (the dataclass)."""
    section = {ModelConfig: "model", TrainConfig: "train", EvalConfig: "evaluate",
               BenchConfig: "bench", ReportConfig: "report"}[cls]
    hints = type_hints(cls)
    checked = 0
    for f in dataclasses.fields(cls):
        for bad in _outside(f.metadata):
            value = (bad,) if "tuple[" in str(hints[f.name]) and "None" not in str(
                hints[f.name]) else bad
            if "tuple[int, int]" in str(hints[f.name]):
                value = (bad, 10)
            with pytest.raises(ConfigError, match=f.name):
                cls(**{f.name: value})
            cfg = _bad(paper_cfg, (section, f.name), list(value) if isinstance(value, tuple)
                       else value)
            with pytest.raises(ConfigError, match="invalid config"):
                validate_config(cfg)
            checked += 1
    assert checked >= 3


def test_adding_a_field_is_one_declaration():
    """A new training key needs one dataclass field (plus its config.yaml line): the
    schema entry, its bounds, its doc, 'required' and the generic check follow from it."""

    @dataclasses.dataclass(frozen=True)
    class Extended(TrainConfig):
        warm_start: int = setting(3, ge=1)
        """Episodes of warm start before learning."""

    section = object_schema(Extended)
    assert section["properties"]["warm_start"] == {
        "type": "integer", "minimum": 1, "description": "Episodes of warm start before learning."}
    assert "warm_start" in section["required"] and section["additionalProperties"] is False
    assert Extended().warm_start == 3
    with pytest.raises(ConfigError, match="warm_start: must be >= 1, got 0"):
        Extended(warm_start=0)


def test_the_tasks_obstacle_keys_are_required_only_with_an_obstacle(schema):
    tasks = schema["properties"]["tasks"]["properties"]
    assert "obstacle_center" in tasks["obstacle_avoidance"]["required"]
    assert "obstacle_center" not in tasks["go_to_position"]["required"]
    assert {"goal", "spawn_std"} <= set(tasks["go_to_position"]["required"])


def test_epsilon_endpoints():
    t = TrainConfig()
    assert t.epsilon(0) == 1.0
    assert t.epsilon(300) == pytest.approx(0.7408182, abs=1e-6)
    assert t.epsilon(10_000) == 0.01
    authors = TrainConfig(eps_start=0.99, eps_min=0.05, eps_decay=0.01, exploration="joint")
    assert authors.epsilon(0) == 0.99 and authors.epsilon(1000) == 0.05
    lagged = dataclasses.replace(authors, eps_lag=1)
    assert lagged.epsilon(0) == lagged.epsilon(1) == 0.99 and lagged.epsilon(2) < 0.99


def test_schema_mirrors_dataclasses(schema):
    props = schema["properties"]
    assert set(props["model"]["properties"]) == set(MODEL_KEYS)
    assert set(props["train"]["properties"]) == set(TRAIN_KEYS)
    assert set(props["model"]["properties"]["aggregator"]["enum"]) == set(AGGREGATORS)
    task_props = set(props["tasks"]["properties"]["obstacle_avoidance"]["properties"])
    assert task_props | set(props["env"]["properties"]) == set(TASK_KEYS)
    variant = props["variants"]["additionalProperties"]["properties"]
    assert set(variant) == set(MODEL_KEYS) | set(TRAIN_KEYS) | set(TASK_KEYS) | {"tasks"}
    names = [*MODEL_KEYS, *TRAIN_KEYS, *TASK_KEYS]
    assert len(names) == len(set(names)), "variant overrides are flat: names must differ"


def test_every_key_in_config_yaml_is_commented():
    for line in open("config/config.yaml"):
        stripped = line.strip()
        if stripped and not stripped.startswith("#") and ":" in stripped:
            key = stripped.split(":")[0]
            if key.startswith("- "):
                continue
            assert "#" in line or stripped.endswith(":"), f"uncommented key: {line!r}"


def _bad(cfg, path, value):
    cfg = copy.deepcopy(cfg)
    node = cfg
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return cfg


@pytest.mark.parametrize(
    "path,value,needle",
    [
        (("model", "k"), 0, "model.k"),
        (("study", "tasks"), ["go_to_position", "fly_to_moon"], "study.tasks.1"),
        (("evaluate", "n_agents"), [], "evaluate.n_agents"),
        (("evaluate", "n_agents"), [1, 10], "evaluate.n_agents.0"),
        (("model", "aggregator"), "transformer", "model.aggregator"),
        (("variants", "k3"), {"kk": 3}, "'kk' was unexpected"),
        (("env", "drag"), 1.5, "env.drag"),
        (("train", "eps_decay"), -1.0, "train.eps_decay"),
        (("evaluate", "record_episodes"), -1, "evaluate.record_episodes"),
        (("report", "kde_sizes"), [], "report.kde_sizes"),
        (("bench", "devices"), ["tpu"], "bench.devices.0"),
        (("study", "seeds"), [-1], "study.seeds.0"),
    ],
)
def test_bad_config_names_key(paper_cfg, path, value, needle):
    with pytest.raises(ConfigError, match="invalid config") as err:
        validate_config(_bad(paper_cfg, path, value))
    assert needle in str(err.value)


def test_misspelled_key_is_named(paper_cfg):
    cfg = copy.deepcopy(paper_cfg)
    cfg["train"]["epsiodes"] = 10
    with pytest.raises(ConfigError, match="'epsiodes' was unexpected"):
        validate_config(cfg)


def test_unknown_variant_in_study(paper_cfg):
    cfg = copy.deepcopy(paper_cfg)
    cfg["study"]["variants"] = ["dgql", "nope"]
    with pytest.raises(ConfigError, match="study.variants: unknown variant 'nope'"):
        validate_config(cfg)


def test_variant_semantic_error_names_variant(paper_cfg):
    cfg = copy.deepcopy(paper_cfg)
    cfg["variants"]["weird"] = {"eps_min": 0.9, "eps_start": 0.5}
    with pytest.raises(ConfigError, match="variants.weird"):
        validate_config(cfg)


def test_variant_overrides_resolve(paper_cfg):
    cfg = copy.deepcopy(paper_cfg)
    cfg["variants"]["k3"] = {"k": 3, "lr": 5e-4}
    study = validate_config(cfg)
    run = study.run("go_to_position", "k3", 2)
    assert run.model.k == 3 and run.train.lr == 5e-4
    assert dataclasses.replace(run.model, k=5) == study.model
    assert run.hash != study.run("go_to_position", "dgql", 2).hash


def test_run_config_roundtrip(paper_cfg):
    from swarmscale.config import RunConfig

    run = validate_config(paper_cfg).run("obstacle_avoidance", "dgql", 1)
    again = RunConfig.from_dict(run.to_dict())
    assert again == run and again.hash == run.hash


def test_jobs(paper_cfg):
    study = validate_config(paper_cfg)
    n_ablation = len(study.ablation_variants)
    assert "dgql" not in study.ablation_variants and n_ablation == 22
    # three variants change only the obstacle task: not trained for Go-to-Position
    obstacle_only = {v for v in study.ablation_variants
                     if not study.applies("go_to_position", v)}
    assert obstacle_only == {"authors_world", "obstacle_r005", "penalty_surface"}
    assert len(study.train_jobs()) == 2 * 8 + (2 * n_ablation - len(obstacle_only)) * 3
    # learned variants, then baselines with every main seed, at every size
    assert len(study.eval_jobs()) == 17 * len(study.train_jobs()) + 17 * 2 * 2 * 8


def test_smoke_config_validates():
    study = validate_config(load_config(["config/config.yaml", "config/smoke.yaml"]))
    assert study.train.episodes < 100
    assert len(study.ablation_variants) >= 1


@pytest.mark.parametrize("path, value, needle", [
    (("evaluate", "seed"), 900_004, "validation seeds"),       # inside validation's range
    (("evaluate", "seed"), 10_000_500, "train seeds"),          # inside seed 0's training range
    (("train", "validation_seed"), 999_995, "evaluation seeds"),  # reaches into evaluate.seed
])
def test_overlapping_seed_ranges_are_rejected(paper_cfg, path, value, needle):
    cfg = copy.deepcopy(paper_cfg)
    cfg[path[0]][path[1]] = value
    with pytest.raises(ConfigError, match="seed ranges overlap") as err:
        validate_config(cfg)
    assert needle in str(err.value)


def test_seed_ranges_of_the_paper_config_are_disjoint(paper_cfg):
    ranges = validate_config(paper_cfg).seed_ranges()
    assert ranges["evaluation"][0][:2] == (1_000_000, 1_000_032)
    assert ranges["validation"][0][:2] == (900_000, 900_008)
    assert (10_000_000, 10_001_000) in [r[:2] for r in ranges["train"]]


def test_variant_task_overrides_flat_and_per_task(paper_cfg):
    cfg = copy.deepcopy(paper_cfg)
    cfg["variants"]["small_obstacle"] = {"obstacle_radius": 0.05}
    cfg["variants"]["authors_reward"] = {
        "tasks": {"go_to_position": {"reward": "shared"},
                  "obstacle_avoidance": {"penalty_from": "surface", "d_thresh": 1.0}}}
    study = validate_config(cfg)
    assert study.run("obstacle_avoidance", "small_obstacle", 0).task.obstacle_radius == 0.05
    assert study.run("obstacle_avoidance", "dgql", 0).task.obstacle_radius == 0.2
    gtp = study.run("go_to_position", "authors_reward", 0).task
    oa = study.run("obstacle_avoidance", "authors_reward", 0).task
    assert (gtp.reward, oa.reward) == ("shared", "individual")
    assert (oa.penalty_from, oa.d_thresh, gtp.penalty_from) == ("surface", 1.0, "centre")
    assert study.task_config("obstacle_avoidance", "greedy").obstacle_radius == 0.2


@pytest.mark.parametrize("over, needle", [
    ({"tasks": {"go_to_position": {"radius": 1}}}, "variants.v.tasks.go_to_position"),
    ({"tasks": {"nowhere": {"reward": "shared"}}}, "unknown task 'nowhere'"),
    ({"index_feature": True}, "model.n_obs"),
    ({"obs_frame": "ego"}, "obs_frame"),
])
def test_bad_variant_task_overrides_are_named(paper_cfg, over, needle):
    cfg = copy.deepcopy(paper_cfg)
    cfg["variants"]["v"] = over
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(")):
        StudyConfig.from_dict(cfg)


def test_index_feature_with_matching_n_obs(paper_cfg):
    cfg = copy.deepcopy(paper_cfg)
    cfg["variants"]["indexed"] = {"index_feature": True, "n_obs": 7}
    run = validate_config(cfg).run("go_to_position", "indexed", 0)
    assert run.task.n_obs == run.model.n_obs == 7


def test_no_two_variants_of_a_group_are_the_same_experiment(paper_cfg):
    """Every pair in every ablation group differs: in its config, and where only the network
    differs, in the function it computes (Q-values on one input, matched init seed).

    SAGEConv(aggr="mean") and GraphConv(aggr="mean") were one function under two names.
    """
    import torch

    from swarmscale.policy.model import GraphQNetwork

    study = validate_config(paper_cfg)
    from swarmscale.policy.graph import knn_edge_index

    obs = torch.randn(2, 12, 7)  # more agents than any k: k1, k3, k5, k8 see different graphs
    for group, variants in study.ablation_groups.items():
        for task in study.tasks:
            runs = {v: study.run(task, v, 0) for v in variants if study.applies(task, v)}
            q = {}
            for v, run in runs.items():
                torch.manual_seed(0)
                net = GraphQNetwork(run.model).eval()
                x = obs[..., :run.model.n_obs]
                with torch.no_grad():
                    q[v] = net(x.reshape(-1, x.shape[-1]), knn_edge_index(x[..., :2], run.model.k))
            names = list(runs)
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    ra, rb = runs[a], runs[b]
                    assert (ra.task, ra.model, ra.train) != (rb.task, rb.model, rb.train), (
                        f"{group}/{task}: {a} and {b} are the same config")
                    if ra.model != rb.model and (ra.task, ra.train) == (rb.task, rb.train):
                        assert not torch.allclose(q[a], q[b]), (
                            f"{group}/{task}: {a} and {b} compute the same function")


def test_run_identity_is_the_tables_identity_columns(paper_cfg):
    from swarmscale.config import RunConfig
    from swarmscale.tables import TRAIN_SCHEMA

    study = validate_config(paper_cfg)
    ident = study.run("go_to_position", "k3", 2).identity()
    assert list(ident) == TRAIN_SCHEMA.names[:7]
    assert ident == {"task": "go_to_position", "variant": "k3", "seed": 2, "k": 3, "layers": 1,
                     "aggregator": "gat", "n_train": 10}
    greedy = RunConfig(study.task_configs["go_to_position"], study.model, study.train, "greedy", 0)
    assert greedy.identity()["aggregator"] == "none"  # as evaluation builds a baseline's run



def test_nested_study_must_lie_inside_the_study(paper_cfg):
    cfg = copy.deepcopy(paper_cfg)
    cfg["report"]["nested_seeds"] = [0, 1, 2, 3]
    cfg["report"]["nested_episodes"] = 16
    study = validate_config(cfg)
    assert study.report.nested_seeds == (0, 1, 2, 3) and study.report.nested_episodes == 16
    cfg["report"]["nested_seeds"] = [0, 42]
    with pytest.raises(ConfigError, match=r"report.nested_seeds: \[42\] are not in study.seeds"):
        validate_config(cfg)
    cfg["report"]["nested_seeds"] = [0]
    cfg["report"]["nested_episodes"] = 64
    with pytest.raises(ConfigError, match="report.nested_episodes: 64 is more than"):
        validate_config(cfg)
    assert validate_config(paper_cfg).report.nested_seeds is None  # the paper study has none
