"""A trained recogniser deployed: the ONNX export, its runtime, threads and the model card."""
