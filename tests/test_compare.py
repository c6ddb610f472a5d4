"""``asv-jsbsim compare``: field-by-field diff of two result files with per-field thresholds.

The truths are constructed documents: one changed field is reported with both values and the
exit status 1, thresholds and ignore patterns decide what counts as a change, bad input exits 2.
"""

from __future__ import annotations

import json

import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.studies.compare import Threshold, compare, flatten

A = {"provenance": {"created_utc": "2026-01-01T00:00:00Z", "commit": "abc"},
     "case1_nominal": {"jsbsim": {"ladrc": {"ct_s": 1.184, "av_deg": 0.0421, "converged": True,
                                            "status": "ok"}}},
     "runs": [{"seed": 1, "acc": 2.5}, {"seed": 2, "acc": 2.6}]}


def _write(path, doc):
    path.write_text(json.dumps(doc))
    return str(path)


def _changed(doc, path, value):
    d = json.loads(json.dumps(doc))
    *head, last = path
    node = d
    for k in head:
        node = node[k]
    node[last] = value
    return d


def test_flatten_paths():
    f = flatten(A)
    assert f["case1_nominal.jsbsim.ladrc.ct_s"] == 1.184 and f["runs[1].acc"] == 2.6
    assert flatten({"a": {}, "b": []}) == {"a": {}, "b": []}


def test_a_changed_field_exits_1_and_is_printed(tmp_path, capsys):
    a = _write(tmp_path / "a.json", A)
    b = _write(tmp_path / "b.json", _changed(A, ["case1_nominal", "jsbsim", "ladrc", "ct_s"],
                                             1.185))
    assert main(["compare", a, a]) == 0
    assert main(["compare", a, b]) == 1
    out = capsys.readouterr().out
    assert "case1_nominal.jsbsim.ladrc.ct_s" in out and "1.184" in out and "1.185" in out
    assert "1 field(s) changed" in out
    # a per-field threshold of one sample lets it through; provenance is never compared
    assert main(["compare", a, b, "--field", "*.ct_s=0,1.5e-3"]) == 0


def test_types_lengths_and_added_fields(tmp_path):
    b = _changed(A, ["case1_nominal", "jsbsim", "ladrc", "converged"], 1)
    b["runs"].append({"seed": 3, "acc": 2.7})
    c = compare(A, b)
    kinds = {ch.path: ch.kind for ch in c.changes}
    assert kinds == {"case1_nominal.jsbsim.ladrc.converged": "changed",
                     "runs[2].seed": "only in B", "runs[2].acc": "only in B"}
    assert compare(A, {**A, "new_metric": 1.0}, added_ok=True).ok
    assert not compare({**A, "new_metric": 1.0}, A, added_ok=True).ok  # removed is a change
    assert compare(A, _changed(A, ["runs", 0, "acc"], 2.5 * (1 + 1e-7)),
                   default=Threshold(rel=1e-6)).ok


def test_thresholds_file_and_jsonl(tmp_path, capsys):
    a = tmp_path / "a.jsonl"
    b = tmp_path / "b.jsonl"
    a.write_text('{"run": 0, "acc": 1.0}\n{"run": 1, "acc": 2.0}\n')
    b.write_text('{"run": 0, "acc": 1.0}\n{"run": 1, "acc": 2.1}\n')
    assert main(["compare", str(a), str(b)]) == 1
    assert "[1].acc" in capsys.readouterr().out
    t = tmp_path / "th.toml"
    t.write_text('rel = 0\n[fields]\n"*.acc" = { rel = 0.1 }\n')
    assert main(["compare", str(a), str(b), "--thresholds", str(t)]) == 0


@pytest.mark.parametrize("args", [["--field", "nothing"], ["--rel", "-1"],
                                  ["--thresholds", "missing.toml"]])
def test_bad_input_exits_2(tmp_path, capsys, args):
    a = _write(tmp_path / "a.json", A)
    assert main(["compare", a, a, *args]) == 2
    assert "error:" in capsys.readouterr().err


def test_unreadable_files_exit_2(tmp_path, capsys):
    (tmp_path / "x.json").write_text("{not json")
    assert main(["compare", str(tmp_path / "x.json"), str(tmp_path / "x.json")]) == 2
    assert main(["compare", str(tmp_path / "none.json"), str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "not JSON" in err and "file not found" in err
