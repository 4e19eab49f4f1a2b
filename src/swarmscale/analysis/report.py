"""Report text: the claims table, the figures' caption facts, provenance.

* :func:`claims_table` / :func:`write_claims_table`: the claims verdicts as an
  HTML page, the report's RST front page or a Markdown table.
* :func:`caption_facts` / :func:`write_captions`: per-figure caption fragments
  (the figure module's ``facts()``: what is plotted, how many seeds and
  episodes the data holds; then the verdicts of the claims that name the
  figure in ``config/claims.yaml``). The committed captions in
  ``report/captions/*.rst`` include these files.
* :func:`provenance_rst` / :func:`write_provenance`: config hash, package
  versions (``importlib.metadata``) and the git commit.

The manifest, archive and Zenodo metadata are :mod:`swarmscale.analysis.publish`.
"""

from __future__ import annotations

import html
import logging
import platform
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from swarmscale.analysis import figures
from swarmscale.analysis.claim_tests import fmt as fmt_number
from swarmscale.config import config_hash
from swarmscale.tables import git_commit, package_versions, write_text

logger = logging.getLogger(__name__)

__all__ = [
    "VERDICT_COLOURS",
    "claims_table",
    "write_claims_table",
    "figure_claims",
    "caption_facts",
    "write_captions",
    "provenance_rst",
    "write_provenance",
]


def _fmt(x: Any, digits: int = 3) -> str:
    """A table cell: :func:`~swarmscale.analysis.claim_tests.fmt`, blank when not finite."""
    return fmt_number(x, digits, missing="")


# --------------------------------------------------------------------------- claims table

VERDICT_COLOURS = {
    "reproduced": "#1a7f37", "not reproduced": "#cf222e", "explained by geometry": "#bc4c00",
    "less than geometry": "#953800", "geometry not ruled out": "#9a6700",
    "inconclusive": "#6e7781", "underpowered by design": "#8250df", "not tested": "#afb8c1",
}
"""Background colour of each verdict in the report's claims table."""
VERDICT_ORDER = ("reproduced", "not reproduced", "explained by geometry", "less than geometry",
                 "geometry not ruled out", "inconclusive", "underpowered by design",
                 "not tested")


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
    line = f"Claims ({len(rows)} claim rows, one per claim and task): {', '.join(parts)}."
    return line + _flagged_line(rows)


def _flagged_line(rows: pd.DataFrame) -> str:
    """The seeds flagged as diverged, by task, and how many verdicts they decide."""
    if "flagged_seeds" not in rows:
        return ""
    flagged = rows[rows["flagged_seeds"].fillna("") != ""]
    if flagged.empty:
        return " No seed is flagged as diverged."
    names = sorted({f"{r['task']} {part}" for r in flagged.to_dict("records")
                    for part in str(r["flagged_seeds"]).split("; ")})
    changed = flagged[flagged["verdict_without_flagged"].notna()
                      & (flagged["verdict_without_flagged"] != flagged["verdict"])]
    which = ", ".join(f"{r['claim_id']} ({r['task']}): {r['verdict']} -> "
                      f"{r['verdict_without_flagged']}" for r in changed.to_dict("records"))
    return (f" Seeds flagged as diverged (rule in claims.yaml; kept in every test): "
            f"{'; '.join(names)}. Without them {len(changed)} of {len(flagged)} verdicts "
            f"change" + (f": {which}." if which else "."))


def _robust_cell(row: Mapping[str, Any]) -> str:
    """The robust companion's outcome in two words and its Holm p."""
    out = row.get("robust_outcome")
    if not isinstance(out, str) or not out:
        return ""
    short = {"effect in the claim's direction": "claim's dir.",
             "effect in the opposite direction": "opposite", "no significant effect": "n.s.",
             "equivalent within the margin": "equivalent",
             "not shown equivalent": "not equiv.", "not tested": "not tested"}.get(out, out)
    test = str(row.get("robust_test") or "")
    if "already one" in test:
        return "= main"
    return f"{short} ({_fmt(row.get('robust_p_adjusted'), 2)})"


