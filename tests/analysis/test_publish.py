"""The manifest lists every artefact with its checksum; the archive is byte-reproducible."""

import hashlib
import json
import tarfile
from pathlib import Path

import pandas as pd
import pytest
import yaml

from swarmscale.analysis import publish

ROOT = Path(__file__).resolve().parents[2]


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
    m1 = publish.write_manifest(paths, rules, "abc123", tmp_path / "MANIFEST.tsv")
    assert list(m1.columns) == list(publish.MANIFEST_COLUMNS)
    assert m1.loc[0, "sha256"] == hashlib.sha256(paths[0].read_bytes()).hexdigest()
    assert m1.loc[0, "rule"] == "figures" and m1.loc[1, "rule"] == "unknown"
    assert (m1["bytes"] == 50).all()
    back = publish.read_manifest(tmp_path / "MANIFEST.tsv")
    pd.testing.assert_frame_equal(back, m1, check_dtype=False)
    data = bytearray(paths[1].read_bytes())
    data[10] ^= 0x01
    paths[1].write_bytes(bytes(data))
    m2 = publish.write_manifest(paths, rules, "abc123", tmp_path / "MANIFEST.tsv")
    assert m2.loc[1, "sha256"] != m1.loc[1, "sha256"]
    assert m2.loc[0, "sha256"] == m1.loc[0, "sha256"]
    with pytest.raises(FileNotFoundError, match="does not exist"):
        publish.write_manifest([tmp_path / "nope"], {}, "x", tmp_path / "M.tsv")


def test_archive_is_deterministic(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    paths = [p.relative_to(tmp_path) for p in _files(tmp_path)]
    publish.write_manifest(paths, {}, "h", "results/MANIFEST.tsv")
    meta = publish.zenodo_metadata("h", version="0.1.0", commit="deadbeef")
    d1 = publish.build_archive("results/MANIFEST.tsv", "a1.tar.gz", meta)
    # touching files (new mtimes) must not change the archive
    for p in paths:
        p.touch()
    d2 = publish.build_archive("results/MANIFEST.tsv", "a2.tar.gz", meta)
    assert d1 == d2
    assert Path("a1.tar.gz").read_bytes() == Path("a2.tar.gz").read_bytes()
    with tarfile.open("a1.tar.gz") as tar:
        names = tar.getnames()
        assert names == sorted(names)
        assert "swarmscale-artefacts/.zenodo.json" in names
        assert "swarmscale-artefacts/MANIFEST.tsv" in names
        assert all(m.mtime == publish.ARCHIVE_MTIME and m.uid == 0 for m in tar.getmembers())
        z = json.load(tar.extractfile("swarmscale-artefacts/.zenodo.json"))
        assert z["related_identifiers"][0]["identifier"] == "10.3390/ai6110282"
    # a file changed after the manifest: refuse
    paths[0].write_bytes(b"changed")
    with pytest.raises(ValueError, match="changed since the manifest"):
        publish.build_archive("results/MANIFEST.tsv", "a3.tar.gz", meta)


def test_citation_cff_parses():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"].startswith("1.2")
    assert cff["version"] == "0.1.0"
    paper = cff["references"][0]
    assert paper["doi"] == "10.3390/ai6110282"
    assert [a["family-names"] for a in paper["authors"]] == ["Aguzzi", "Domini", "Venturini",
                                                              "Viroli"]
