"""Figures drawn with matplotlib (headless), shared by the commands."""
