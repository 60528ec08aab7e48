"""Decision rules: a decision every hop from the verdicts of successive windows.

``AgreementRule``: the window's top class must pass probability and fused-score-margin
thresholds (else: Null, rejected; the margin may differ per class), agree in k of the last n
windows, and fall outside the refractory period after the last accepted command. A recogniser
with a Null class scores Null beside the gestures: a window it puts on Null is rejected, and
Null counts as a runner-up in the margin. The evidence
rule (``simgesture.recognition.decisions.evidence``) accumulates the windows' fused scores instead.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from simgesture.vocabulary import GESTURES, Gesture


@dataclass(frozen=True)
class WindowVerdict:
    """What a backend makes of the window ending at ``time``."""

    time: float
    scores: np.ndarray  # (N,) fused gesture scores
    probabilities: np.ndarray  # (N[+1],) softmax of the scores (and Null's, last)
    llr: np.ndarray | None = None  # (M, N) per-modality LLRs (LLR fusion)
    attention: np.ndarray | None = None  # (M, M) attention weights (attention fusion)
    null: float | None = None  # the fused score of Null, from a recogniser with a Null class
    streams: tuple[str, ...] = ()  # the streams it was decided from (a model's; else none)

    @property
    def top(self) -> int:
        """The top gesture (even where Null scores higher)."""
        return int(np.argmax(self.scores))

    @property
    def margin(self) -> float:
        """The top gesture's lead over the runner-up, Null included."""
        return float(leads(with_null_column(self.scores, self.null))[1][0])


@dataclass(frozen=True)
class Decision:
    time: float
    gesture: Gesture | None  # None: no command this hop
    reason: str  # why (or why not)
    verdict: WindowVerdict | None
    # it repeats the gesture instance going on (``decisions.instances``): the same command held
    repeat: bool = False


RULES = ("agreement", "evidence")


@dataclass(frozen=True)
class DecisionSettings:
    """Both rules' settings. A class's *margin* is the lead over the runner-up its decision
    needs: in one window's fused scores (agreement rule), or in the evidence accumulated
    over hops (evidence rule)."""

    hop_s: float = 0.25  # s between two decisions (the windows scored)
    min_probability: float = 0.6  # agreement rule
    min_margin: float = 2.0  # the floor under every class's margin
    class_margins: tuple[float, ...] | None = None  # per class, on top of min_margin
    agreement: tuple[int, int] = (3, 4)  # agreement rule: k of the last n windows must agree
    refractory_s: float = 1.5  # after each accepted command
    rule: str = "agreement"  # "agreement" | "evidence"
    half_life_s: float = 1.0  # evidence rule: evidence this old counts half
    evidence_cap: float = 4.0  # evidence rule: the most one window adds to a class's lead
    # Evidence rule: per class, the window margin below which the window speaks for Null
    # rather than for its top class (None: no Null hypothesis; see evidence.with_null).
    null_margins: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"decision rule must be one of {', '.join(RULES)}, got {self.rule!r}")
        if not (self.hop_s > 0 and self.half_life_s > 0 and self.evidence_cap > 0):
            raise ValueError("hop_s, half_life_s and evidence_cap must be positive")

    @property
    def leak(self) -> float:
        """The evidence rule's forgetting factor per hop."""
        return 0.5 ** (self.hop_s / self.half_life_s)

    def margins(self, classes: int) -> np.ndarray:
        """(N,) the lead each class needs: the larger of ``min_margin`` and its own."""
        own = (
            np.full(classes, self.min_margin)
            if self.class_margins is None
            else np.asarray(self.class_margins, dtype=float)
        )
        return np.maximum(self.min_margin, own)


def with_null_column(scores: np.ndarray, null: np.ndarray | float | None) -> np.ndarray:
    """(…, N[+1]) gesture scores with the recogniser's Null score appended, when it has one."""
    scores = np.asarray(scores, dtype=float)
    if null is None:
        return scores
    null = np.asarray(null, dtype=float)
    return np.concatenate([scores, null[..., None]], axis=-1)


