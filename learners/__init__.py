"""Learners that scikit-learn lacks (PSOM, local PSOM) and adapters for RL policies."""
