"""The engines a checkpoint can run on (``inference``), named without loading either."""

ONNXRUNTIME, TORCH = "onnxruntime", "torch"
ENGINES = (ONNXRUNTIME, TORCH)
DEFAULT_ENGINE = ONNXRUNTIME  # the same decisions as torch's, about three times faster
