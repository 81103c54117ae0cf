"""Robustness monitor: the exact quantitative semantics of the core IR on recorded traces.

``robustness_signal(phi, signals)`` gives rho(phi, k) for every sample; ``evaluate(spec,
signals)`` gives each requirement's verdict. docs/semantics.md is the definition;
``stlc.monitor.reference`` is the same definition as plain loops (the test oracle).
"""

from stlc.monitor.result import MonitorResult, RequirementResult, evaluate
from stlc.monitor.semantics import check_signals, robustness, robustness_signal, robustness_signals

__all__ = [
    "MonitorResult", "RequirementResult", "check_signals", "evaluate", "robustness",
    "robustness_signal", "robustness_signals",
]
