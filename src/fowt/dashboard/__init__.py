"""The Panel dashboard of a results folder."""
