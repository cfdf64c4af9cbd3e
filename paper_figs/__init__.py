"""Reproduce the paper's figures and tables: ``python -m paper_figs``."""