def _seeds_cell(row: Mapping[str, Any]) -> str:
    need = row.get("seeds_needed")
    if need is None or pd.isna(need):
        return ""
    return f"{int(need)}"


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
         "minmax(9em,1.5fr) minmax(6em,1fr) minmax(3.5em,0.6fr);column-gap:0.6em;"
         "align-items:baseline")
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
            "p (Holm)", "Verdict", "Robust (Holm p)", "Seeds at min. effect"]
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
                 (_p_cell(r), "Holm-adjusted within the family"), (badge, verdict),
                 (html.escape(_robust_cell(r)), str(r.get("robust_test") or "")),
                 (html.escape(_seeds_cell(r)), "seeds for power 0.8 at the stated smallest "
                  "effect (claims.yaml min_effect)")]
        line = "".join(f'<span style="{_CELL}" title="{html.escape(t, quote=True)}">{c}</span>'
                       for c, t in cells)
        body = html.escape(" ".join(str(r.get("detail", "")).split()))
        colour_line = "color:#57606a;" if aux else ""
        out.append(
            f'<details style="border-top:1px solid #eee"><summary style="{_GRID};'
            f'cursor:pointer;{colour_line}padding:2px 0"><span>&#9656;</span>{line}'
            f'</summary><div style="margin:0.3em 0 0.6em 1.6em;max-width:70em">'
            f"<p><b>Claim:</b> {html.escape(str(r.get('claim', '')))}</p>"
            f"<p><b>Effect:</b> {html.escape(_effect_cell(r))}</p>"
            f"{_flag_html(r)}<p>{body}</p>"
            f"{_sensitivity_html(detail, r)}</div></details>")
    out.append("</div>")
    return "\n".join(out)


def _flag_html(row: Mapping[str, Any]) -> str:
    parts = []
    nested = row.get("verdict_nested")
    if isinstance(nested, str) and nested:
        parts.append(f"<p><b>Nested study (its seeds and first episodes):</b> "
                     f"{html.escape(nested)}.</p>")
    why = row.get("undecided_why")
    if isinstance(why, str) and why:
        parts.append(f"<p><b>Undecided because:</b> {html.escape(why)}.</p>")
    return "".join(parts) + _flagged_html(row)


def _flagged_html(row: Mapping[str, Any]) -> str:
    flagged = row.get("flagged_seeds")
    if not isinstance(flagged, str) or not flagged:
        return ""
    without = row.get("verdict_without_flagged")
    tail = (f" Without them: <b>{html.escape(str(without))}</b>."
            if isinstance(without, str) and without else "")
    return f"<p><b>Seeds flagged as diverged:</b> {html.escape(flagged)}.{tail}</p>"


