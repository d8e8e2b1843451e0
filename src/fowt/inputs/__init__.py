"""Stochastic inputs: seeds, the environment, hub-height wind and irregular waves."""
