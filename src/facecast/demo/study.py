"""The demo's evaluation stage: a simulated study (seeded; not real data) analysed into a report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facecast.evaluation.design import paper_design
from facecast.evaluation.io import read_responses
from facecast.evaluation.limesurvey import write_limesurvey_export, write_survey
from facecast.evaluation.report import ReportOptions, write_report
from facecast.evaluation.simulate import simulate_study

__all__ = ["StudyDemo", "run_study_demo"]


@dataclass(frozen=True)
class StudyDemo:
    """What the study demo wrote and the Table 3-style means it found."""

    design: Path
    survey: Path
    responses: Path
    study: Path
    report: Path
    respondents: int
    complete: int
    jaccard: list[tuple[str, float, float, float]]  # pair, mean, CI low, CI high


def run_study_demo(out: str | Path, seed: int = 2015, n_resamples: int = 1000) -> StudyDemo:
    """Design the paper's survey, simulate its responses as a LimeSurvey export, import them
    back and write the report, all under ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    design = paper_design()
    design_path = design.save(out / "design.json")
    survey = write_survey(design, out / "survey_limesurvey.txt")
    simulated = simulate_study(design, np.random.default_rng(seed))
    export = write_limesurvey_export(simulated, out / "responses_limesurvey_SIMULATED.csv")
    study = read_responses(export, design)
    study_path = study.save(out / "study.json")
    data, paths = write_report(
        study, out / "report.html", ReportOptions(n_resamples=n_resamples, seed=seed)
    )
    return StudyDemo(
        design=design_path,
        survey=survey,
        responses=export,
        study=study_path,
        report=paths[0],
        respondents=len(study.respondents),
        complete=int(study.complete.sum()),
        jaccard=[
            (" vs ".join(r["pair"]), r["mean"], r["ci_low"]["mean"], r["ci_high"]["mean"])
            for r in data["jaccard"]
        ],
    )
