"""The study report: one self-contained HTML page (figures embedded), plus the same numbers as
JSON and CSV files beside it."""

from __future__ import annotations

import base64
import csv
import io
import json
import math
import os
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

import numpy as np

from facecast import __version__
from facecast.errors import FacecastError
from facecast.evaluation.responses import MISSING, Responses
from facecast.evaluation.stats import (
    Screening,
    alpha_report,
    bootstrap_jaccard,
    complete_vs_incomplete,
    screen_respondents,
)
from facecast.evaluation.tables import IDEAL, Tables, build_tables, compare, summary

__all__ = ["ReportOptions", "analyse", "write_report"]


@dataclass(frozen=True)
class ReportOptions:
    """Choices of the analysis (all recorded in the report)."""

    n_resamples: int = 2000
    ci_method: str = "bca"
    confidence: float = 0.95
    seed: int = 0
    screen_rule: str = "word_in_top"
    screen_min_share: float = 0.5
    tost_margin: float = 0.5
    exclude_flagged: bool = False


def _label(pair: tuple[str, str]) -> str:
    return f"{pair[0]} vs {pair[1]}"


def _analysed(responses: Responses, o: ReportOptions) -> tuple[Responses, Screening]:
    """The respondents the analysis uses (flagged ones dropped if asked) and the screening."""
    screening = screen_respondents(responses, o.screen_rule, o.screen_min_share)
    if o.exclude_flagged and screening.flagged.any():
        if screening.flagged.all():
            raise FacecastError("every respondent is flagged by the screening: nothing is left")
        return responses.subset(~screening.flagged), screening
    return responses, screening


def analyse(responses: Responses, options: ReportOptions | None = None) -> dict[str, Any]:
    """Every number of the report as plain data (what ``--json`` prints and report.json holds)."""
    o = options or ReportOptions()
    d = responses.design
    used, screening = _analysed(responses, o)
    tables = build_tables(used)
    j = compare(d, tables.normalised, tables.ideal)
    mean, sd = summary(j)
    boot = bootstrap_jaccard(used, o.n_resamples, o.confidence, o.ci_method, seed=o.seed)
    alpha = alpha_report(used)
    civ = complete_vs_incomplete(used, o.tost_margin)
    types = d.types
    t_of = np.array([types.index(s.type) for s in d.stimuli])
    given = used.ratings != MISSING
    return {
        "facecast": __version__,
        "design": {"id": d.id, "title": d.title, "stimuli": len(d.stimuli), "types": list(types)},
        "source": responses.source,
        "options": o.__dict__,
        "responses": {
            "respondents": len(responses.respondents),
            "complete": int(responses.complete.sum()),
            "incomplete": int((~responses.complete).sum()),
            "used": len(used.respondents),
            "ratings": used.n_ratings,
            "ratings_per_type": {t: int(given[:, t_of == i].sum()) for i, t in enumerate(types)},
        },
        "screening": {
            "rule": screening.rule,
            "min_share": screening.min_share,
            "flagged": [responses.respondents[i] for i in np.flatnonzero(screening.flagged)],
            "share": {
                rid: (None if math.isnan(v) else float(v))
                for rid, v in zip(responses.respondents, screening.share, strict=True)
            },
        },
        "tables": {
            "emotions": list(d.emotion_names),
            "levels": list(d.levels),
            "raw": {t: tables.counts[i].tolist() for i, t in enumerate(types)},
            "normalised": {t: tables.normalised[i].tolist() for i, t in enumerate(types)},
            "ideal": tables.ideal.tolist(),
            "row_totals": tables.row_totals.tolist(),
        },
        "jaccard": [
            {
                "pair": list(pair),
                "per_emotion": dict(zip(d.emotion_names, j[p].tolist(), strict=True)),
                "mean": float(mean[p]),
                "std_ddof0": float(sd[p]),
                "ci_low": dict(zip([*d.emotion_names, "mean"], boot.low[p].tolist(), strict=True)),
                "ci_high": dict(
                    zip([*d.emotion_names, "mean"], boot.high[p].tolist(), strict=True)
                ),
                "bootstrap_bias": dict(
                    zip([*d.emotion_names, "mean"], boot.bias[p].tolist(), strict=True)
                ),
            }
            for p, pair in enumerate(d.comparisons)
        ],
        "bootstrap": {
            "method": boot.method,
            "confidence": boot.confidence,
            "n_resamples": boot.n_resamples,
            "seed": boot.seed,
            "resampled": "respondents (cluster bootstrap)",
        },
        "krippendorff": {
            "level": alpha["level"],
            "alpha": alpha["alpha"],
            "alpha_target_scales": alpha["alpha_target_scales"],
            "loo_delta": dict(zip(used.respondents, alpha["loo_delta"].tolist(), strict=True)),
        },
        "complete_vs_incomplete": civ,
    }


