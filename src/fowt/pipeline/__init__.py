"""The pipeline: the study config, the stage commands and the STAC catalog."""
