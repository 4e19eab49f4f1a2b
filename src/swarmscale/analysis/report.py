"""Report text, provenance and citable artefacts.

* :func:`claims_table` / :func:`write_claims_table`: the claims verdicts as an
  RST list-table or a Markdown table.
* :func:`figure_facts` / :func:`write_captions`: per-figure caption fragments
  (what is plotted, how many seeds and episodes the data holds, the verdicts
  of the claims the figure supports). The committed captions in
  ``report/captions/*.rst`` include these files.
* :func:`provenance_rst` / :func:`write_provenance`: config hash, package
  versions (``importlib.metadata``) and the git commit.
* :func:`write_manifest`: ``results/MANIFEST.tsv`` (path, bytes, sha256, rule,
  config_hash) of every artefact.
* :func:`build_archive`: a deterministic ``.tar.gz`` of the manifest's files
  plus a ``.zenodo.json`` metadata file: sorted members, fixed mtime, uid/gid
  0, gzip header mtime 0, so the same files give the same sha256.
"""

from __future__ import annotations

import csv
import gzip
import html
import io
import json
import logging
import os
import platform
import tarfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from swarmscale.config import config_hash
from swarmscale.tables import PACKAGES, git_commit, package_versions, sha256_file

logger = logging.getLogger(__name__)

__all__ = [
    "MANIFEST_COLUMNS",
    "FIGURE_CLAIMS",
    "REPORT_PACKAGES",
    "ARCHIVE_MTIME",
    "sha256_file",
    "config_hash",
    "claims_table",
    "write_claims_table",
    "figure_facts",
    "write_captions",
    "package_versions",
    "git_commit",
    "provenance_rst",
    "write_provenance",
    "write_manifest",
    "read_manifest",
    "zenodo_metadata",
    "build_archive",
]

MANIFEST_COLUMNS = ("path", "bytes", "sha256", "rule", "config_hash")
REPORT_PACKAGES = PACKAGES
ARCHIVE_MTIME = 315532800  # 1980-01-01T00:00:00Z, the ZIP/reproducible-builds epoch
ARCHIVE_ROOT = "swarmscale-artefacts"
PAPER_DOI = "10.3390/ai6110282"

FIGURE_CLAIMS: dict[str, tuple[str, ...]] = {
    "fig1_cost": (),
    "fig4_training": ("e1_learning_onset_go_to_position", "e2_learning_onset_obstacle",
                      "e3_return_increases", "e4_loss_decreases",
                      "e5_obstacle_variability_shrinks"),
    "fig5_scaling": ("a1_functional_vs_random", "a2_functional_vs_start",
                     "b_distance_increases_with_n", "c1_near_zero_contacts",
                     "c2_near_zero_paper_count", "d_degradation_accelerates"),
    "fig6_kde": ("f_wider_berth_to_obstacle", "g1_more_dispersed_raw",
                 "g2_more_dispersed_per_sqrt_n"),
    "fig7_trajectories": ("f_wider_berth_to_obstacle",),
    "fig_zero_shot": ("a1_functional_vs_random", "b_distance_increases_with_n",
                      "d_degradation_accelerates", "h1_dgql_vs_greedy", "h2_dgql_vs_mlp"),
    "fig_ablation": ("i_receptive_field_limits_scaling",),
}
"""Figure name -> ids of the claims (``config/claims.yaml``) it illustrates."""


# --------------------------------------------------------------------------- small helpers


def _fmt(x: Any, digits: int = 3) -> str:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    return "" if not np.isfinite(v) else f"{v:.{digits}g}"


