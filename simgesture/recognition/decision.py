"""Decision rules: a decision every hop from the verdicts of successive windows.

``AgreementRule``: the window's top class must pass probability and fused-score-margin
thresholds (else: Null, rejected; the margin may differ per class), agree in k of the last n
windows, and fall outside the refractory period after the last accepted command. The evidence
rule (``simgesture.recognition.evidence``) accumulates the windows' fused scores instead.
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
    scores: np.ndarray  # (N,) fused class scores
    probabilities: np.ndarray  # (N,) softmax of the scores
    llr: np.ndarray | None = None  # (M, N) per-modality LLRs (LLR fusion)
    attention: np.ndarray | None = None  # (M, M) attention weights (attention fusion)

    @property
    def top(self) -> int:
        return int(np.argmax(self.scores))

    @property
    def margin(self) -> float:
        return float(leads(self.scores)[1][0])


@dataclass(frozen=True)
class Decision:
    time: float
    gesture: Gesture | None  # None: no command this hop
    reason: str  # why (or why not)
    verdict: WindowVerdict | None
    repeat: bool = False  # the same gesture as the last accepted one, never interrupted


RULES = ("agreement", "evidence")


@dataclass(frozen=True)
class DecisionSettings:
    """Both rules' settings. A class's *margin* is the lead over the runner-up its decision
    needs: in one window's fused scores (agreement rule), or in the evidence accumulated
    over hops (evidence rule)."""

    hop_s: float = 0.25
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
            raise ValueError(f"decision rule must be one of {', '.join(RULES)}, "
                             f"got {self.rule!r}")
        if not (self.hop_s > 0 and self.half_life_s > 0 and self.evidence_cap > 0):
            raise ValueError("hop_s, half_life_s and evidence_cap must be positive")

    @property
    def leak(self) -> float:
        """The evidence rule's forgetting factor per hop."""
        return 0.5 ** (self.hop_s / self.half_life_s)

    def margins(self, classes: int) -> np.ndarray:
        """(N,) the lead each class needs: the larger of ``min_margin`` and its own."""
        own = (np.full(classes, self.min_margin) if self.class_margins is None
               else np.asarray(self.class_margins, dtype=float))
        return np.maximum(self.min_margin, own)


def leads(scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row of (H, N) scores or accumulated evidence: the leading class and its lead over
    the runner-up."""
    scores = np.atleast_2d(scores)
    best = np.sort(scores, axis=1)[:, -2:]
    return scores.argmax(axis=1), best[:, 1] - best[:, 0]


LOW_PROBABILITY, SMALL_MARGIN = -1, -2  # what ``screen`` gives a window it rejects
_REJECTED = {LOW_PROBABILITY: "rejected as Null: low probability",
             SMALL_MARGIN: "rejected as Null: small margin"}


def screen(scores: np.ndarray, probabilities: np.ndarray,
           settings: DecisionSettings) -> np.ndarray:
    """The threshold half of the decision rule, for many windows at once: per row of (H, N)
    fused scores and their probabilities, the top class where it passes ``min_probability``
    and its margin threshold (the larger of ``min_margin`` and its class margin), else
    ``LOW_PROBABILITY`` or ``SMALL_MARGIN``."""
    scores, probabilities = np.atleast_2d(scores), np.atleast_2d(probabilities)
    top, margin = leads(scores)
    needed = settings.margins(scores.shape[1])[top]
    return np.where(probabilities[np.arange(len(top)), top] < settings.min_probability,
                    LOW_PROBABILITY, np.where(margin < needed, SMALL_MARGIN, top))


class AgreementRule:
    """Thresholds, k-of-n agreement and a refractory period over window verdicts.

    ``decide`` is ``screen`` (the thresholds) followed by ``admit`` (agreement and refractory
    period, which carry state from hop to hop); replaying recorded scores calls the two halves
    directly (``simgesture.recognition.replay``)."""

    def __init__(self, settings: DecisionSettings = DecisionSettings()) -> None:
        self.settings = settings
        self._recent: deque[int | None] = deque(maxlen=settings.agreement[1])
        self._last_accept = -np.inf
        self._last_gesture: int | None = None  # cleared when a window shows anything else

    def decide(self, verdict: WindowVerdict | None, t: float) -> Decision:
        if verdict is None:
            self._recent.append(None)
            return Decision(t, None, "no window yet", None)
        code = int(screen(verdict.scores, verdict.probabilities, self.settings)[0])
        accepted, reason, repeat = self.admit(code, t)
        return Decision(t, None if accepted is None else GESTURES[accepted], reason, verdict,
                        repeat)

    def admit(self, code: int, t: float) -> tuple[int | None, str, bool]:
        """A screened window (a class id, or a rejection code) at time ``t`` → (the accepted
        class or None, the reason, whether it repeats the last accepted class)."""
        s = self.settings
        candidate = code if code >= 0 else None
        self._recent.append(candidate)
        if candidate != self._last_gesture:
            self._last_gesture = None
        if candidate is None:
            return None, _REJECTED[code], False
        votes = sum(1 for c in self._recent if c == candidate)
        if votes < s.agreement[0]:
            return None, f"waiting for agreement ({votes}/{s.agreement[0]})", False
        if t - self._last_accept < s.refractory_s:
            return None, "refractory", False
        self._last_accept = t
        repeat = candidate == self._last_gesture
        self._last_gesture = candidate
        return candidate, "accepted", repeat
