"""The evidence rule: Wald's sequential test over hops, with a leak.

Each window adds its evidence to every class: its fused scores relative to its top class,
floored at ``-evidence_cap`` (``increments``), so no single window, however confident, adds
more than the cap to any class's lead. For LLR fusion that is each class's log-likelihood
ratio against the window's best. The accumulated evidence leaks by ``leak`` per hop, so that
old windows fade (``DecisionSettings.half_life_s``). A class is decided when its accumulated
evidence leads the runner-up's by its margin, outside the refractory period; the evidence is
then reset. A consistent weak lead thus wins over one strong but isolated window.

A recogniser without a Null class knows only gestures: a window of no gesture still has a top
class, and rest poses can favour one class for a long time. The evidence then holds one more
hypothesis, Null, in either of two ways (``with_null``): the recogniser's own Null score, when
it has a Null class; or, with ``null_margins``, a Null scored in each window at the runner-up's
score plus the top class's Null margin (a window whose margin falls short of that speaks for
Null, one above it for its top class by the excess). A class is then decided only when it
leads Null too; Null itself is never decided.

Kept in one form that both the online rule and the replay use: the evidence without resets,
``F_t = leak F_(t-1) + increment_t``, from which the evidence since a reset at hop r is
``F_t - leak^(t-r) F_r``. ``EvidenceRule`` (hop by hop) and ``evidence_decisions`` (a whole
session at once, for calibration) are thereby the same arithmetic.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from simgesture.recognition.decisions.rules import (
    Decision,
    DecisionSettings,
    WindowVerdict,
    leads,
    with_null_column,
)
from simgesture.vocabulary import GESTURES


def increments(scores: np.ndarray, cap: float) -> np.ndarray:
    """(…, N) what windows of fused scores add to each class: score minus the window's top,
    floored at ``-cap``."""
    scores = np.asarray(scores, dtype=float)
    return np.maximum(scores - scores.max(axis=-1, keepdims=True), -cap)


def with_null(
    scores: np.ndarray,
    null_margins: tuple[float, ...] | None,
    null: np.ndarray | float | None = None,
) -> np.ndarray:
    """(…, N + 1) the scores with Null's appended: the recogniser's own ``null`` score when
    given, else the runner-up's plus the top class's Null margin; the scores as they are
    with neither."""
    scores = np.asarray(scores, dtype=float)
    if null is not None:
        return with_null_column(scores, null)
    if null_margins is None:
        return scores
    margins = np.asarray(null_margins, dtype=float)
    if margins.shape != scores.shape[-1:]:
        raise ValueError(
            f"null_margins: expected {scores.shape[-1]} values, got {margins.shape[0]}"
        )
    runner_up = np.sort(scores, axis=-1)[..., -2]
    null = runner_up + margins[scores.argmax(axis=-1)]
    return np.concatenate([scores, null[..., None]], axis=-1)


def unreset(
    scores: np.ndarray, settings: DecisionSettings, null: np.ndarray | None = None
) -> np.ndarray:
    """(H, N[+1]) the accumulated evidence of successive windows, never reset; Null's last
    when there is a Null hypothesis (``with_null``)."""
    added = increments(with_null(scores, settings.null_margins, null), settings.evidence_cap)
    return lfilter([1.0], [1.0, -settings.leak], added, axis=0)


def evidence_decisions(
    times: np.ndarray,
    scores: np.ndarray,
    settings: DecisionSettings,
    horizon: int = 64,
    null: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The decisions the evidence rule takes over a session's hops: (times, class indices);
    ``null``: the recogniser's Null scores, when it has a Null class. Looks ``horizon`` hops
    ahead at a time, so a session costs about its length plus that per decision."""
    times = np.asarray(times, dtype=float)
    total = unreset(scores, settings, null)
    needed = _needed(np.shape(scores)[1], settings, total.shape[1])
    decided_at: list[float] = []
    decided: list[int] = []
    reset, at_reset, last = -1, np.zeros(total.shape[1]), -np.inf
    start = 0
    while start < len(times):
        stop = min(start + horizon, len(times))
        fade = settings.leak ** np.arange(start - reset, stop - reset, dtype=float)
        top, lead = leads(total[start:stop] - fade[:, None] * at_reset)
        ready = (lead >= needed[top]) & (times[start:stop] - last >= settings.refractory_s)
        if not ready.any():
            start = stop
            continue
        hop = start + int(np.argmax(ready))
        decided_at.append(float(times[hop]))
        decided.append(int(top[hop - start]))
        reset, at_reset, last = hop, total[hop], times[hop]
        start = hop + 1
    return np.array(decided_at, dtype=float), np.array(decided, dtype=int)


def _needed(classes: int, settings: DecisionSettings, hypotheses: int) -> np.ndarray:
    """The lead each hypothesis needs to be decided: its margin; never for Null."""
    needed = settings.margins(classes)
    return needed if hypotheses == classes else np.append(needed, np.inf)


class EvidenceRule:
    """The evidence rule hop by hop (see the module docstring)."""

    def __init__(self, settings: DecisionSettings = DecisionSettings(rule="evidence")) -> None:
        self.settings = settings
        size = len(GESTURES) + (settings.null_margins is not None)
        self._total = np.zeros(size)  # F: the evidence never reset (Null's last)
        self._at_reset = np.zeros(size)  # F at the last reset
        self._since_reset = 0  # hops
        self._last_accept = -np.inf

    def decide(self, verdict: WindowVerdict | None, t: float) -> Decision:
        if verdict is None:
            return Decision(t, None, "no window yet", None)
        accepted, reason = self.admit(verdict.scores, t, verdict.null)
        return Decision(t, None if accepted is None else GESTURES[accepted], reason, verdict)

    def admit(
        self, scores: np.ndarray, t: float, null: float | None = None
    ) -> tuple[int | None, str]:
        """One window's fused scores (and its Null score, from a recogniser with a Null
        class) at time ``t`` → (the accepted class or None, the reason)."""
        s = self.settings
        extended = with_null(scores, s.null_margins, null)
        if len(extended) != len(self._total):  # a recogniser of another vocabulary
            self._total, self._at_reset = np.zeros(len(extended)), np.zeros(len(extended))
        self._total = s.leak * self._total + increments(extended, s.evidence_cap)
        self._since_reset += 1
        evidence = self._total - s.leak ** float(self._since_reset) * self._at_reset
        tops, lead_values = leads(evidence)
        top, lead = int(tops[0]), float(lead_values[0])
        if top == len(scores):
            return None, "evidence for Null"
        needed = float(s.margins(len(scores))[top])
        if lead < needed:
            return None, f"accumulating evidence ({lead:.1f} of {needed:.1f})"
        if t - self._last_accept < s.refractory_s:
            return None, "refractory"
        self._at_reset, self._since_reset, self._last_accept = self._total.copy(), 0, t
        return top, "accepted"