def gesture_evidence(scores: np.ndarray, null: np.ndarray | None = None) -> np.ndarray:
    """(H,) how strongly each window speaks for some gesture: its top gesture score, less its
    Null score when the recogniser has a Null class."""
    top = np.atleast_2d(scores).max(axis=1)
    return top if null is None else top - np.asarray(null, dtype=float)


def softmax(scores: np.ndarray) -> np.ndarray:
    """Softmax over the last axis."""
    shifted = np.exp(scores - scores.max(axis=-1, keepdims=True))
    return shifted / shifted.sum(axis=-1, keepdims=True)


def leads(scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row of (H, N) scores or accumulated evidence: the leading class and its lead over
    the runner-up."""
    scores = np.atleast_2d(scores)
    best = np.sort(scores, axis=1)[:, -2:]
    return scores.argmax(axis=1), best[:, 1] - best[:, 0]


# What ``screen`` gives a window it rejects
LOW_PROBABILITY, SMALL_MARGIN, NULL_ON_TOP = -1, -2, -3
_REJECTED = {
    LOW_PROBABILITY: "rejected as Null: low probability",
    SMALL_MARGIN: "rejected as Null: small margin",
    NULL_ON_TOP: "rejected: the recogniser scores Null highest",
}


def screen(
    scores: np.ndarray, settings: DecisionSettings, null: np.ndarray | None = None
) -> np.ndarray:
    """The threshold half of the decision rule, for many windows at once: per row of (H, N)
    fused gesture scores (and (H,) Null scores, from a recogniser with a Null class), the top
    class where it passes ``min_probability`` and its margin threshold (the larger of
    ``min_margin`` and its class margin), else ``NULL_ON_TOP``, ``LOW_PROBABILITY`` or
    ``SMALL_MARGIN``."""
    scores = np.atleast_2d(scores)
    full = with_null_column(scores, None if null is None else np.atleast_1d(null))
    top, margin = leads(full)
    gestures = scores.shape[1]
    gesture_top = np.minimum(top, gestures - 1)
    needed = settings.margins(gestures)[gesture_top]
    probability = softmax(full)[np.arange(len(top)), top]
    return np.where(
        top == gestures,
        NULL_ON_TOP,
        np.where(
            probability < settings.min_probability,
            LOW_PROBABILITY,
            np.where(margin < needed, SMALL_MARGIN, top),
        ),
    )


class AgreementRule:
    """Thresholds, k-of-n agreement and a refractory period over window verdicts.

    ``decide`` is ``screen`` (the thresholds) followed by ``admit`` (agreement and refractory
    period, which carry state from hop to hop); replaying recorded scores calls the two halves
    directly (``simgesture.recognition.decisions.replay``)."""

    def __init__(self, settings: DecisionSettings = DecisionSettings()) -> None:
        self.settings = settings
        self._recent: deque[int | None] = deque(maxlen=settings.agreement[1])
        self._last_accept = -np.inf

    def decide(self, verdict: WindowVerdict | None, t: float) -> Decision:
        if verdict is None:
            self._recent.append(None)
            return Decision(t, None, "no window yet", None)
        code = int(screen(verdict.scores, self.settings, verdict.null)[0])
        accepted, reason = self.admit(code, t)
        return Decision(t, None if accepted is None else GESTURES[accepted], reason, verdict)

    def admit(self, code: int, t: float) -> tuple[int | None, str]:
        """A screened window (a class id, or a rejection code) at time ``t`` → (the accepted
        class or None, the reason)."""
        s = self.settings
        candidate = code if code >= 0 else None
        self._recent.append(candidate)
        if candidate is None:
            return None, _REJECTED[code]
        votes = sum(1 for c in self._recent if c == candidate)
        if votes < s.agreement[0]:
            return None, f"waiting for agreement ({votes}/{s.agreement[0]})"
        if t - self._last_accept < s.refractory_s:
            return None, "refractory"
        self._last_accept = t
        return candidate, "accepted"
