"""The whole DAG on config/smoke.yaml, end to end, and dry runs of the paper DAG."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from mcap.reader import make_reader

from conftest import SMOKE, copy_workflow, planned_jobs, snakemake
from swarmscale.config import load_config, validate_config

pytestmark = pytest.mark.e2e
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def dry_copy(tmp_path_factory) -> Path:
    return copy_workflow(tmp_path_factory.mktemp("dry") / "wf")


def test_paper_dry_run_lists_every_variant(dry_copy):
    proc = snakemake(dry_copy, "-n", "--cores", "2")
    study = validate_config(load_config([ROOT / "config/config.yaml"]))
    counts = planned_jobs(proc)
    # three ablation variants change only the obstacle task and are not run for the other
    pairs = [(t, v) for t in study.tasks for v in study.ablation_variants if study.applies(t, v)]
    assert len(pairs) == 22 * 2 - 3
    assert len(study.train_jobs()) == 16 + len(pairs) * 3  # trained (task, variant, seed)
    # one job per (task, variant) trains all its seeds; scale-aware seeds train one per job
    stacked = [(t, v) for t, v in pairs if study.resolve(v)[1].n_agents_range is None]
    assert counts["train"] == 2 * len(study.variants) == 2
    assert counts["train_ablation"] == len(stacked) == 2 * 21 - 3
    assert counts["train_seed"] == 2 * len(study.ablation_seeds) == 6  # scale_aware
    text = proc.stdout + proc.stderr
    for variant in [*study.variants, *study.ablation_variants]:
        assert f"variant={variant}/" in text, variant
    assert counts["ablation_group"] == len(study.ablation_groups)


def test_smoke_dry_run(dry_copy):
    counts = planned_jobs(snakemake(dry_copy, "-n", *SMOKE))
    assert counts["train"] == 2 and counts["train_ablation"] == 2  # dgql, k3; two tasks


def test_added_variant_appears_in_dag(dry_copy, tmp_path):
    extra = tmp_path / "extra.yaml"
    extra.write_text(
        "variants:\n  wide64: {hidden: 64}\n"
        "ablations:\n  groups:\n    width: [dgql, wide64]\n  run: [width]\n"
    )
    proc = snakemake(dry_copy, "-n", *SMOKE, "--configfile", "config/smoke.yaml", str(extra))
    text = proc.stdout + proc.stderr
    assert "variant=wide64/" in text and "group=width" in text


@pytest.mark.parametrize(
    "yaml_text,needle",
    [
        ("model: {k: 0}\n", "k"),
        ("study: {tasks: [go_to_position, swim]}\n", "swim"),
        ("evaluate: {n_agents: []}\n", "n_agents"),
        ("train: {epsiodes: 3}\n", "epsiodes"),
        ("variants: {k3: {kk: 3}}\n", "kk"),
    ],
)
def test_bad_config_fails_before_any_job(dry_copy, tmp_path, yaml_text, needle):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml_text)
    proc = snakemake(dry_copy, "-n", "--cores", "2", "--configfile", str(bad), check=False)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert needle in text
    assert "jobid" not in text and not (dry_copy / "results").exists()


# --------------------------------------------------------------------------- the smoke run


def test_tables_read_back(smoke_run):
    t = smoke_run / "results/tables"
    ev = pq.read_table(t / "eval.parquet").to_pandas()
    tr = pq.read_table(t / "train.parquet").to_pandas()
    study = validate_config(load_config([ROOT / "config/config.yaml", ROOT / "config/smoke.yaml"]))
    assert set(ev["variant"]) == {"dgql", "k3", "random", "greedy"}
    assert set(ev["n_agents"]) == set(study.evaluate.n_agents)
    per_job = ev.groupby(["task", "variant", "seed", "n_agents"]).size()
    assert (per_job == study.evaluate.episodes).all()
    assert len(tr) == len(study.train_jobs()) * study.train.episodes
    assert pq.read_metadata(t / "eval.parquet").metadata  # provenance present
    for col in ("task", "variant", "seed", "k", "layers", "aggregator", "n_train"):
        assert ev[col].notna().all() and tr[col].notna().all()


def test_mcap_files_decode_with_the_official_schemas(smoke_run):
    from mcap_protobuf.decoder import DecoderFactory

    files = sorted((smoke_run / "results/eval").rglob("trajectories.mcap"))
    assert files
    with files[0].open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        names = {s.name for s in summary.schemas.values()}
        assert names == {"foxglove.SceneUpdate", "foxglove.PosesInFrame"}
        count = 0
        for _schema, _channel, _message, msg in reader.iter_decoded_messages():
            assert type(msg).__name__ in ("SceneUpdate", "PosesInFrame")
            count += 1
        assert count == sum(summary.statistics.channel_message_counts.values()) > 0
        assert any(m.name for m in reader.iter_metadata())


def test_claims_and_report(smoke_run):
    from swarmscale.analysis.claims import OUTCOMES, SUMMARY_COLUMNS, VERDICTS

    claims = pd.read_parquet(smoke_run / "results/stats/claims.parquet")
    assert list(claims.columns) == SUMMARY_COLUMNS
    rows = claims[claims["role"] == "claim"]
    assert len(rows) >= 8 and set(rows["verdict"]) <= set(VERDICTS)
    assert set(claims["outcome"]) <= set(OUTCOMES)
    # every claim about change with N carries the greedy control and the paired difference
    controls = claims[claims["role"] == "negative control"]
    assert set(controls["variant"]) == {"greedy"}
    assert len(controls) == len(claims[claims["role"] == "difference"]) > 0
    # no row compares learned policies with episodes as the unit
    assert set(claims.loc[claims["unit"] == "episodes", "variant"]) <= {"greedy"}
    # two seeds: the exact tests say so instead of "inconclusive"
    e3 = rows[rows["claim_id"] == "e3_return_increases"]
    assert set(e3["verdict"]) == {"underpowered by design"}
    assert (e3["min_attainable_p"] == 0.25).all()
    assert not rows["detail"].str.contains("test failed on this data").any()
    figures = smoke_run / "results/figures"
    for stem in ("fig1_cost", "fig4_training", "fig5_scaling", "fig6_kde", "fig7_trajectories",
                 "fig_zero_shot", "ablation_smoke_k"):
        for ext in ("pdf", "png"):
            assert (figures / f"{stem}.{ext}").stat().st_size > 1000, stem
    html = (smoke_run / "results/report.html").read_text(errors="replace")
    assert "fig_zero_shot" in html
    assert "underpowered by design" in html  # the claims table made it into the report
    assert (smoke_run / "results/stats/ablation/group=smoke_k/summary.html").exists()


def test_manifest_lists_report_inputs(smoke_run):
    manifest = pd.read_csv(smoke_run / "results/MANIFEST.tsv", sep="\t")
    listed = set(manifest["path"])
    for name in ("train", "eval", "positions", "bench"):
        assert f"results/tables/{name}.parquet" in listed
    assert manifest["sha256"].str.fullmatch(r"[0-9a-f]{64}").all()


def test_snakemake_lint_is_quiet_but_for_conda(dry_copy):
    proc = snakemake(dry_copy, "--lint", check=False)
    lints = {ln.strip() for ln in proc.stdout.splitlines() if ln.strip().startswith("* ")}
    assert lints <= {"* Specify a conda environment or container for each rule.:"}, lints


def test_slurm_profile_sizes_exactly_the_dag_rules(dry_copy):
    import yaml

    proc = snakemake(dry_copy, "--list-rules")
    rules = {ln.strip() for ln in proc.stdout.splitlines() if ln.strip()} - {"all"}
    profile = yaml.safe_load((ROOT / "workflow/profiles/slurm/config.yaml").read_text())
    sized = set(profile["set-resources"])
    assert sized - rules == set(), "set-resources names rules that do not exist (ignored silently)"
    assert rules - sized == set(), "rules without Slurm resources"