# ---------------------------------------------------------------- figures


def _matplotlib():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise FacecastError(
            "the report's figures need matplotlib: pip install 'facecast[eval]'"
        ) from e
    return plt


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    fig.clf()
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _distribution_figure(plt, tables: Tables, kind: str) -> str:
    """Rating distributions of one video type: per intended emotion, per rated scale, the share
    of each level (the paper's Figures 8–10)."""
    d = tables.design
    names = d.emotion_names
    n = len(names)
    cols = 3
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows), squeeze=False)
    cmap = plt.get_cmap("viridis", len(d.levels))
    t = d.types.index(kind)
    for k, emotion in enumerate(names):
        ax = axes[k // cols][k % cols]
        table = tables.counts[t, k].astype(float)
        totals = table.sum(axis=1, keepdims=True)
        share = np.divide(table, totals, out=np.zeros_like(table), where=totals > 0)
        left = np.zeros(n)
        for lv in range(len(d.levels)):
            ax.barh(range(n), share[:, lv], left=left, color=cmap(lv), label=str(d.levels[lv]))
            left += share[:, lv]
        ax.set_yticks(range(n), [e[:3].title() for e in names])
        ax.invert_yaxis()
        ax.set_xlim(0, 1)
        ax.set_title(f"{kind} videos showing {emotion}", fontsize=9)
        ax.tick_params(labelsize=8)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, title="rating", loc="lower center", ncol=len(labels), fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    out = _png(fig)
    plt.close(fig)
    return out


def _heatmap_figure(plt, tables: Tables) -> str:
    d = tables.design
    kinds = [*d.types, IDEAL]
    names = d.emotion_names
    fig, axes = plt.subplots(
        len(kinds), len(names), figsize=(1.9 * len(names), 1.9 * len(kinds)), squeeze=False
    )
    vmax = float(np.nanmax(tables.row_totals)) if tables.row_totals.size else 1.0
    for i, kind in enumerate(kinds):
        for k, emotion in enumerate(names):
            ax = axes[i][k]
            ax.imshow(tables.table(kind, emotion), cmap="magma", vmin=0, vmax=vmax)
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(emotion, fontsize=9)
            if k == 0:
                ax.set_ylabel(kind, fontsize=9)
    fig.suptitle("normalised tables (rows: rated emotion, columns: level 0-5)", fontsize=10)
    fig.tight_layout()
    out = _png(fig)
    plt.close(fig)
    return out


def _jaccard_figure(plt, data: dict[str, Any], names: tuple[str, ...]) -> str:
    rows = data["jaccard"]
    fig, ax = plt.subplots(figsize=(10, 3.6))
    width = 0.8 / max(1, len(rows))
    x = np.arange(len(names) + 1)
    for p, row in enumerate(rows):
        keys = [*names, "mean"]
        est = np.array([row["per_emotion"][n] for n in names] + [row["mean"]])
        lo = np.array([row["ci_low"][k] for k in keys])
        hi = np.array([row["ci_high"][k] for k in keys])
        err = np.vstack([np.clip(est - lo, 0, None), np.clip(hi - est, 0, None)])
        ax.bar(x + p * width, est, width, yerr=err, capsize=2, label=_label(tuple(row["pair"])))
    ax.set_xticks(x + width * (len(rows) - 1) / 2, [*names, "mean"])
    ax.set_ylim(0, 1)
    ax.set_ylabel("generalised Jaccard J")
    ax.legend(fontsize=8, ncol=len(rows), loc="upper center", bbox_to_anchor=(0.5, -0.1))
    ax.set_title(
        f"J per intended emotion with {data['bootstrap']['method']} intervals", fontsize=10
    )
    fig.tight_layout()
    out = _png(fig)
    plt.close(fig)
    return out


# ---------------------------------------------------------------- HTML

_CSS = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.2em}td,th{border:1px solid #ccc;padding:2px 6px;
text-align:right;font-size:13px}th{background:#f3f3f3}td.l,th.l{text-align:left}
.banner{background:#fff3cd;border:1px solid #e0c060;padding:.6em}img.figure{max-width:100%}
.grid{display:flex;flex-wrap:wrap;gap:1em}.grid>div{flex:0 0 auto}
"""


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return escape(str(v))


def _img(alt: str, png_base64: str) -> str:
    return f"<img class='figure' alt='{escape(alt)}' src='data:image/png;base64,{png_base64}'>"


def _table(header: list[str], rows: list[list[Any]], digits: int = 3) -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>"
        + "".join(
            f'<td class="l">{_fmt(c, digits)}</td>' if j == 0 else f"<td>{_fmt(c, digits)}</td>"
            for j, c in enumerate(r)
        )
        + "</tr>"
        for r in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _html(
    data: dict[str, Any], responses: Responses, tables: Tables, figures: dict[str, str]
) -> str:
    d = responses.design
    names = d.emotion_names
    levels = [str(v) for v in d.levels]
    parts = [
        f"<!doctype html><html><head><meta charset='utf-8'><title>facecast study report: "
        f"{escape(d.title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>Study report: {escape(d.title)}</h1>",
    ]
    if responses.source.get("format") == "simulated":
        parts.append(
            "<p class='banner'><b>Simulated data.</b> These responses were generated by "
            "facecast's simulator (seeded) to demonstrate the analysis; they are not real "
            "answers.</p>"
        )
    r = data["responses"]
    parts.append("<h2>Design and responses</h2>")
    per_type = {t: sum(s.type == t for s in d.stimuli) for t in d.types}
    parts.append(
        _table(
            ["item", "value"],
            [
                ["design", d.id],
                ["stimuli", ", ".join(f"{n} {t}" for t, n in per_type.items())],
                ["emotions (table rows)", ", ".join(names)],
                ["rating levels", f"{d.levels[0]}..{d.levels[-1]}"],
                ["normalised to", f"{d.normalise_to} row totals"],
                ["respondents", r["respondents"]],
                ["complete / incomplete", f"{r['complete']} / {r['incomplete']}"],
                ["respondents analysed", r["used"]],
                ["ratings", r["ratings"]],
                *[[f"ratings of {t} videos", n] for t, n in r["ratings_per_type"].items()],
            ],
        )
    )
    sc = data["screening"]
    parts.append(
        f"<p>Forced-choice screening (rule <code>{escape(sc['rule'])}</code>, minimum share "
        f"{sc['min_share']:.2f}): {len(sc['flagged'])} respondent(s) flagged"
        + (f": {escape(', '.join(sc['flagged']))}" if sc["flagged"] else "")
        + (" — excluded." if data["options"]["exclude_flagged"] else " — kept.")
        + "</p>"
    )
    parts.append("<h2>Contingency tables (Table 2 style)</h2>")
    parts.append(
        f"<p>Rows: rated emotion; columns: rating level. {escape(d.normalise_to)} tables are raw "
        "counts; the other types are rescaled to its row totals.</p>"
    )
    for emotion in names:
        parts.append(f"<h3>{escape(emotion)} videos</h3><div class='grid'>")
        for kind in [*d.types, IDEAL]:
            t = tables.table(kind, emotion)
            digits = 0 if kind in (d.normalise_to, IDEAL) else 2
            rows = [[n[:3].title(), *t[i].tolist()] for i, n in enumerate(names)]
            parts.append(f"<div><b>{escape(kind)}</b>{_table(['', *levels], rows, digits)}</div>")
        parts.append("</div>")
    parts.append("<h2>Generalised Jaccard coefficients (Table 3 style)</h2>")
    b = data["bootstrap"]
    parts.append(
        f"<p>J = Σmin/Σmax over the serialised tables. Intervals: {b['confidence']:.0%} "
        f"{escape(b['method'])}, {b['n_resamples']} resamples of respondents (seed {b['seed']}). "
        "Std dev is the population SD (ddof = 0), as in the paper.</p>"
    )
    rows = []
    for row in data["jaccard"]:
        cells = [
            f"{row['per_emotion'][n]:.3f} [{row['ci_low'][n]:.3f}, {row['ci_high'][n]:.3f}]"
            for n in names
        ]
        cells.append(
            f"{row['mean']:.3f} [{row['ci_low']['mean']:.3f}, {row['ci_high']['mean']:.3f}]"
        )
        rows.append([_label(tuple(row["pair"])), *cells, row["std_ddof0"]])
    parts.append(_table(["pair", *[n[:3].title() for n in names], "average", "std dev"], rows))
    parts.append(_img("Jaccard coefficients", figures["jaccard"]))
    k = data["krippendorff"]
    parts.append("<h2>Agreement</h2>")
    worst = sorted(k["loo_delta"].items(), key=lambda kv: -kv[1])[:5]
    parts.append(
        _table(
            ["measure", "value"],
            [
                [f"Krippendorff's α ({k['level']}), all (video, scale) units", k["alpha"]],
                ["α on the intended emotion's scale only", k["alpha_target_scales"]],
                *[[f"Δα without respondent {rid}", v] for rid, v in worst],
            ],
        )
    )
    parts.append("<h2>Complete vs incomplete respondents</h2>")
    parts.append(
        "<p>The paper's per-dimension one-way ANOVA pools every rating (treating them as "
        "independent); Welch's t and Mann–Whitney compare one mean rating per respondent; TOST "
        f"tests equivalence within ±{data['options']['tost_margin']} rating points. p &gt; 0.1 "
        "in the ANOVA is not evidence of equivalence.</p>"
    )
    parts.append(
        _table(
            [
                "scale",
                "n complete",
                "n incomplete",
                "mean complete",
                "mean incomplete",
                "ANOVA F",
                "ANOVA p",
                "Welch p",
                "Mann–Whitney p",
                "TOST p",
            ],
            [
                [
                    c["scale"],
                    c["n_complete"],
                    c["n_incomplete"],
                    c["mean_complete"],
                    c["mean_incomplete"],
                    c["anova_F"],
                    c["anova_p"],
                    c["welch_p"],
                    c["mannwhitney_p"],
                    c["tost_p"],
                ]
                for c in data["complete_vs_incomplete"]
            ],
        )
    )
    parts.append("<h2>Rating distributions</h2>")
    for kind in d.types:
        parts.append(f"<h3>{escape(kind)} videos</h3>")
        parts.append(_img(f"rating distributions of {kind} videos", figures["dist:" + kind]))
    parts.append("<h2>Tables as heat-maps</h2>")
    parts.append(_img("heat-map of the tables", figures["heatmap"]))
    parts.append(
        f"<p><small>facecast {escape(__version__)} — method: Nunnari &amp; Heloir (2015) §5; "
        "numbers also in report.json and the CSV files beside this page.</small></p></body></html>"
    )
    return "\n".join(parts)


def _write_csvs(data: dict[str, Any], base: Path) -> list[Path]:
    t = data["tables"]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["type", "intended", "rated", "level", "count", "normalised"])
    for kind, raw in t["raw"].items():
        norm = t["normalised"][kind]
        for i, intended in enumerate(t["emotions"]):
            for r, rated in enumerate(t["emotions"]):
                for lv, level in enumerate(t["levels"]):
                    w.writerow(
                        [kind, intended, rated, level, raw[i][r][lv], f"{norm[i][r][lv]:.6f}"]
                    )
    tables_csv = base.with_name(base.stem + "_tables.csv")
    j = io.StringIO()
    wj = csv.writer(j, lineterminator="\n")
    wj.writerow(["pair", "intended", "J", "ci_low", "ci_high"])
    for row in data["jaccard"]:
        for key in [*t["emotions"], "mean"]:
            value = row["mean"] if key == "mean" else row["per_emotion"][key]
            wj.writerow([_label(tuple(row["pair"])), key, f"{value:.6f}",
                         f"{row['ci_low'][key]:.6f}", f"{row['ci_high'][key]:.6f}"])  # fmt: skip
    jaccard_csv = base.with_name(base.stem + "_jaccard.csv")
    return [(tables_csv, out.getvalue()), (jaccard_csv, j.getvalue())]  # type: ignore[return-value]


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def write_report(
    responses: Responses, path: str | os.PathLike, options: ReportOptions | None = None
) -> tuple[dict[str, Any], list[Path]]:
    """Write ``report.html`` and beside it ``report.json``, ``report_tables.csv`` and
    ``report_jaccard.csv``; every file appears only when all are ready (temporary files renamed).

    Returns the analysed data and the paths written.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    plt = _matplotlib()
    options = options or ReportOptions()
    data = _clean(analyse(responses, options))
    tables = build_tables(_analysed(responses, options)[0])
    figures = {f"dist:{t}": _distribution_figure(plt, tables, t) for t in responses.design.types}
    figures["heatmap"] = _heatmap_figure(plt, tables)
    figures["jaccard"] = _jaccard_figure(plt, data, responses.design.emotion_names)
    outputs = [
        (path, _html(data, responses, tables, figures)),
        (path.with_suffix(".json"), json.dumps(data, indent=1) + "\n"),
        *_write_csvs(data, path),
    ]
    temps = []
    try:
        for target, text in outputs:
            tmp = target.with_name(f".{target.name}.tmp")
            tmp.write_text(text, encoding="utf-8")
            temps.append((tmp, target))
        for tmp, target in temps:
            os.replace(tmp, target)
    finally:
        for tmp, _ in temps:
            tmp.unlink(missing_ok=True)
    return data, [t for t, _ in outputs]
