"""A simulated study (for the demo and tests; **not real data**).

Respondents rate every video of a design on every scale. The model: a rating is the rounded,
clipped sum of the video's latent intensity for that scale, a per-respondent bias and noise. The
intended emotion's intensity depends on the video type (reference > live > rendered by default,
as the paper found); other scales get a share of it through a confusion matrix (fear ↔ surprise,
disgust ↔ anger, sadness ↔ fear, as emotion-recognition studies report). Most respondents drop
out after a random number of pages, seen in random order (the paper had 30 complete of 96), a few
answer at random, and the forced-choice word is the respondent's top-rated scale.
"""

from __future__ import annotations

import numpy as np

from facecast.evaluation.design import StudyDesign
from facecast.evaluation.responses import MISSING, Responses

__all__ = ["simulate_study"]

DEFAULT_INTENSITY = {"reference": 4.3, "live": 3.7, "rendered": 3.1}
_CONFUSION = {
    ("fear", "surprise"): 0.45,
    ("surprise", "fear"): 0.35,
    ("disgust", "anger"): 0.35,
    ("anger", "disgust"): 0.3,
    ("sadness", "fear"): 0.2,
    ("fear", "sadness"): 0.2,
    ("happiness", "surprise"): 0.15,
}


def simulate_study(
    design: StudyDesign,
    rng: np.random.Generator,
    *,
    respondents: int = 96,
    complete: int = 30,
    careless: int = 3,
    intensity: dict[str, float] | None = None,
) -> Responses:
    """Simulated responses for ``design`` (see module docstring); deterministic for a given rng."""
    intensity = {**DEFAULT_INTENSITY, **(intensity or {})}
    names = design.emotion_names
    n_s, n_e = len(design.stimuli), len(names)
    lo, hi = design.levels[0], design.levels[-1]
    conf = np.zeros((n_e, n_e))
    for (a, b), v in _CONFUSION.items():
        if a in names and b in names:
            conf[names.index(a), names.index(b)] = v
    intended = np.array([design.emotion_index(s.emotion) for s in design.stimuli])
    level = np.array([intensity.get(s.type, 3.5) for s in design.stimuli])
    # latent (S, E): the intended scale at the type's intensity, others through the confusions
    latent = conf[intended] * level[:, None]
    latent[np.arange(n_s), intended] = level
    latent = latent * (hi - lo) / 5.0 + lo
    video = rng.normal(0.0, 0.35, (n_s, 1))  # some performances are better than others
    bias = rng.normal(0.0, 0.4, (respondents, 1, 1))
    noise = rng.normal(0.0, 0.8, (respondents, n_s, n_e))
    off = np.ones((n_s, n_e), dtype=bool)
    off[np.arange(n_s), intended] = False
    raw = latent[None] + video[None] + bias + noise - 0.6 * off[None]
    ratings = np.clip(np.rint(raw), lo, hi).astype(np.int16)
    bad = rng.choice(respondents, size=min(careless, respondents), replace=False)
    ratings[bad] = rng.integers(lo, hi + 1, (len(bad), n_s, n_e))
    # forced choice: the top-rated scale (ties broken at random), 10 % of the time another word
    jitter = rng.random((respondents, n_s, n_e))
    words = np.argmax(ratings + 0.5 * jitter, axis=2).astype(np.int16)
    other = rng.random((respondents, n_s)) < 0.1
    words[other] = rng.integers(0, n_e, int(other.sum()))
    words[bad] = rng.integers(0, n_e, (len(bad), n_s))  # careless respondents pick any word
    # drop-out: incomplete respondents stop after a random number of pages in a random order
    done = np.zeros(respondents, dtype=bool)
    done[rng.choice(respondents, size=min(complete, respondents), replace=False)] = True
    for r in np.flatnonzero(~done):
        order = rng.permutation(n_s)
        seen = rng.integers(1, n_s)
        ratings[r, order[seen:]] = MISSING
        words[r, order[seen:]] = MISSING
    ids = tuple(str(i + 1) for i in range(respondents))
    return Responses(
        design, ids, done, ratings, words, source={"format": "simulated", "note": "not real data"}
    )
