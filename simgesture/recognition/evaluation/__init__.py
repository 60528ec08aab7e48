"""Evaluating a trained recogniser on a dataset: what each modality contributes to its
decisions, and the operating points the loop would use and what they trade."""
