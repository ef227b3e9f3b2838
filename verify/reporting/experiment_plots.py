"""The figures of ``zeta-verify experiments``: drawn in :mod:`verify.figures.experiments` (the one
home for figures); re-exported here for the import path of earlier releases."""

from __future__ import annotations

from verify.figures.experiments import COLORS, DPI, TITLES, plot_environment, plot_final_errors, plot_panels

__all__ = ["COLORS", "DPI", "TITLES", "plot_environment", "plot_final_errors", "plot_panels"]
