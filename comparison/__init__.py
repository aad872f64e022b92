"""Experiments that reproduce the paper's figures and tables and compare learners."""
