"""The README's Python examples run as printed (a user copies them first)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)


def test_the_readme_has_python_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.jsbsim
@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_example_runs(code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # any folder, as from an installed wheel; files they write
    # (ppc.csv) land here, not in the repo
    exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    assert capsys.readouterr().out.strip()  # each example prints its results


SHELL = re.findall(r"```sh\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
DEV_LINES = [line.split("#")[0].split()[1:] for block in SHELL for line in block.splitlines()
             if line.startswith("./dev ") and line.split()[1] not in ("test", "lint")]


def test_the_readme_shows_commands():
    assert len(DEV_LINES) >= 10


@pytest.mark.parametrize("argv", DEV_LINES, ids=[" ".join(a) for a in DEV_LINES])
def test_readme_command_lines_parse(argv):
    """Every `./dev COMMAND ...` line of the README names a real command with real options
    (argparse exits 2 on an unknown one; --help would exit 0)."""
    from asv_jsbsim.cli import build_parser

    args = build_parser().parse_args(argv)
    assert args.command == argv[0]


def _results_table(case: int) -> dict[str, dict[str, str]]:
    """The README's Results table of Case ``case``: {column header: {row label: cell}}."""
    text = (ROOT / "README.md").read_text()
    start = text.index(f"Case {case} (")
    lines = [ln for ln in text[start:].splitlines()[1:40] if ln.startswith("|")]
    lines = lines[:next((i for i in range(1, len(lines)) if lines[i].startswith("| index")),
                        len(lines))]
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines if "---" not in ln]
    head, body = rows[0], rows[1:]
    return {h: {r[0]: r[j] for r in body} for j, h in enumerate(head) if j}


#: README column → (plant, controller) of the golden records; README row → metric
COLUMNS = {"reduced LADRC": ("reduced", "ladrc"),
           "reduced PPC (kp = ωc²)": ("reduced", "ladrc_ppc"),
           "reduced PPC (printed kp = ρ∞ωc²)": ("reduced", "ladrc_ppc_printed_gain"),
           "JSBSim LADRC": ("jsbsim", "ladrc"), "JSBSim PPC (kp = ωc²)": ("jsbsim", "ladrc_ppc")}
ROWS = {"CT [s] (paper's, 1e-6°)": "ct_s", "settled 1e-3° [s]": "settle_1e-3_s",
        "AV [deg]": "av_deg", "SD [deg]": "sd_deg", "ACC [deg²·s]": "acc_deg2_s"}


@pytest.mark.parametrize("case", [1, 2])
def test_readme_results_are_the_golden_results(case):
    """The Results tables print what the tool computes: each cell against the golden record
    (which tests/test_golden.py checks against fresh runs), to the cell's printed digits."""
    import json

    scenario = {1: "case1_nominal", 2: "case2_perturbed"}[case]
    gold = json.loads((ROOT / "tests" / "golden" / f"{scenario}.json").read_text())["plants"]
    table = _results_table(case)
    checked = 0
    for col, (plant, ctrl) in COLUMNS.items():
        for row, key in ROWS.items():
            cell, value = table[col][row], gold[plant][ctrl]["metrics"][key]
            if value is None:
                assert cell.startswith(">"), (col, row, cell)
            else:
                digits = len(cell.split(".")[1]) if "." in cell else 0
                assert abs(float(cell) - value) <= 0.51 * 10.0 ** -digits, (col, row, cell, value)
            checked += 1
    assert checked == len(COLUMNS) * len(ROWS)
