"""Recognition data: windows cut from sessions, folds, segments, metrics, normalisation."""
