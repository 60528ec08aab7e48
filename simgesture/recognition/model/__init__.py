"""The recogniser itself: its settings, encoders, fusion, the network, the baseline and the
checkpoint that holds them (and which device subsets it can decide from)."""
