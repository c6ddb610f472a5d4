"""JUnit XML, the report format every CI system displays (one test case per checked quantity).

The schema is the common one of Ant/Jenkins/pytest: ``<testsuites>`` of ``<testsuite>`` with
``tests``/``failures``/``skipped`` counts, each ``<testcase classname name time>`` holding an
optional ``<failure message>`` or ``<skipped message>``. Written with ElementTree, so every
text is escaped.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = ["JUnitCase", "junit_xml"]


@dataclass(frozen=True)
class JUnitCase:
    """One test case; ``failure`` (a one-line message) marks it failed, ``details`` is the body."""

    classname: str
    name: str
    failure: str | None = None
    details: str = ""
    skipped: str | None = None
    time_s: float = 0.0


#: Characters no XML 1.0 document may contain (a tolerance's reason may hold them).
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def junit_xml(suites: Mapping[str, Sequence[JUnitCase]], *, name: str,
              time_s: float = 0.0) -> str:
    """The XML document of ``{suite name: cases}``."""
    root = ET.Element("testsuites", name=name)
    total = failed = skipped = 0
    for suite_name, cases in suites.items():
        nf = sum(c.failure is not None for c in cases)
        ns = sum(c.skipped is not None and c.failure is None for c in cases)
        suite = ET.SubElement(root, "testsuite", name=suite_name, tests=str(len(cases)),
                              failures=str(nf), errors="0", skipped=str(ns),
                              time=f"{sum(c.time_s for c in cases):.3f}")
        for c in cases:
            case = ET.SubElement(suite, "testcase", classname=c.classname, name=c.name,
                                 time=f"{c.time_s:.3f}")
            if c.failure is not None:
                ET.SubElement(case, "failure", message=c.failure,
                              type="AssertionError").text = c.details or c.failure
            elif c.skipped is not None:
                ET.SubElement(case, "skipped", message=c.skipped)
            elif c.details:
                ET.SubElement(case, "system-out").text = c.details
        total, failed, skipped = total + len(cases), failed + nf, skipped + ns
    root.set("tests", str(total))
    root.set("failures", str(failed))
    root.set("errors", "0")
    root.set("skipped", str(skipped))
    root.set("time", f"{time_s:.3f}")
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode")  # markup holds none of _NOT_XML
    return '<?xml version="1.0" encoding="utf-8"?>\n' + _NOT_XML.sub("\ufffd", text) + "\n"
