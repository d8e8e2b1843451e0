"""Colours shared by the static figures and the dashboard (no plotting library imported)."""

COLORS: dict[str, str] = {
    "band_outer": "#9ecae1",
    "band_inner": "#3182bd",
    "median": "#08306b",
    "envelope": "#636363",
    "trajectory": "#d62728",
    "state": "#7f7f7f",
    "maximum": "#d62728",
    "minimum": "#1f77b4",
    "reference": "#2ca02c",
}
