"""Analyses of ensembles and events: compute only, no plotting."""
