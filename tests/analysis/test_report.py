import hashlib
import json
import tarfile
from pathlib import Path

import pandas as pd
import pytest
import yaml
from _synthetic import bench_table, eval_table, positions_table, train_table

from swarmscale.analysis import claims, report

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")


@pytest.fixture(scope="module")
def claims_and_detail():
    return claims.evaluate_claims(ROOT / "config" / "claims.yaml",
                                  {"eval": eval_table(episodes=6),
                                   "train": train_table(seeds=tuple(range(8)))})


@pytest.fixture(scope="module")
def claims_df(claims_and_detail):
    return claims_and_detail[0]


def _files(tmp_path, n=3):
    paths = []
    for i in range(n):
        p = tmp_path / "results" / f"f{i}.bin"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(bytes(range(i, i + 50)))
        paths.append(p)
    return paths


def test_manifest_checksum_changes_with_one_byte(tmp_path):
    paths = _files(tmp_path)
    rules = {str(paths[0]): "figures"}
    m1 = report.write_manifest(paths, rules, "abc123", tmp_path / "MANIFEST.tsv")
    assert list(m1.columns) == list(report.MANIFEST_COLUMNS)
    assert m1.loc[0, "sha256"] == hashlib.sha256(paths[0].read_bytes()).hexdigest()
    assert m1.loc[0, "rule"] == "figures" and m1.loc[1, "rule"] == "unknown"
    assert (m1["bytes"] == 50).all()
    back = report.read_manifest(tmp_path / "MANIFEST.tsv")
    pd.testing.assert_frame_equal(back, m1, check_dtype=False)
    data = bytearray(paths[1].read_bytes())
    data[10] ^= 0x01
    paths[1].write_bytes(bytes(data))
    m2 = report.write_manifest(paths, rules, "abc123", tmp_path / "MANIFEST.tsv")
    assert m2.loc[1, "sha256"] != m1.loc[1, "sha256"]
    assert m2.loc[0, "sha256"] == m1.loc[0, "sha256"]
    with pytest.raises(FileNotFoundError, match="does not exist"):
        report.write_manifest([tmp_path / "nope"], {}, "x", tmp_path / "M.tsv")


def test_archive_is_deterministic(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    paths = [p.relative_to(tmp_path) for p in _files(tmp_path)]
    report.write_manifest(paths, {}, "h", "results/MANIFEST.tsv")
    meta = report.zenodo_metadata("h", version="0.1.0", commit="deadbeef")
    d1 = report.build_archive("results/MANIFEST.tsv", "a1.tar.gz", meta)
    # touching files (new mtimes) must not change the archive
    for p in paths:
        p.touch()
    d2 = report.build_archive("results/MANIFEST.tsv", "a2.tar.gz", meta)
    assert d1 == d2
    assert Path("a1.tar.gz").read_bytes() == Path("a2.tar.gz").read_bytes()
    with tarfile.open("a1.tar.gz") as tar:
        names = tar.getnames()
        assert names == sorted(names)
        assert "swarmscale-artefacts/.zenodo.json" in names
        assert "swarmscale-artefacts/MANIFEST.tsv" in names
        assert all(m.mtime == report.ARCHIVE_MTIME and m.uid == 0 for m in tar.getmembers())
        z = json.load(tar.extractfile("swarmscale-artefacts/.zenodo.json"))
        assert z["related_identifiers"][0]["identifier"] == "10.3390/ai6110282"
    # a file changed after the manifest: refuse
    paths[0].write_bytes(b"changed")
    with pytest.raises(ValueError, match="changed since the manifest"):
        report.build_archive("results/MANIFEST.tsv", "a3.tar.gz", meta)


def test_claims_page_has_one_folded_line_per_row(claims_and_detail, tmp_path):
    claims_df, detail = claims_and_detail
    page = report.claims_table(claims_df, "html", detail=detail)
    assert page.startswith("<!DOCTYPE html>") and page.count("<details ") == len(claims_df)
    assert page.count("<tr>") == 10  # the e1 sensitivity grid: header and 3 x 3 cells
    for word in ("explained by geometry", "reproduced", "negative control", "difference",
                 "seeds, n = 4", "episodes, n = 6", "b_degradation", "exploratory"):
        assert word in page, word
    assert report.VERDICT_COLOURS["explained by geometry"] in page
    assert "Sensitivity of the onset" in page and "window=50, threshold=0.5" in page
    out = report.write_claims_table(claims_df, tmp_path / "claims.html", detail=detail)
    assert out.read_text() == page


def test_claims_front_page_rst_renders(claims_and_detail, tmp_path):
    from docutils.core import publish_parts

    claims_df, detail = claims_and_detail
    rst = report.claims_table(claims_df, "rst", detail=detail)
    html = publish_parts(rst, writer_name="html", settings_overrides={"report_level": 2,
                                                                      "halt_level": 2})["body"]
    n_claim_rows = int((claims_df["role"] == "claim").sum())
    assert html.count("<details ") == n_claim_rows  # the claim rows, one short line each
    assert html.startswith("<p>Claims (") and f"({n_claim_rows} claim rows" in html
    assert "report/claims.html" in html
    md = report.claims_table(claims_df, "md")
    assert md.count("\n|") == len(claims_df) + 2  # header, rule, one line per row
    out = report.write_claims_table(claims_df, tmp_path / "claims.md")
    assert out.read_text().startswith("Claims (")
    with pytest.raises(ValueError, match="fmt"):
        report.claims_table(claims_df, "pdf")


def test_captions_state_counts_and_verdicts(claims_df, tmp_path):
    from docutils.core import publish_parts

    tables = {"eval": eval_table(episodes=6), "train": train_table(episodes=30),
              "positions": positions_table(steps=3), "bench": bench_table()}
    paths = report.write_captions(tables, claims_df, tmp_path)
    assert {p.stem for p in paths} == set(report.FIGURE_CLAIMS)
    fig5 = (tmp_path / "fig5_scaling.rst").read_text()
    assert "4 seeds" in fig5 and "6 episodes per (seed, N)" in fig5
    assert "b_distance_increases_with_n" in fig5 and "reproduced" in fig5
    assert "negative control" not in fig5  # captions list the claim rows only
    assert "30 episodes" in (tmp_path / "fig4_training.rst").read_text()
    for p in paths:
        publish_parts(p.read_text(), writer_name="html",
                      settings_overrides={"report_level": 2, "halt_level": 2})


def test_provenance_block(tmp_path):
    cfg = {"report": {"seed": 1, "n_boot": 10}, "model": {"k": 5}}
    text = report.provenance_rst(cfg, {"eval": "ffff"}, commit="abc")
    assert report.config_hash(cfg) in text
    assert "numpy" in text and "``abc``" in text and "differs" in text
    assert report.config_hash(cfg) == report.config_hash({"model": {"k": 5}, **cfg})
    out = report.write_provenance(cfg, tmp_path / "prov.rst", {"missing": tmp_path / "x.parquet"})
    assert out.read_text().startswith(":config hash:")


def test_citation_cff_parses():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"].startswith("1.2")
    assert cff["version"] == "0.1.0"
    paper = cff["references"][0]
    assert paper["doi"] == "10.3390/ai6110282"
    assert [a["family-names"] for a in paper["authors"]] == ["Aguzzi", "Domini", "Venturini",
                                                              "Viroli"]