def _compact_html(claims: pd.DataFrame, detail: pd.DataFrame | None) -> str:
    """The claim rows as one short line each (verdict, claim, task, p), for a narrow column."""
    rows = claims[claims["role"] == "claim"] if "role" in claims else claims
    out = ['<div class="claims-compact" style="font-size:90%">']
    for r in rows.to_dict("records"):
        verdict = _verdict_text(r)
        colour = VERDICT_COLOURS.get(verdict, "#6e7781")
        facts = "; ".join(x for x in (
            f"test {r['test']}", _units_cell(r), _effect_cell(r),
            f"family {r.get('family', '')}", f"p (Holm) {_p_cell(r)}",
            f"robust companion {_robust_cell(r)}" if _robust_cell(r) else "",
            f"seeds for power 0.8 at the stated effect {_seeds_cell(r)}" if _seeds_cell(r)
            else "") if x)
        out.append(
            f'<details style="border-top:1px solid #eee"><summary style="cursor:pointer;'
            f'white-space:nowrap;overflow:hidden;text-overflow:ellipsis">'
            f'<span style="display:inline-block;width:14em"><span style="background:{colour};'
            f'color:white;padding:0 5px;border-radius:3px">{html.escape(verdict)}</span></span>'
            f"<b>{html.escape(str(r['claim_id']))}</b> ({html.escape(str(r['task']))})</summary>"
            f'<div style="margin:0.3em 0 0.6em 1.2em"><p><b>Claim:</b> '
            f"{html.escape(str(r.get('claim', '')))}</p><p>{html.escape(facts)}.</p>"
            f"{_flag_html(r)}"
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
    nested = "verdict_nested" in claims and claims["verdict_nested"].notna().any()
    header = ["Claim", "Test", "Unit (n)", "Effect [95% CI]", "Family", "p (Holm)", "Verdict",
              *(["Nested study"] if nested else []), "Robust (Holm p)", "Flagged seeds",
              "Without flagged", "Seeds at min. effect", "Undecided because"]
    if with_detail:
        header.append("Detail")

    def esc(s: str) -> str:
        return s.replace("|", "\\|").replace("\n", " ")

    lines = [summary, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in claims.to_dict("records"):
        without = r.get("verdict_without_flagged")
        why = r.get("undecided_why")
        inner = r.get("verdict_nested")
        cells = [_claim_label(r), str(r["test"]), _units_cell(r), _effect_cell(r),
                 str(r.get("family", "")), _fmt(r.get("p_adjusted"), 2), _verdict_text(r),
                 *([inner if isinstance(inner, str) else ""] if nested else []),
                 _robust_cell(r), str(r.get("flagged_seeds") or ""),
                 without if isinstance(without, str) else "", _seeds_cell(r),
                 why if isinstance(why, str) else ""]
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
    return write_text(out_path, claims_table(claims, fmt, detail=detail))


# --------------------------------------------------------------------------- captions


def figure_claims(claims_yaml: str | Path | Mapping[str, Any]) -> dict[str, tuple[str, ...]]:
    """Figure name -> ids of the claims that name it (``figures:`` in ``claims.yaml``).

    Args:
        claims_yaml: Path of ``claims.yaml`` or the parsed document.

    Returns:
        Every figure of :data:`~swarmscale.analysis.figures.FIGURES`, with its
        claim ids in the file's order (empty for a figure no claim names).

    """
    from swarmscale.analysis.claims import load_claims, normalise_claims

    loaded = (normalise_claims(claims_yaml) if isinstance(claims_yaml, Mapping)
              else load_claims(claims_yaml))
    out: dict[str, list[str]] = {f.name: [] for f in figures.FIGURES}
    for claim in loaded:
        for name in claim.get("figures", ()):
            out[name].append(claim["id"])
    return {name: tuple(ids) for name, ids in out.items()}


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


def caption_facts(name: str, tables: Mapping[str, pd.DataFrame | None],
                  claims: pd.DataFrame | None, claim_ids: Iterable[str],
                  variant: str) -> str:
    """Caption fragment (RST) for figure ``name`` with numbers read from the tables.

    Args:
        name: A figure of :data:`~swarmscale.analysis.figures.FIGURES`.
        tables: ``{"train"|"eval"|"positions"|"bench": DataFrame}``.
        claims: The claims table (verdicts), optional.
        claim_ids: Ids of the claims the figure illustrates (:func:`figure_claims`).
        variant: The main variant the single-policy figures draw.

    Returns:
        RST text: what is plotted, seed/episode counts, claim verdicts.

    """
    body = "\n\n".join(" ".join(t.split()) for t in figures.facts(name, tables, variant))
    verdicts = _verdict_lines(claims, claim_ids)
    return body + ("\n\n" + "\n".join(verdicts) if verdicts else "") + "\n"


def write_captions(tables: Mapping[str, pd.DataFrame | None], claims: pd.DataFrame | None,
                   out_dir: str | Path, claims_yaml: str | Path | Mapping[str, Any],
                   variant: str, names: Iterable[str] | None = None) -> list[Path]:
    """Write ``<out_dir>/<figure>.rst`` caption fragments.

    Args:
        tables: The result tables.
        claims: The claims table.
        out_dir: Output directory (e.g. ``results/report/captions``).
        claims_yaml: ``claims.yaml`` (path or parsed), which says which claims each
            figure illustrates.
        variant: The main variant the single-policy figures draw.
        names: Figures (default: every figure of the registry).

    Returns:
        The written paths.

    """
    ids = figure_claims(claims_yaml)
    return [write_text(Path(out_dir) / f"{name}.rst",
                       caption_facts(name, tables, claims, ids[name], variant))
            for name in (names or [f.name for f in figures.FIGURES])]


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
    return write_text(out_path, provenance_rst(config, hashes))
