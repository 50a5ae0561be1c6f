"""A search's report to read in a browser: one self-contained HTML file.

The page shows the scene (SVG), the paper's Table 1 for every successful design (sortable,
filterable by DOF and outcome), sliders for the weights of eq. (25) that re-rank the designs in
the page, the recorded test trajectories of the best designs animated over the scene with
their COAR plots (eq. 22), and the search's history, settings and package versions.

- :mod:`~agents.report.payload`: the data the page shows;
- :mod:`~agents.report.scene_svg`: the scene as SVG (palette and field shading of
  :mod:`armbox_gym.render`);
- :mod:`~agents.report.page`: the templates (``templates/``) filled in;
- :mod:`~agents.report.build`: opening a run and writing its report.
"""

from __future__ import annotations

from agents.report.build import ReportError, build_report, load_run, report_path, write_report
from agents.report.payload import DEFAULT_TOP, report_payload

__all__ = [
    "DEFAULT_TOP",
    "ReportError",
    "build_report",
    "load_run",
    "report_path",
    "report_payload",
    "write_report",
]
