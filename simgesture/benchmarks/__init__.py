"""Benchmarks behind ``simgesture bench``: each prints its figures. Their options live in
``arguments``, each benchmark's ``run(args)`` in its own module."""
