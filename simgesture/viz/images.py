"""Camera frames and photos, encoded for the recording: frames as JPEG, photos as PNG."""

from __future__ import annotations

import io
from typing import Any

import imageio.v3 as iio
import numpy as np
import rerun as rr
from PIL import Image

from simgesture.viz.checks import as_rgb_image
from simgesture.viz.columns import Columns


def camera_frame_columns(image: Any, jpeg_quality: int) -> Columns:
    """One onboard camera frame (uint8 RGB) as a JPEG of ``jpeg_quality`` (1..100)."""
    if not 1 <= int(jpeg_quality) <= 100:
        raise ValueError(f"camera: jpeg_quality must be in 1..100, got {jpeg_quality}")
    # Pillow directly: the bytes imageio's Pillow plugin writes, in a fifth of its time (1.3
    # against 0.26 ms a frame, its plugin lookup per call).
    buffer = io.BytesIO()
    Image.fromarray(as_rgb_image(image, "camera")).save(
        buffer, format="JPEG", quality=int(jpeg_quality)
    )
    return rr.EncodedImage.columns(blob=[buffer.getvalue()], media_type=["image/jpeg"])


def photo_columns(image: Any) -> Columns:
    """One photo (uint8 RGB) as a PNG: lossless."""
    blob = _image_bytes(as_rgb_image(image, "photo"), ".png")
    return rr.EncodedImage.columns(blob=[blob], media_type=["image/png"])


def _image_bytes(image: np.ndarray, extension: str, **kwargs: Any) -> bytes:
    return bytes(iio.imwrite("<bytes>", image, extension=extension, **kwargs))
