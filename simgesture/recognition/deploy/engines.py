"""The engines a checkpoint can run on (``inference``), named without loading either."""

ONNXRUNTIME, TORCH = "onnxruntime", "torch"
ENGINES = (ONNXRUNTIME, TORCH)
DEFAULT_ENGINE = ONNXRUNTIME  # the same decisions as torch's, about three times faster


def engine_for(engine: str, enrol: bool) -> str:
    """What runs a model: ``engine``, except under enrolment, which adapts the model's head
    and flies it in torch (only torch trains)."""
    return TORCH if enrol else engine
