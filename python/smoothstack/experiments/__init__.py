"""The paper's experiments (Keith et al., IROS 2011, Section VI).

:mod:`smoothstack.experiments.paper` reproduces Section VI on TALOS: the
head / right hand / left hand sequence run with the classic and the smooth stack
(VI-A), then tracked by PD-servoed joints (VI-B), and written as a report.
"""

from __future__ import annotations

__all__ = ["paper"]
