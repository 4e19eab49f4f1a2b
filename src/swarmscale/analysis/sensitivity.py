"""Verdict sensitivity: which paper-claim verdicts change when one choice is made another way.

A non-reproduction is the paper's or ours: the question is answered choice by
choice. For every variant of the enabled ablation groups (one open choice of
the paper's protocol, or one of the authors' settings, made differently), the
paper's claims (every claim of ``claims.yaml`` outside the ``exploratory``
family that tests the reference variant) are evaluated twice with
:func:`swarmscale.analysis.claims.evaluate_claims`:

* on the **variant** in place of the reference, and
* on the **reference restricted to the variant's training seeds**, so that
  both verdicts rest on the same number of seeds and the same evaluation
  episodes: a verdict that changes is then the choice's doing, not a change of
  power. (Ablation variants use ``ablations.seeds``; the reference variant
  trains with the same seed numbers, so they are the first seeds of its run.)

The reference's verdict on all of its seeds (the claims table's) is reported
beside them. Crowding controls are the greedy baseline's rows of the study's
own task: for a variant that changes the world (another obstacle radius) the
difference to greedy mixes the two worlds, which its rows' detail states.

:func:`verdict_sensitivity` returns one row per (group, variant, claim,
task), for the tasks the variant was run on (a variant that changes nothing for a task is
not trained there); :func:`sensitivity_rst` the report text.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from swarmscale.analysis.claims import evaluate_claims, load_claims

__all__ = ["SENSITIVITY_COLUMNS", "paper_claims", "verdict_sensitivity", "sensitivity_rst"]

SENSITIVITY_COLUMNS = [
    "group", "variant", "reference", "claim_id", "task", "n_seeds", "verdict_reference",
    "verdict_variant", "changed", "verdict_reference_all_seeds", "effect_name",
    "effect_reference", "effect_variant", "p_reference", "p_variant", "detail_variant",
]
"""Columns of ``sensitivity.parquet`` (documented in docs/METRICS.md)."""

EXPLORATORY = "exploratory"


def paper_claims(claims: Sequence[Mapping[str, Any]], reference: str) -> list[dict[str, Any]]:
    """The claims whose verdict a choice can move: paper families testing ``reference``."""
    return [dict(c) for c in claims
            if c.get("family") != EXPLORATORY and c.get("variant", reference) == reference]


def _seeds(tables: Mapping[str, pd.DataFrame], variant: str) -> list[int]:
    seeds: set[int] = set()
    for df in tables.values():
        if df is not None and len(df) and "variant" in df:
            seeds |= set(int(s) for s in df.loc[df["variant"] == variant, "seed"].unique())
    return sorted(seeds)


def _tasks(tables: Mapping[str, pd.DataFrame], variant: str) -> set[str]:
    out: set[str] = set()
    for df in tables.values():
        if df is not None and len(df) and "variant" in df:
            out |= set(df.loc[df["variant"] == variant, "task"].unique())
    return out


def _restricted(tables: Mapping[str, pd.DataFrame], reference: str, seeds: Sequence[int]
                ) -> dict[str, pd.DataFrame]:
    out = {}
    for name, df in tables.items():
        if df is None or not len(df) or "variant" not in df:
            out[name] = df
            continue
        keep = (df["variant"] != reference) | df["seed"].isin(list(seeds))
        out[name] = df[keep]
    return out


def _claim_rows(summary: pd.DataFrame) -> pd.DataFrame:
    rows = summary[summary["role"] == "claim"]
    return rows.set_index(["claim_id", "task"])


def verdict_sensitivity(
    claims: Sequence[Mapping[str, Any]] | str,
    tables: Mapping[str, pd.DataFrame],
    groups: Mapping[str, Sequence[str]],
    reference: str = "dgql",
    n_train: int | None = None,
    *,
    seed: int = 20251101,
    n_boot: int = 2000,
) -> pd.DataFrame:
    """One row per (group, variant, paper claim, task): the verdict with and without the choice.

    Args:
        claims: The claims (:func:`swarmscale.analysis.claims.load_claims`) or the path of
            claims.yaml.
        tables: ``{"train": df, "eval": df}`` of the whole run.
        groups: Ablation group -> its variants (the reference is skipped).
        reference: The variant the claims test (the paper policy).
        n_train: Training swarm size (default: from the tables).
        seed: Base seed of the per-N bootstraps (``report.seed``).
        n_boot: Bootstrap resamples (``report.n_boot``).

    Returns:
        A frame with :data:`SENSITIVITY_COLUMNS`; ``changed`` is whether the
        variant's verdict differs from the reference's on the same seeds.
    """
    if isinstance(claims, str):
        claims = load_claims(claims)
    paper = paper_claims(claims, reference)
    if not paper:
        return pd.DataFrame(columns=SENSITIVITY_COLUMNS)
    full = _claim_rows(evaluate_claims(paper, tables, n_train, seed=seed, n_boot=n_boot)[0])
    cache: dict[tuple[int, ...], pd.DataFrame] = {}
    rows = []
    for group, variants in groups.items():
        for variant in variants:
            if variant == reference:
                continue
            seeds = tuple(_seeds(tables, variant))
            restricted = _restricted(tables, reference, seeds)
            if seeds not in cache:
                cache[seeds] = _claim_rows(evaluate_claims(paper, restricted, n_train, seed=seed,
                                                             n_boot=n_boot)[0])
            ref = cache[seeds]
            var = _claim_rows(evaluate_claims([{**c, "variant": variant} for c in paper],
                                              restricted, n_train, seed=seed,
                                              n_boot=n_boot)[0])
            tasks = _tasks(tables, variant)  # a variant not run for a task has no rows there
            for key in ref.index:
                if key[1] not in tasks:
                    continue
                r, v = ref.loc[key], var.loc[key] if key in var.index else None
                v_verdict = "not tested" if v is None else str(v["verdict"])
                rows.append(dict(
                    group=group, variant=variant, reference=reference, claim_id=key[0],
                    task=key[1], n_seeds=len(seeds), verdict_reference=str(r["verdict"]),
                    verdict_variant=v_verdict, changed=v_verdict != str(r["verdict"]),
                    verdict_reference_all_seeds=str(full.loc[key, "verdict"])
                    if key in full.index else "not tested",
                    effect_name=r.get("effect_name"), effect_reference=r.get("effect"),
                    effect_variant=None if v is None else v.get("effect"),
                    p_reference=r.get("p_adjusted"),
                    p_variant=None if v is None else v.get("p_adjusted"),
                    detail_variant="" if v is None else str(v.get("detail") or ""),
                ))
    out = pd.DataFrame(rows, columns=SENSITIVITY_COLUMNS)
    for col in ("effect_reference", "effect_variant", "p_reference", "p_variant"):
        out[col] = pd.to_numeric(out[col], errors="coerce").astype(float)
    out["n_seeds"] = out["n_seeds"].astype("int64")
    out["changed"] = out["changed"].astype(bool)
    return out


def sensitivity_rst(table: pd.DataFrame) -> str:
    """Per group and variant: the verdicts that change against the reference, in words."""
    if table.empty:
        return "No ablation variants in this run.\n"
    lines: list[str] = []
    for group, g in table.groupby("group", sort=False):
        lines += [f"**Group {group}**", ""]
        for variant, v in g.groupby("variant", sort=False):
            ref = v["reference"].iloc[0]
            changed = v[v["changed"]]
            head = (f"* ``{variant}`` ({int(v['n_seeds'].iloc[0])} seeds, against ``{ref}`` on "
                    f"the same seeds): ")
            if changed.empty:
                lines.append(head + f"no verdict changes ({len(v)} claim rows).")
                continue
            parts = [f"{r.claim_id} ({r.task}): {r.verdict_reference} -> **{r.verdict_variant}**"
                     for r in changed.itertuples()]
            lines.append(head + f"{len(changed)} of {len(v)} verdicts change: "
                         + "; ".join(parts) + ".")
        lines.append("")
    return "\n".join(lines) + "\n"
