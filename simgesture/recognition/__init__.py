"""Recognition, in layers that import only downwards: ``data`` (windows, folds, metrics),
``model`` (the fused classifier and its checkpoint), ``deploy`` (ONNX export and runtime),
``decisions`` (online decision rules and the online recogniser), and on top ``evaluation``
(what each modality contributes, the operating points' trade-off) and ``training``."""
