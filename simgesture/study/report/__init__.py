"""``report.md`` and its figures from a study's rows.

Success rates carry Wilson 95 % intervals (sound at 0 % and 100 %, unlike the normal
approximation). Targeted swaps are ranked by the drop in success against the oracle on the
same scenarios and seeds, then by the safety events they caused.
"""

from simgesture.study.report.document import write_report

__all__ = ["write_report"]
