"""Online decisions: decision rules and their evidence, stream liveness, crediting, replay,
operating points and the online recogniser a mission runs.

Kept free of imports: ``missions.scoring`` imports ``decisions.rules`` and must not load torch.
"""