def _atomic_write_text(path: str | Path, text: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


# --------------------------------------------------------------------------- claims table

VERDICT_COLOURS = {
    "reproduced": "#1a7f37", "not reproduced": "#cf222e", "explained by geometry": "#bc4c00",
    "inconclusive": "#6e7781", "underpowered by design": "#8250df", "not tested": "#afb8c1",
}
"""Background colour of each verdict in the report's claims table."""
VERDICT_ORDER = ("reproduced", "not reproduced", "explained by geometry", "inconclusive",
                 "underpowered by design", "not tested")


def _short_effect(row: Mapping[str, Any]) -> str:
    """``effect [ci_low, ci_high]``, or empty when the row has no effect."""
    if not np.isfinite(float(row.get("effect", np.nan))):
        return ""
    ci = ""
    if np.isfinite(float(row.get("effect_ci_low", np.nan))):
        ci = f" [{_fmt(row['effect_ci_low'])}, {_fmt(row['effect_ci_high'])}]"
    return f"{_fmt(row['effect'])}{ci}"


def _effect_cell(row: Mapping[str, Any]) -> str:
    short = _short_effect(row)
    return f"{row.get('effect_name', '')}: {short}" if short else ""


def _units_cell(row: Mapping[str, Any]) -> str:
    unit = row.get("unit")
    if not isinstance(unit, str) or not unit:
        return ""
    ref = row.get("n_units_reference")
    n = f"{row['n_units']}" + (f" vs {ref}" if ref is not None and not pd.isna(ref) else "")
    return f"{unit}, n = {n}"


def _claim_label(row: Mapping[str, Any]) -> str:
    role = row.get("role", "claim")
    return f"{row['claim_id']} ({row['task']})" + ("" if role == "claim" else f", {role}")


def _verdict_text(row: Mapping[str, Any]) -> str:
    v = row.get("verdict")
    if isinstance(v, str) and v:
        return v
    return str(row.get("outcome", ""))


def _summary_line(claims: pd.DataFrame) -> str:
    rows = claims[claims["role"] == "claim"] if "role" in claims else claims
    counts = rows["verdict"].value_counts()
    parts = [f"{counts[v]} {v}" for v in VERDICT_ORDER if v in counts]
    return f"Claims ({len(rows)} claim rows, one per claim and task): {', '.join(parts)}."


def _sensitivity_html(detail: pd.DataFrame | None, row: Mapping[str, Any]) -> str:
    if detail is None or row.get("test") != "learning_onset" or len(detail) == 0:
        return ""
    sub = detail[(detail["claim_id"] == row["claim_id"]) & (detail["task"] == row["task"])]
    if sub.empty:
        return ""
    lines = ["<table><tr><th>window, threshold</th><th>median onset [CI]</th>"
             "<th>seeds in band</th><th>TOST p</th></tr>"]
    for r in sub.to_dict("records"):
        lines.append(f"<tr><td>{html.escape(str(r['against']))}</td><td>{_fmt(r['effect'], 4)} "
                     f"[{_fmt(r['effect_ci_low'], 4)}, {_fmt(r['effect_ci_high'], 4)}]</td>"
                     f"<td>{_fmt(r['statistic'])} of {r['n_units']}</td>"
                     f"<td>{_fmt(r['p_value'], 2)}</td></tr>")
    lines.append("</table>")
    return "<p>Sensitivity of the onset to its window and threshold:</p>" + "".join(lines)


_GRID = ("display:grid;grid-template-columns:1em minmax(12em,2.6fr) minmax(6em,1.1fr) "
         "minmax(5.5em,0.9fr) minmax(8em,1.7fr) minmax(6em,1fr) minmax(4.5em,0.8fr) "
         "minmax(9em,1.5fr);column-gap:0.6em;align-items:baseline")
_CELL = "white-space:nowrap;overflow:hidden;text-overflow:ellipsis"


def _p_cell(row: Mapping[str, Any]) -> str:
    """The family-adjusted p that decided the row: the opposite direction's when it did."""
    opposite = (row.get("verdict") == "not reproduced"
                or row.get("outcome") == "effect in the opposite direction")
    if opposite:
        return f"{_fmt(row.get('p_opposite_adjusted'), 2)} (opp.)"
    return _fmt(row.get("p_adjusted"), 2)


def _claims_html(claims: pd.DataFrame, detail: pd.DataFrame | None) -> str:
    """One line per row (a ``<summary>`` laid out as a grid), the detail folded below it."""
    head = ["Claim (task, role)", "Test", "Unit (n)", "Effect [95% CI]", "Family",
            "p (Holm)", "Verdict"]
    out = ['<div class="claims" style="font-size:85%;overflow-x:auto">',
           f'<div style="{_GRID};font-weight:bold;border-bottom:1px solid #999">'
           + "".join(f'<span style="{_CELL}">{h}</span>' for h in ["", *head]) + "</div>"]
    for r in claims.to_dict("records"):
        verdict = _verdict_text(r)
        colour = VERDICT_COLOURS.get(verdict)
        badge = (f'<span style="background:{colour};color:white;padding:0 5px;'
                 f'border-radius:3px">{html.escape(verdict)}</span>'
                 if colour else f'<i style="color:#57606a">{html.escape(verdict)}</i>')
        aux = r.get("role", "claim") != "claim"
        label = (f"&#8627; {html.escape(str(r['role']))} ({html.escape(str(r['variant']))})"
                 if aux else f"<b>{html.escape(str(r['claim_id']))}</b> "
                 f"({html.escape(str(r['task']))})")
        cells = [(label, _claim_label(r)), (html.escape(str(r["test"])), str(r["test"])),
                 (html.escape(_units_cell(r)), _units_cell(r)),
                 (html.escape(_short_effect(r)), _effect_cell(r)),
                 (html.escape(str(r.get("family", ""))), str(r.get("family", ""))),
                 (_p_cell(r), "Holm-adjusted within the family"), (badge, verdict)]
        line = "".join(f'<span style="{_CELL}" title="{html.escape(t, quote=True)}">{c}</span>'
                       for c, t in cells)
        body = html.escape(" ".join(str(r.get("detail", "")).split()))
        colour_line = "color:#57606a;" if aux else ""
        out.append(
            f'<details style="border-top:1px solid #eee"><summary style="{_GRID};'
            f'cursor:pointer;{colour_line}padding:2px 0"><span>&#9656;</span>{line}'
            f'</summary><div style="margin:0.3em 0 0.6em 1.6em;max-width:70em">'
            f"<p><b>Claim:</b> {html.escape(str(r.get('claim', '')))}</p>"
            f"<p><b>Effect:</b> {html.escape(_effect_cell(r))}</p><p>{body}</p>"
            f"{_sensitivity_html(detail, r)}</div></details>")
    out.append("</div>")
    return "\n".join(out)


def _compact_html(claims: pd.DataFrame, detail: pd.DataFrame | None) -> str:
    """The claim rows as one short line each (verdict, claim, task, p), for a narrow column."""
    rows = claims[claims["role"] == "claim"] if "role" in claims else claims
    out = ['<div class="claims-compact" style="font-size:90%">']
    for r in rows.to_dict("records"):
        verdict = _verdict_text(r)
        colour = VERDICT_COLOURS.get(verdict, "#6e7781")
        facts = "; ".join(x for x in (
            f"test {r['test']}", _units_cell(r), _effect_cell(r),
            f"family {r.get('family', '')}", f"p (Holm) {_p_cell(r)}") if x)
        out.append(
            f'<details style="border-top:1px solid #eee"><summary style="cursor:pointer;'
            f'white-space:nowrap;overflow:hidden;text-overflow:ellipsis">'
            f'<span style="display:inline-block;width:14em"><span style="background:{colour};'
            f'color:white;padding:0 5px;border-radius:3px">{html.escape(verdict)}</span></span>'
            f"<b>{html.escape(str(r['claim_id']))}</b> ({html.escape(str(r['task']))})</summary>"
            f'<div style="margin:0.3em 0 0.6em 1.2em"><p><b>Claim:</b> '
            f"{html.escape(str(r.get('claim', '')))}</p><p>{html.escape(facts)}.</p>"
            f"<p>{html.escape(' '.join(str(r.get('detail', '')).split()))}</p>"
            f"{_sensitivity_html(detail, r)}</div></details>")
    out.append("</div>")
    return "\n".join(out)


def claims_table(claims: pd.DataFrame, fmt: str = "rst", with_detail: bool = True,
                 detail: pd.DataFrame | None = None) -> str:
    """claims: the ``claims.parquet`` table; returns it for the report, as HTML or Markdown.

    ``"html"``: a standalone page (the report's *Claims* item), one line per
    row: a ``<details>`` element whose summary shows the claim, test, unit and
    n, effect with CI, family, Holm-adjusted p and the coloured verdict
    (auxiliary rows show their outcome), and whose body holds the claim's
    words, the detail and, for the learning-onset claims, the sensitivity grid
    from ``detail``. ``"rst"``: the report's front page, which is a narrow
    column: the claim rows only, one short line each (verdict, claim, task),
    the rest folded, as raw HTML that docutils passes through. ``"md"``: a
    Markdown table of every row.

    Args:
        claims: One row per (claim, task, role) as written by :mod:`swarmscale.analysis.claims`.
        fmt: ``"rst"``, ``"html"`` or ``"md"``.
        with_detail: Add the detail sentence of each row (Markdown only).
        detail: ``claims_detail.parquet`` for the sensitivity grids (optional).

    Returns:
        The text.

    Raises:
        ValueError: For an unknown format.

    """
    if fmt not in ("rst", "md", "html"):
        raise ValueError(f"fmt: expected 'rst', 'html' or 'md', got {fmt!r}")
    summary = _summary_line(claims)
    if fmt == "html":
        return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Claims</title>"
                "</head><body style=\"font-family:sans-serif\">\n"
                f"<h1>Claims and their verdicts</h1>\n<p>{html.escape(summary)}</p>\n"
                f"{_claims_html(claims, detail)}\n</body></html>\n")
    if fmt == "rst":
        body = _compact_html(claims, detail)
        note = ("The full table, with the crowding controls, units, effects and families on "
                "one line per row, is the *Claims* entry of this report "
                "(``report/claims.html`` in the results directory).")
        return (f"{summary} {note}\n\n.. raw:: html\n\n"
                + "\n".join(f"   {line}" for line in body.splitlines()) + "\n")
    header = ["Claim", "Test", "Unit (n)", "Effect [95% CI]", "Family", "p (Holm)", "Verdict"]
    if with_detail:
        header.append("Detail")

    def esc(s: str) -> str:
        return s.replace("|", "\\|").replace("\n", " ")

    lines = [summary, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in claims.to_dict("records"):
        cells = [_claim_label(r), str(r["test"]), _units_cell(r), _effect_cell(r),
                 str(r.get("family", "")), _fmt(r.get("p_adjusted"), 2), _verdict_text(r)]
        if with_detail:
            cells.append(" ".join(str(r.get("detail", "")).split()))
        lines.append("| " + " | ".join(esc(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


def write_claims_table(claims: pd.DataFrame, out_path: str | Path, fmt: str | None = None,
                       detail: pd.DataFrame | None = None) -> Path:
    """Write :func:`claims_table` to ``out_path`` (format from the suffix unless given).

    Args:
        claims: The claims table.
        out_path: ``.rst``, ``.html`` or ``.md`` file.
        fmt: Override the format.
        detail: ``claims_detail.parquet`` (sensitivity grids), optional.

    Returns:
        The written path.

    """
    if fmt is None:
        suffix = Path(out_path).suffix
        fmt = {".md": "md", ".html": "html"}.get(suffix, "rst")
    return _atomic_write_text(out_path, claims_table(claims, fmt, detail=detail))


# --------------------------------------------------------------------------- captions


def _count(df: pd.DataFrame | None, col: str) -> int:
    return 0 if df is None or col not in df else int(df[col].nunique())


def _episodes_per_cell(df: pd.DataFrame, keys: list[str]) -> str:
    if df is None or len(df) == 0:
        return "0"
    per = df.groupby(keys)["episode"].nunique()
    lo, hi = int(per.min()), int(per.max())
    return str(lo) if lo == hi else f"{lo}-{hi}"


def _sizes(df: pd.DataFrame | None) -> str:
    if df is None or "n_agents" not in df or len(df) == 0:
        return "none"
    return ", ".join(str(int(n)) for n in sorted(df["n_agents"].unique()))


def _verdict_lines(claims: pd.DataFrame | None, ids: Iterable[str]) -> list[str]:
    ids = list(ids)
    if not ids:
        return []
    if claims is None or len(claims) == 0:
        return ["Claims: not evaluated."]
    lines = ["Claims this figure supports (``stats/claims.parquet``; the crowding "
             "controls and the detail are in the claims table):", ""]
    sub = claims[claims["claim_id"].isin(ids)]
    if "role" in sub:
        sub = sub[sub["role"] == "claim"]
    for r in sub.to_dict("records"):
        effect = _effect_cell(r)
        lines.append(f"- **{r['claim_id']}** ({r['task']}): *{r['verdict']}*"
                     + (f"; {effect}" if effect else "")
                     + (f", p (Holm in family {r['family']}) = {_fmt(r['p_adjusted'], 2)}"
                        if "family" in r and np.isfinite(float(r.get("p_adjusted", np.nan)))
                        else "") + ".")
    if sub.empty:
        lines.append("- none of " + ", ".join(ids) + " is in the claims table")
    return lines


def figure_facts(name: str, tables: Mapping[str, pd.DataFrame | None],
                 claims: pd.DataFrame | None = None, variant: str = "dgql") -> str:
    """Caption fragment (RST) for figure ``name`` with numbers read from the tables.

    Args:
        name: Figure name (a key of :data:`FIGURE_CLAIMS`).
        tables: ``{"train"|"eval"|"positions"|"bench": DataFrame}``.
        claims: The claims table (verdicts), optional.
        variant: The paper policy's variant name.

    Returns:
        RST text: what is plotted, seed/episode counts, claim verdicts.

    """
    def pick(key: str) -> pd.DataFrame | None:
        df = tables.get(key)
        if df is None or "variant" not in df:
            return df
        return df[df["variant"] == variant]

    text: list[str] = []
    if name == "fig1_cost":
        b = tables.get("bench")
        if b is None or len(b) == 0:
            text.append("No cost benchmark rows.")
        else:
            fits = []
            keys = [c for c in ("path", "method", "device") if c in b]
            if "fit_r2" in b:
                for key, g in b.groupby(keys):
                    key = key if isinstance(key, tuple) else (key,)
                    fits.append(f"{' / '.join(map(str, key))}: R^2 = {_fmt(g['fit_r2'].iloc[0])}")
            text.append(
                f"Median forward-pass time of {len(b)} benchmark configurations "
                f"(N = {_sizes(b)}; d = {', '.join(map(str, sorted(b['hidden'].unique())))}; "
                f"k = {', '.join(map(str, sorted(b['k'].unique())))}) against the fitted "
                f"theory a K (N d^2 + E d) + b. "
                + ("Fit: " + "; ".join(fits) + "." if fits else "")
            )
    elif name == "fig4_training":
        t = pick("train")
        if t is None or len(t) == 0:
            text.append(f"No training rows for {variant}.")
        for task, g in ([] if t is None else t.groupby("task")):
            text.append(f"{task}: {_count(g, 'seed')} seeds x {_count(g, 'episode')} episodes; "
                        "line = mean over seeds, band = 95% bootstrap CI over seeds.")
    elif name in ("fig5_scaling", "fig_zero_shot", "fig_ablation"):
        e = tables.get("eval") if name != "fig5_scaling" else pick("eval")
        if e is None or len(e) == 0:
            text.append("No evaluation rows.")
        else:
            for (task, v), g in e.groupby(["task", "variant"]):
                text.append(f"{task} / {v}: {_count(g, 'seed')} seeds, N = {_sizes(g)}, "
                            f"{_episodes_per_cell(g, ['seed', 'n_agents'])} episodes per "
                            "(seed, N).")
            if name == "fig5_scaling":
                text.append("Each box: one value per seed, the seed's mean over its episodes. "
                            "Collisions: paper count (centre distance <= R) and contact count "
                            "(<= R + agent radius + margin).")
            else:
                text.append("Lines: interquartile mean over all (seed, episode) values; bands: "
                            "95% seed-level bootstrap CI; dotted: N_train and 2 x N_train.")
    elif name in ("fig6_kde", "fig7_trajectories"):
        p = pick("positions")
        if p is None or len(p) == 0:
            text.append("No recorded positions.")
        else:
            for task, g in p.groupby("task"):
                text.append(f"{task}: N = {_sizes(g)}; {_count(g, 'seed')} seeds, "
                            f"{_episodes_per_cell(g, ['seed', 'n_agents'])} recorded episodes "
                            f"per (seed, N), {_count(g, 'step')} steps.")
            text.append("KDE of all recorded positions (pooled over seeds, episodes, steps and "
                        "agents)." if name == "fig6_kde" else
                        "One episode per N (the first recorded seed and episode).")
    else:
        text.append(f"Figure {name}.")
    lines = [" ".join(t.split()) for t in text]
    body = "\n\n".join(lines)
    verdicts = _verdict_lines(claims, FIGURE_CLAIMS.get(name, ()))
    return body + ("\n\n" + "\n".join(verdicts) if verdicts else "") + "\n"


def write_captions(tables: Mapping[str, pd.DataFrame | None], claims: pd.DataFrame | None,
                   out_dir: str | Path, names: Iterable[str] | None = None) -> list[Path]:
    """Write ``<out_dir>/<figure>.rst`` caption fragments for every figure.

    Args:
        tables: The result tables.
        claims: The claims table.
        out_dir: Output directory (e.g. ``results/report/captions``).
        names: Figures (default: every key of :data:`FIGURE_CLAIMS`).

    Returns:
        The written paths.

    """
    out = []
    for name in names or FIGURE_CLAIMS:
        out.append(_atomic_write_text(Path(out_dir) / f"{name}.rst",
                                      figure_facts(name, tables, claims)))
    return out


# --------------------------------------------------------------------------- provenance


def provenance_rst(config: Mapping[str, Any], table_hashes: Mapping[str, str] | None = None,
                   commit: str | None = None) -> str:
    """Provenance block (RST field list) for the report.

    Args:
        config: The run config (hashed with :func:`config_hash`).
        table_hashes: ``{table name: swarmscale.config_hash}`` read from the
            tables' Parquet metadata, listed so a mismatch is visible.
        commit: Git commit (default: :func:`git_commit`).

    Returns:
        RST text.

    """
    h = config_hash(config)
    lines = [
        f":config hash: ``{h}``",
        f":git commit: ``{commit or git_commit()}``",
        f":python: {platform.python_version()}",
        f":bootstrap: seed {(config.get('report') or {}).get('seed', 'unset')}, "
        f"{(config.get('report') or {}).get('n_boot', 'unset')} replicates",
    ]
    for name, th in sorted((table_hashes or {}).items()):
        note = "" if th == h else " (differs from the report's config hash)"
        lines.append(f":{name} table config hash: ``{th}``{note}")
    lines.append(":packages: " + ", ".join(f"{k} {v}" for k, v in package_versions().items()))
    return "\n".join(lines) + "\n"


def write_provenance(config: Mapping[str, Any], out_path: str | Path,
                     table_paths: Mapping[str, str | Path] | None = None) -> Path:
    """Write :func:`provenance_rst` to ``out_path``, reading the tables' config hashes.

    Args:
        config: The run config.
        out_path: Output ``.rst`` file.
        table_paths: ``{name: parquet path}``; their ``swarmscale.config_hash``
            metadata is listed when present.

    Returns:
        The written path.

    """
    import pyarrow.parquet as pq

    hashes = {}
    for name, path in (table_paths or {}).items():
        try:
            meta = pq.read_schema(path).metadata or {}
        except (OSError, ValueError):
            continue
        if b"swarmscale.config_hash" in meta:
            hashes[name] = meta[b"swarmscale.config_hash"].decode()
    return _atomic_write_text(out_path, provenance_rst(config, hashes))


# --------------------------------------------------------------------------- manifest


def write_manifest(paths: Iterable[str | Path], producing_rule: Mapping[str, str],
                   config_hash: str, out_tsv: str | Path) -> pd.DataFrame:
    """Write ``MANIFEST.tsv`` (path, bytes, sha256, rule, config_hash), one row per file.

    Args:
        paths: Files to list (relative paths are kept as given, rows sorted by path).
        producing_rule: ``{path: rule name}``; a path not in it gets ``"unknown"``.
        config_hash: Config hash of the run.
        out_tsv: Output path (``results/MANIFEST.tsv``).

    Returns:
        The manifest as a DataFrame.

    Raises:
        FileNotFoundError: If a listed file does not exist.

    """
    rules = {str(k): v for k, v in producing_rule.items()}
    rows = []
    for p in sorted({str(p) for p in paths}):
        if not Path(p).is_file():
            raise FileNotFoundError(f"manifest: listed file {p} does not exist")
        rows.append({"path": p, "bytes": Path(p).stat().st_size, "sha256": sha256_file(p),
                     "rule": rules.get(p, "unknown"), "config_hash": config_hash})
    out = Path(out_tsv)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=MANIFEST_COLUMNS, delimiter="\t", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, out)
    logger.info("wrote %s (%d files)", out, len(rows))
    return pd.DataFrame(rows, columns=list(MANIFEST_COLUMNS))


def read_manifest(path: str | Path) -> pd.DataFrame:
    """Read ``MANIFEST.tsv`` back (columns :data:`MANIFEST_COLUMNS`)."""
    df = pd.read_csv(path, sep="\t", dtype={"path": str, "sha256": str, "rule": str,
                                             "config_hash": str})
    missing = set(MANIFEST_COLUMNS) - set(df.columns)
    if missing:
        raise ValueError(f"{path}: manifest lacks columns {sorted(missing)}")
    return df


# --------------------------------------------------------------------------- archive


def zenodo_metadata(config_hash: str, version: str | None = None,
                    commit: str | None = None) -> dict[str, Any]:
    """``.zenodo.json``-style metadata of the artefact bundle (no dates: deterministic).

    Args:
        config_hash: Config hash of the run.
        version: swarmscale version (default: installed version).
        commit: Git commit (default: :func:`git_commit`).

    Returns:
        A JSON-serialisable dict.

    """
    version = version or package_versions(["swarmscale"])["swarmscale"]
    return {
        "title": "swarmscale artefacts: regenerated results of 'Scaling Swarm Coordination "
                 "with GNNs - How Far Can We Go?'",
        "upload_type": "dataset",
        "description": "Tables, statistical claim checks and figures regenerated by the "
                       "swarmscale Snakemake workflow; every file is listed with its sha256 "
                       "in MANIFEST.tsv.",
        "creators": [{"name": "swarmscale developers"}],
        "version": version,
        "license": "MIT",
        "keywords": ["multi-agent reinforcement learning", "graph neural networks",
                     "swarm robotics", "zero-shot scalability", "reproducibility"],
        "related_identifiers": [
            {"identifier": PAPER_DOI, "relation": "isSupplementTo", "scheme": "doi",
             "resource_type": "publication-article"},
        ],
        "notes": f"config hash {config_hash}; git commit {commit or git_commit()}",
    }


def _tarinfo(name: str, size: int) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.size = size
    info.mtime = ARCHIVE_MTIME
    info.mode = 0o644
    info.uid = info.gid = 0
    info.uname = info.gname = ""
    info.type = tarfile.REGTYPE
    return info


def build_archive(manifest: str | Path | pd.DataFrame, out_tar_gz: str | Path,
                  metadata: Mapping[str, Any], verify: bool = True) -> str:
    """Bundle the manifest's files and a ``.zenodo.json`` into a deterministic tarball.

    Members live under ``swarmscale-artefacts/``: each listed file at its
    manifest path, ``MANIFEST.tsv`` (when ``manifest`` is a path) and
    ``.zenodo.json`` (``metadata``, sorted keys). Members are sorted by name,
    with mtime :data:`ARCHIVE_MTIME`, mode 0644, uid/gid 0 and empty owner
    names; the gzip header has mtime 0 and no file name. The same inputs give
    the same bytes, hence the same sha256.

    Args:
        manifest: ``MANIFEST.tsv`` path or its DataFrame.
        out_tar_gz: Output path.
        metadata: Zenodo-style metadata (see :func:`zenodo_metadata`).
        verify: Check every file's size and sha256 against the manifest first.

    Returns:
        The sha256 of the written archive.

    Raises:
        ValueError: If a file no longer matches its manifest row.

    """
    df = manifest if isinstance(manifest, pd.DataFrame) else read_manifest(manifest)
    members: dict[str, bytes | Path] = {}
    for r in df.to_dict("records"):
        p = Path(r["path"])
        if verify and (p.stat().st_size != int(r["bytes"]) or sha256_file(p) != r["sha256"]):
            raise ValueError(f"archive: {p} changed since the manifest was written")
        members[f"{ARCHIVE_ROOT}/{Path(r['path']).as_posix().lstrip('/')}"] = p
    if not isinstance(manifest, pd.DataFrame):
        members[f"{ARCHIVE_ROOT}/MANIFEST.tsv"] = Path(manifest)
    members[f"{ARCHIVE_ROOT}/.zenodo.json"] = (
        json.dumps(dict(metadata), sort_keys=True, indent=2, ensure_ascii=False) + "\n"
    ).encode()
    out = Path(out_tar_gz)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as raw:
        with gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=9) as gz:
            with tarfile.open(fileobj=gz, mode="w", format=tarfile.PAX_FORMAT) as tar:
                for name in sorted(members):
                    src = members[name]
                    data = src if isinstance(src, bytes) else Path(src).read_bytes()
                    tar.addfile(_tarinfo(name, len(data)), io.BytesIO(data))
    os.replace(tmp, out)
    digest = sha256_file(out)
    logger.info("wrote %s (%d members, sha256 %s)", out, len(members), digest)
    return digest
