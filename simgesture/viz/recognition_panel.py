"""The ``recognition/...`` entities of a recording: class scores in the class colours, the
decisions marked on them, the decided class's LLR per modality with a table of the last
decision's, attention tensors, and the keys that explain them (class colours, modality order)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import rerun as rr

from simgesture.viz.checks import as_names, as_rows, as_texts, as_times, path_part
from simgesture.viz.columns import document_columns, scalar_columns, tensor_columns, text_columns
from simgesture.viz.palette import NULL_COLOR, class_color, hex_color
from simgesture.viz.writer import RecordingWriter


class RecognitionPanel:
    """Logs recognition outputs through ``out``; ``classes`` (the vocabulary, in order) fixes
    the class colours, and their key is logged at once (``recognition/classes``)."""

    def __init__(self, out: RecordingWriter, classes: list[str]) -> None:
        self._out = out
        self._classes = classes
        if classes:
            out.static(
                "recognition/classes",
                rr.TextDocument(_class_key(classes), media_type=rr.MediaType.MARKDOWN),
            )

    def outputs(
        self,
        times: np.ndarray,
        scores: np.ndarray,
        classes: Sequence[str],
        attention: np.ndarray | None,
        stream_ids: Sequence[str],
        null: np.ndarray | None,
    ) -> None:
        """Class scores, the Null score, attention: see ``MissionRecorder.recognition``."""
        t = as_times(times, "recognition")
        n_classes = len(classes)
        names = as_names(classes, n_classes, "recognition classes")
        s = as_rows(scores, len(t), "recognition scores", (n_classes,))
        for j, name in enumerate(names):
            self._out.buffer(
                f"recognition/scores/{path_part(name)}",
                scalar_columns,
                t,
                s[:, j].copy(),
                style=lambda name=name, j=j: rr.SeriesLines(
                    names=[name], colors=[self._color(name, j)], widths=[1.5]
                ),
            )
        if null is not None:
            self._out.buffer(
                "recognition/scores/Null",
                scalar_columns,
                t,
                as_rows(null, len(t), "recognition null", ()),
                style=lambda: rr.SeriesLines(names=["Null"], colors=[NULL_COLOR], widths=[2.5]),
            )
        if attention is not None:
            streams = self._streams(stream_ids, "recognition")
            m = len(streams)
            weights = as_rows(attention, len(t), "recognition attention", (m, m))
            self._out.buffer("recognition/attention", tensor_columns, t, weights.astype(np.float32))
        self._out.covered(t)

    def _streams(self, stream_ids: Sequence[str], what: str) -> list[str]:
        """The modalities' names, checked; their order is logged once (``recognition/streams``)."""
        streams = as_names(stream_ids, len(stream_ids), f"{what} stream_ids")
        if not streams:
            raise ValueError(f"{what}: stream_ids must name the modalities")
        if self._out.once("recognition/streams"):
            self._out.static(
                "recognition/streams",
                rr.TextDocument(_streams_document(streams), media_type=rr.MediaType.MARKDOWN),
            )
        return streams

    def _color(self, name: str, index: int) -> tuple[int, int, int, int]:
        """A class's colour: by its place in the vocabulary given to the recorder, else by
        ``index`` (its place in the caller's list)."""
        if name in self._classes:
            index = self._classes.index(name)
        return class_color(index)

    def decisions(
        self,
        times: np.ndarray,
        labels: Sequence[str],
        confidences: Sequence[float] | None,
        marks: Sequence[float] | None,
        contributions: np.ndarray | None,
        stream_ids: Sequence[str],
    ) -> None:
        """Decisions, their marks and LLRs: see ``MissionRecorder.decisions``."""
        t = as_times(times, "decisions")
        texts = as_texts(labels, len(t), "decisions labels")
        if confidences is not None:
            conf = as_rows(confidences, len(t), "decisions confidences", ())
            lines = [
                f"{label} (confidence {c:.2f})" if math.isfinite(c) else label
                for label, c in zip(texts, conf, strict=True)
            ]
        else:
            lines = texts
        self._out.buffer(
            "recognition/decisions", text_columns, t, (lines, [rr.TextLogLevel.INFO] * len(t))
        )
        if marks is not None:
            y = as_rows(marks, len(t), "decisions marks", ())
            for label in dict.fromkeys(texts):
                at = np.array([x == label for x in texts])
                self._out.buffer(
                    f"recognition/decided/{path_part(label)}",
                    scalar_columns,
                    t[at],
                    y[at],
                    style=lambda label=label: rr.SeriesPoints(
                        names=[f"decided: {label}"],
                        colors=[self._color(label, 0)],  # outside the vocabulary: colour 0
                        markers=[rr.components.MarkerShape.Diamond],
                        marker_sizes=[6.0],
                    ),
                )
        if contributions is not None:
            streams = self._streams(stream_ids, "decisions")
            llr = as_rows(contributions, len(t), "decisions contributions", (len(streams),))
            for i, stream in enumerate(streams):
                self._out.buffer(
                    f"recognition/llr/{path_part(stream)}",
                    scalar_columns,
                    t,
                    llr[:, i].copy(),
                    style=lambda i=i, stream=stream: rr.SeriesPoints(
                        names=[stream],
                        colors=[class_color(2 * i)],  # tab20's darker half: tab10
                        markers=[rr.components.MarkerShape.Circle],
                        marker_sizes=[4.0],
                    ),
                )
            tables = [
                _contribution_table(label, time, row, streams)
                for label, time, row in zip(texts, t, llr, strict=True)
            ]
            self._out.buffer("recognition/contribution", document_columns, t, tables)
        self._out.covered(t)


def _class_key(classes: Sequence[str]) -> str:
    """Each class's colour, the Null class's last, as a Markdown table."""
    rows = "\n".join(
        f"| {name} | `{hex_color(class_color(j))}` |" for j, name in enumerate(classes)
    )
    return "| class | colour |\n|---|---|\n" + rows + f"\n| Null | `{hex_color(NULL_COLOR)}` |"


def _streams_document(streams: Sequence[str]) -> str:
    """The modalities' order, as a Markdown list."""
    return "Modalities (the LLR lines; attention rows and columns), in order:\n\n" + "\n".join(
        f"{i}. {name}" for i, name in enumerate(streams)
    )


def _contribution_table(label: str, time: float, llr: np.ndarray, streams: Sequence[str]) -> str:
    """A decision's per-modality LLRs of its class, largest first, as Markdown."""
    rows = sorted(zip(streams, llr, strict=True), key=lambda r: -r[1])
    body = "\n".join(f"| {stream} | {value:+.2f} |" for stream, value in rows)
    return (
        f"**{label}** at {time:.1f} s: each modality's log-likelihood ratio for it "
        f"(sum {float(np.sum(llr)):+.2f})\n\n| modality | LLR |\n|---|---:|\n{body}"
    )
