import pytest

from swarmscale.cli import main


def test_validate_counts_jobs(capsys):
    assert main(["validate", "--configfile", "config/smoke.yaml"]) == 0
    assert "config OK" in capsys.readouterr().out


@pytest.mark.parametrize(
    "yaml_text,needle",
    [
        ("model: {k: 0}\n", "model.k"),
        ("study: {tasks: [go_to_position, swim]}\n", "study.tasks.1"),
        ("evaluate: {n_agents: []}\n", "evaluate.n_agents"),
        ("train: {epsiodes: 3}\n", "'epsiodes' was unexpected"),
    ],
)
def test_bad_config_is_named_before_any_work(tmp_path, capsys, yaml_text, needle):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml_text)
    assert main(["validate", "--configfile", str(bad)]) == 2
    assert needle in capsys.readouterr().err


def test_missing_config_file(capsys):
    assert main(["validate", "--configfile", "nope.yaml"]) == 2
    assert "config file not found: nope.yaml" in capsys.readouterr().err


def test_unknown_argument_is_rejected():
    with pytest.raises(SystemExit):
        main(["validate", "--bogus"])


def test_bench_subcommands_own_their_flags():
    from swarmscale.cli import build_parser

    parser = build_parser()
    cost = parser.parse_args(["bench", "cost", "--quick", "--device", "cpu", "--threads", "2"])
    assert (cost.name, cost.quick, cost.device, cost.threads) == ("cost", True, ["cpu"], 2)
    assert cost.configfile == ["config/config.yaml"] and cost.out == "results/bench/cost.parquet"
    train = parser.parse_args(["bench", "train", "--episodes", "3", "--configfile", "a.yaml"])
    assert (train.episodes, train.reference_episodes, train.seeds) == (3, 30, 8)
    assert train.config == ["a.yaml"] and not train.child
    ev = parser.parse_args(["bench", "eval", "--sizes", "10", "20", "--policies", "results"])
    assert (ev.sizes, ev.rounds, ev.policies, ev.cores, ev.config) == (
        [10, 20], 2, "results", 2, ["config/config.yaml"])
    with pytest.raises(SystemExit):
        parser.parse_args(["bench", "cost", "--bogus"])

