"""The imports section and the published-policies profile: validation, jobs, missing files."""

from __future__ import annotations

import copy
import dataclasses

import pytest
import torch

from swarmscale.config import (
    ConfigError,
    ImportsSection,
    ModelConfig,
    load_config,
    validate_config,
)

PROFILE = ["config/config.yaml", "config/published_policies.yaml"]


@pytest.fixture(scope="module")
def profile():
    return load_config(PROFILE)


def _study(cfg, **imports):
    cfg = copy.deepcopy(cfg)
    cfg["imports"].update(imports)
    return validate_config(cfg)


def test_the_profile_is_the_authors_protocol_with_their_test_path(profile):
    """Every network, task and training key is config/authors_protocol.yaml's; the test path
    (tie order, grid arithmetic, starts) and the sizes are the profile's own."""
    ours = validate_config(profile)
    theirs = validate_config(load_config(["config/config.yaml", "config/authors_protocol.yaml"]))
    for task in ours.tasks:
        a, b = ours.run(task, "dgql", 0), theirs.run(task, "dgql", 0)
        assert dataclasses.replace(a.model, test_ties="index") == b.model
        assert a.model.test_ties == "topk"
        assert dataclasses.replace(a.task, grid_offsets="float32") == b.task
        assert a.task.grid_offsets == "float64"
        assert a.train == b.train
    assert ours.seeds == theirs.seeds == tuple(range(10))
    assert ours.evaluate.starts == "authors" and theirs.evaluate.starts == "suite"
    assert ours.evaluate.n_agents == (*range(5, 13), *range(15, 31))
    assert ours.evaluate.episodes == theirs.evaluate.episodes == 8


def test_imported_variants_have_policies_but_no_training(profile):
    study = validate_config(profile)
    assert study.is_imported("dgql") and study.train_jobs() == []
    assert len(study.policy_jobs()) == 2 * 10
    assert len(study.eval_jobs()) == (2 * 10 + 2 * 2 * 10) * 24  # dgql + random, greedy
    paper = validate_config(load_config(["config/config.yaml"]))
    assert paper.train_jobs() == paper.policy_jobs() and not paper.is_imported("dgql")


def test_the_file_names(profile, tmp_path):
    study = _study(profile, dir=str(tmp_path))
    assert study.import_source("go_to_position", 3) == tmp_path / "experiment_GoTo-seed_3.pth"
    assert study.import_source("obstacle_avoidance", 0).name == (
        "experiment_ObstacleAvoidance-seed_0.pth")
    own = _study(profile, dir=str(tmp_path), files={"go_to_position": "gtp_{seed}.pt",
                                                     "obstacle_avoidance": "oa_{seed}.pt"})
    assert own.import_source("obstacle_avoidance", 12) == tmp_path / "oa_12.pt"


def test_check_imports_names_every_missing_file(profile, tmp_path):
    with pytest.raises(ConfigError, match=r"imports.dir: required .*--config imports="):
        validate_config(profile).check_imports()
    with pytest.raises(ConfigError, match="is not a directory"):
        _study(profile, dir=str(tmp_path / "nowhere")).check_imports()
    study = _study(profile, dir=str(tmp_path))
    for task, seed in [(t, s) for t in study.tasks for s in study.seeds]:
        if (task, seed) not in {("go_to_position", 4), ("obstacle_avoidance", 9)}:
            torch.save({}, study.import_source(task, seed))
    with pytest.raises(ConfigError) as err:
        study.check_imports()
    text = str(err.value)
    assert "2 policy file(s) missing" in text
    assert "experiment_GoTo-seed_4.pth" in text and "experiment_ObstacleAvoidance-seed_9" in text
    torch.save({}, study.import_source("go_to_position", 4))
    torch.save({}, study.import_source("obstacle_avoidance", 9))
    study.check_imports()  # all there


@pytest.mark.parametrize("change,needle", [
    ({"imports": {"variants": ["k3"]}}, "imports.variants: 'k3' is not a main variant"),
    ({"imports": {"files": {"go_to_position": "gtp.pth"}}},
     "imports.files.go_to_position: a file name with one {seed}"),
    ({"imports": {"files": {"swim": "x_{seed}.pth"}}}, "imports.files: unknown task 'swim'"),
    ({"imports": {"files": {"go_to_position": "g_{seed}.pth"}}},
     "imports.files: no file name for task 'obstacle_avoidance'"),
    ({"model": {"activation": "relu"}},
     "model.activation: the authors' network has 'tanh', this config 'relu'"),
    ({"model": {"head_hidden": 16}}, "model.head_hidden: the authors' lin1"),
    ({"imports": {"formt": "authors"}}, "'formt' was unexpected"),
])
def test_bad_imports_are_named(profile, change, needle):
    cfg = copy.deepcopy(profile)
    for section, values in change.items():
        cfg[section].update(values)
    with pytest.raises(ConfigError) as err:
        validate_config(cfg)
    assert needle in str(err.value)


def test_topk_ties_belong_to_the_authors_test_graph():
    with pytest.raises(ConfigError, match="test_ties: topk is the authors' rule .* needs "
                                          "test_graph: authors"):
        ModelConfig(test_ties="topk")
    assert ModelConfig(test_graph="authors", test_ties="topk").test_ties == "topk"


def test_no_imports_section_means_nothing_imported(profile):
    paper = load_config(["config/config.yaml"])
    del paper["imports"]
    study = validate_config(paper)
    assert study.imports == ImportsSection() and study.imports.variants == ()
    study.check_imports()


def test_config_yaml_states_the_defaults():
    paper = load_config(["config/config.yaml"])
    assert ImportsSection.from_dict(paper["imports"]) == ImportsSection()
    with pytest.raises(ConfigError, match=r"imports: unknown key\(s\) \['dirs'\]"):
        ImportsSection.from_dict({"dirs": "x"})
