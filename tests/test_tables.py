"""The reproduction table cannot mislead: settle times beside the paper's CT, '≥' ratios when
LADRC never settles, no first-entry time at a loose tolerance, the horizon of a time not
reached. Metrics are crafted so that the right answer is known."""

from __future__ import annotations

from asv_jsbsim import paper
from asv_jsbsim.output.tables import comparison_table, metrics_table, settle_ratio


def metrics(ct=None, s3=None, s4=None, s6=None, out3=None, out4=None, out6=None, av=0.05):
    return {"ct_s": ct, "ct_1e-3_s": 0.877, "settle_1e-3_s": s3, "settle_1e-4_s": s4,
            "settle_1e-6_s": s6, "last_out_1e-3_s": out3, "last_out_1e-4_s": out4,
            "last_out_1e-6_s": out6, "av_deg": av, "sd_deg": 0.17, "acc_deg2_s": 0.69}


# LADRC passed through zero at 0.877 s and never settled; PPC settled to 1e-3° at 1.276 s
LADRC = metrics(out3=3.999, out4=3.999, out6=3.999, av=0.0677)
PPC = metrics(s3=1.276, out3=1.275, out4=3.999, out6=3.999, av=0.0434)


def test_ratio_is_a_lower_bound_when_ladrc_never_settles():
    # LADRC settles, if ever, after its last sample outside: after 4.0 s
    assert settle_ratio(LADRC, PPC, "settle_1e-3_s", 1e-3) == "≥ 3.13 : 1"
    assert settle_ratio(PPC, LADRC, "settle_1e-3_s", 1e-3) == "≤ 0.32 : 1"
    assert settle_ratio(LADRC, PPC, "settle_1e-4_s", 1e-3) == "—"  # neither settled
    both = metrics(s3=2.0, out3=1.999)
    assert settle_ratio(both, PPC, "settle_1e-3_s", 1e-3) == f"{2.0 / 1.276:.2f} : 1"


def test_comparison_table_uses_settle_times_where_the_paper_ct_is_not_reached():
    text = comparison_table({"ladrc": LADRC, "ladrc_ppc": PPC}, paper.TABLES["case1"],
                            horizon_s=4.0, h=1e-3)
    rows = {line.split("  ")[0]: line for line in text.splitlines()}
    ct = next(v for k, v in rows.items() if k.startswith("CT t_c"))
    assert "not in 4 s" in ct and "≥ 3.13 : 1 (settled 1e-3°)" in ct
    settle = next(v for k, v in rows.items() if k.startswith("settled 1e-3"))
    assert "1.276" in settle and "≥ 3.13 : 1" in settle
    # the first entry of LADRC into 1e-3° (0.877 s, it left again) is not in the table
    assert "0.877" not in text and "first within" not in text
    assert "2.68 : 1" in ct  # the paper's own ratio stays beside ours


def test_comparison_table_keeps_the_paper_ct_ratio_when_both_reach_it():
    a, b = metrics(ct=2.873, s3=1.445, s6=2.873), metrics(ct=1.123, s3=0.575, s6=1.25)
    text = comparison_table({"ladrc": a, "ladrc_ppc": b}, paper.TABLES["case1"])
    ct = next(line for line in text.splitlines() if line.startswith("CT t_c"))
    assert f"{2.873 / 1.123:.2f} : 1" in ct and "settled" not in ct


def test_metrics_table_shows_a_first_entry_only_beside_its_settle_times():
    text = metrics_table({"ladrc": LADRC, "ladrc_ppc": PPC})
    lines = text.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("first within 1e-3"))
    assert "may leave again" in lines[first]
    assert [lines[first + j].split()[1] for j in (1, 2, 3)] == ["1e-3", "1e-4", "1e-6"]
    assert "not settled" in lines[first + 1]


def test_markdown_cells_and_junit_text_cannot_break_their_documents():
    """A tolerance's reason with a line break, a bar or a control character (an ANSI colour
    code) split its Markdown row and made the JUnit file invalid XML."""
    import xml.etree.ElementTree as ET

    from asv_jsbsim.output.junit import JUnitCase, junit_xml
    from asv_jsbsim.output.tables import grid

    md = grid(["quantity", "reason"], [["max |e1|/ρ", "two\nlines | and a bar"]], markdown=True)
    lines = md.splitlines()
    assert lines[2] == "| max \\|e1\\|/ρ | two lines \\| and a bar |" and len(lines) == 3
    reason = "red \x1b[31m\x01 text"
    doc = junit_xml({"gate": [JUnitCase("c", "q", failure=reason, details=reason)]}, name="g")
    case = ET.fromstring(doc.split("\n", 1)[1]).find(".//failure")
    assert case.get("message") == "red \ufffd[31m\ufffd text"
