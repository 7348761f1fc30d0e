"""HTML report: one page per design and an index (see :mod:`hasctl.report.build`)."""

from .build import DEFAULT_DESIGNS, build_report, report

__all__ = ["report", "build_report", "DEFAULT_DESIGNS"]
