"""Column builders: the buffered parts of one entity's rows, joined into the component columns
of one ``send_columns`` chunk. Each takes the list of parts its entity was given."""

from __future__ import annotations

from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr

Columns = list[Any]
"""What an ``Archetype.columns(...)`` call gives (a list of component columns)."""


def scalar_columns(parts: list[np.ndarray]) -> Columns:
    return rr.Scalars.columns(scalars=np.concatenate(parts))


def text_columns(parts: list[tuple[list[str], list[str]]]) -> Columns:
    """Text-log lines, from parts of (texts, levels)."""
    return rr.TextLog.columns(
        text=[s for texts, _ in parts for s in texts],
        level=[lv for _, levels in parts for lv in levels],
    )


def pose_columns(parts: list[tuple[np.ndarray, np.ndarray]]) -> Columns:
    """Poses, from parts of (translations (n, 3), quaternions (n, 4) x-first)."""
    return rr.Transform3D.columns(
        translation=np.concatenate([p for p, _ in parts]),
        quaternion=np.concatenate([q for _, q in parts]),
    )


def strip_columns(parts: list[tuple[np.ndarray, list[int]]]) -> Columns:
    """Line strips, from parts of (strips, strips per row)."""
    strips = np.concatenate([s for s, _ in parts])
    return rr.LineStrips3D.columns(strips=strips).partition(
        [n for _, lengths in parts for n in lengths]
    )


def point_columns(parts: list[tuple[np.ndarray, list[int]]]) -> Columns:
    """Points, from parts of (points, points per row)."""
    return rr.Points3D.columns(positions=np.concatenate([p for p, _ in parts])).partition(
        [n for _, lengths in parts for n in lengths]
    )


def document_columns(parts: list[list[str]]) -> Columns:
    """Markdown documents, one per row."""
    texts = [text for block in parts for text in block]
    return rr.TextDocument.columns(text=texts, media_type=[rr.MediaType.MARKDOWN] * len(texts))


def goal_columns(parts: list[tuple[np.ndarray, np.ndarray]]) -> Columns:
    """Spheres, from parts of (centres, half sizes); each part is one row (maybe empty)."""
    return rr.Ellipsoids3D.columns(
        centers=np.concatenate([c for c, _ in parts]),
        half_sizes=np.concatenate([h for _, h in parts]),
    ).partition([len(c) for c, _ in parts])


def trail_columns(parts: list[list[np.ndarray]]) -> Columns:
    """Trail pieces, one line strip per row."""
    return rr.LineStrips3D.columns(strips=[s for strips in parts for s in strips])


def tensor_columns(parts: list[np.ndarray]) -> Columns:
    """Attention matrices (query x key), one per row."""
    # rr.Tensor.columns refuses batches ("Tensors do not support batches"): build one row's
    # arrow value per tensor with rr.Tensor and concatenate them into a column.
    arrays = []
    for block in parts:
        for matrix in block:
            (batch,) = rr.Tensor(matrix, dim_names=["query", "key"]).as_component_batches()
            arrays.append(batch.as_arrow_array())
    data = rr.components.TensorDataBatch(pa.concat_arrays(arrays))
    return [rr.ComponentColumn(rr.Tensor.descriptor_data(), data)]
