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
