"""The numba kernel: small pure functions over trajectory lanes (never imports the high-level stack)."""
