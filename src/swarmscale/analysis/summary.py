"""Per-size summary of the evaluation table: the numbers a protocol comparison quotes.

The authors of the paper reported their test protocol as plain per-N summaries
(mean terminal distance, hits) over all model seeds and test episodes. This
module gives the same view of any run, so that a run under
``config/authors_protocol.yaml`` can be set beside theirs number by number,
and the paper study gets the table its figures summarise:

* :func:`summary_table`: per (task, variant, N, metric) the mean, median and
  quartiles over all (seed, episode) values (``scope = "all"``), and per
  training seed the same over that seed's episodes (``scope = "seed"``).
* :func:`summary_rst`: the pooled rows of the main variants and baselines as
  one reStructuredText table per task, with the per-seed means beside them.

Descriptive only: tests live in :mod:`swarmscale.analysis.claims`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

__all__ = ["SUMMARY_METRICS", "SUMMARY_COLUMNS", "summary_table", "summary_rst"]

SUMMARY_METRICS = ("terminal_distance", "obstacle_hits", "first_step_distance",
                   "obstacle_contacts")
"""Metrics summarised (the authors' terminal and "beginning" distances, their hit count, and
our contact count); those absent from a table are skipped."""

SUMMARY_COLUMNS = ["task", "variant", "n_agents", "metric", "scope", "seed", "n_values",
                   "mean", "median", "q25", "q75"]
"""Columns of ``protocol.parquet`` (documented in docs/METRICS.md)."""


def _stats(values: np.ndarray) -> dict[str, float]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return dict(n_values=0, mean=np.nan, median=np.nan, q25=np.nan, q75=np.nan)
    q25, med, q75 = np.quantile(v, [0.25, 0.5, 0.75])
    return dict(n_values=int(v.size), mean=float(v.mean()), median=float(med), q25=float(q25),
                q75=float(q75))


def summary_table(eval_df: pd.DataFrame, metrics: Sequence[str] = SUMMARY_METRICS
                  ) -> pd.DataFrame:
    """eval_df: one row per evaluation episode -> one row per (task, variant, N, metric, scope).

    ``scope = "all"`` rows pool every (seed, episode) value (``seed`` is
    missing); ``scope = "seed"`` rows hold one training seed's episodes.
    Metrics that are NaN throughout a task (obstacle counts of
    Go-to-Position) are skipped for that task.

    Raises:
        ValueError: If a required identity column is missing.
    """
    need = {"task", "variant", "seed", "n_agents", "episode"}
    missing = sorted(need - set(eval_df.columns))
    if missing:
        raise ValueError(f"eval_df: missing column(s) {missing}")
    rows = []
    present = [m for m in metrics if m in eval_df.columns]
    for (task, variant, n), g in eval_df.groupby(["task", "variant", "n_agents"], sort=True):
        for metric in present:
            vals = g[metric].to_numpy(float)
            if not np.isfinite(vals).any():
                continue
            key = dict(task=task, variant=variant, n_agents=int(n), metric=metric)
            rows.append({**key, "scope": "all", "seed": pd.NA, **_stats(vals)})
            for seed, gs in g.groupby("seed", sort=True):
                rows.append({**key, "scope": "seed", "seed": int(seed),
                             **_stats(gs[metric].to_numpy(float))})
    out = pd.DataFrame(rows, columns=SUMMARY_COLUMNS)
    out["seed"] = out["seed"].astype("Int64")
    out["n_agents"] = out["n_agents"].astype("int64")
    out["n_values"] = out["n_values"].astype("int64")
    return out


def _fmt(x: float) -> str:
    return "" if not np.isfinite(x) else f"{x:.3f}"


def _rst_table(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    rule = " ".join("=" * w for w in widths)
    out = [rule, " ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)), rule]
    out += [" ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return [*out, rule]


def summary_rst(table: pd.DataFrame, variants: Sequence[str],
                metrics: Sequence[str] = ("terminal_distance", "obstacle_hits")) -> str:
    """The pooled rows of ``variants`` as one RST table per (task, variant).

    Columns per metric: mean, median, and the interquartile range over all
    (seed, episode) values; then the per-seed means of the first metric.
    """
    lines: list[str] = []
    if table.empty:
        return "No evaluation rows.\n"
    for task in sorted(table["task"].unique()):
        for variant in [v for v in variants if v in set(table["variant"])]:
            sub = table[(table["task"] == task) & (table["variant"] == variant)]
            shown = [m for m in metrics if m in set(sub["metric"])]
            if sub.empty or not shown:
                continue
            pooled = sub[sub["scope"] == "all"]
            per_seed = sub[(sub["scope"] == "seed") & (sub["metric"] == shown[0])]
            n_seeds = per_seed["seed"].nunique()
            n_ep = pooled[pooled["metric"] == shown[0]]["n_values"]
            lines += [f"**{task}, {variant}** ({n_seeds} seeds; "
                      f"{int(n_ep.max()) if len(n_ep) else 0} values per N)", ""]
            header = ["N"]
            for m in shown:
                header += [f"{m} mean", "median", "IQR"]
            header.append(f"per-seed mean {shown[0]}")
            rows = []
            for n in sorted(pooled["n_agents"].unique()):
                row = [str(n)]
                for m in shown:
                    r = pooled[(pooled["n_agents"] == n) & (pooled["metric"] == m)]
                    if r.empty:
                        row += ["", "", ""]
                        continue
                    r = r.iloc[0]
                    row += [_fmt(r["mean"]), _fmt(r["median"]),
                            f"{_fmt(r['q25'])}-{_fmt(r['q75'])}"]
                seeds = per_seed[per_seed["n_agents"] == n].sort_values("seed")
                row.append(", ".join(_fmt(v) for v in seeds["mean"]))
                rows.append(row)
            lines += _rst_table(header, rows) + [""]
    return "\n".join(lines) + "\n"
