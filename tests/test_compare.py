"""``asv-jsbsim compare``: field-by-field diff of two result files with per-field thresholds.

The truths are constructed documents: one changed field is reported with both values and the
exit status 1, thresholds and ignore patterns decide what counts as a change, bad input exits 2.
"""

from __future__ import annotations

import json

import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.errors import UsageError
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
                                  ["--abs", "inf"], ["--rel", "nan"],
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


# -- NaN and infinities, provenance timestamps, .jsonl row order, malformed input -------------
@pytest.mark.parametrize(("a", "b", "same"), [
    (1.0, float("nan"), False), (float("nan"), 1.0, False), (float("nan"), float("nan"), True),
    (float("inf"), 1.0, False), (1.0, float("inf"), False), (float("inf"), float("inf"), True),
    (float("inf"), float("-inf"), False), (10**400, 1.0, False), (10**400, 10**400, True)],
    ids=["1-nan", "nan-1", "nan-nan", "inf-1", "1-inf", "inf-inf", "inf-minf", "huge-1",
         "huge-huge"])
def test_nan_and_infinity_equal_only_themselves(a, b, same):
    c = compare({"a": a}, {"a": b})
    assert c.ok is same
    assert all(isinstance(ch.delta(), str) for ch in c.changes)  # no crash showing them


def test_nan_against_a_number_exits_1(tmp_path, capsys):
    a = tmp_path / "a.json"
    n = tmp_path / "n.json"
    a.write_text('{"a": 1.0}')
    n.write_text('{"a": NaN}')
    assert main(["compare", str(a), str(n)]) == 1
    assert main(["compare", str(n), str(n)]) == 0
    assert "1 field(s) changed" in capsys.readouterr().out


def _jsonl(path, lines):
    path.write_text("".join(json.dumps(x) + "\n" for x in lines))
    return str(path)


def _header(created):
    return {"header": {"format": "asv-jsbsim-montecarlo/1", "seed": 7, "created": created,
                       "provenance": {"created_utc": created}}}


def test_two_same_seed_studies_with_rows_in_another_order_are_the_same(tmp_path, capsys):
    rows = [{"run": r, "controller": c, "status": "ok", "metrics": {"acc": r + len(c)}}
            for c in ("ladrc", "ladrc_ppc") for r in range(3)]
    a = _jsonl(tmp_path / "a.jsonl", [_header("2026-01-01T00:00:00+0000"), *rows])
    b = _jsonl(tmp_path / "b.jsonl", [_header("2026-01-02T09:30:00+0000"), *rows[::-1]])
    assert main(["compare", a, b]) == 0
    assert "same" in capsys.readouterr().out
    changed = [dict(r) for r in rows[::-1]]
    changed[1] = {**changed[1], "status": "failed"}  # run 1 of ladrc_ppc
    c = _jsonl(tmp_path / "c.jsonl", [_header("x"), *changed])
    assert main(["compare", a, c]) == 1
    out = capsys.readouterr().out
    assert "[run=1, controller=ladrc_ppc].status" in out and "1 field(s) changed" in out


def test_the_created_timestamp_of_a_bench_report_is_ignored():
    a = {"mode": "quick", "created": "2026-01-01T00:00:00+0000", "loop_rate": 3.0}
    assert compare(a, {**a, "created": "2026-02-01T00:00:00+0000"}).ok


def test_deeply_nested_json_exits_2(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    assert main(["compare", str(deep), str(deep)]) == 2
    assert "nested too deeply" in capsys.readouterr().err
    doc: dict = {}
    node = doc
    for _ in range(5000):
        node["a"] = {}
        node = node["a"]
    node["a"] = 1
    with pytest.raises(UsageError, match="nested too deeply"):
        compare(doc, doc)


def test_an_integer_of_too_many_digits_exits_2(tmp_path, capsys):
    big = tmp_path / "big.json"
    big.write_text('{"a": ' + "9" * 5000 + "}")
    assert main(["compare", str(big), str(big)]) == 2
    assert "not JSON" in capsys.readouterr().err


@pytest.mark.parametrize("text", ["fields = 3\n", 'fields = "x"\n', "fields = [1]\n"])
def test_a_wrongly_typed_fields_entry_is_a_problem(tmp_path, capsys, text):
    a = _write(tmp_path / "a.json", A)
    t = tmp_path / "th.toml"
    t.write_text(text)
    assert main(["compare", a, a, "--thresholds", str(t)]) == 2
    err = capsys.readouterr().err
    assert "fields: expected a table" in err and str(t) in err


def test_a_folder_or_a_binary_file_is_named_as_such(tmp_path, capsys):
    (tmp_path / "run1").mkdir()
    (tmp_path / "pitch.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    for bad, says in (("run1", "is a folder"), ("pitch.png", "not a text file")):
        assert main(["compare", str(tmp_path / bad), str(tmp_path / bad)]) == 2
        err = capsys.readouterr().err
        assert says in err and "Errno" not in err and "codec" not in err


def test_timings_per_plant_are_ignored_by_default(tmp_path, capsys):
    """tune's timings are tables ({"jsbsim": s}): two identical studies differ only there."""
    a = _write(tmp_path / "a.json", {"wall_s": {"jsbsim": 1.0}, "settings": {"cpu_s": {"r": 2.0}},
                                     "x": 1.0})
    b = _write(tmp_path / "b.json", {"wall_s": {"jsbsim": 3.0}, "settings": {"cpu_s": {"r": 5.0}},
                                     "x": 1.0})
    assert main(["compare", a, b]) == 0


@pytest.mark.parametrize("args, says", [
    (["--field", "a=1,nan"], "finite numbers ≥ 0"),
    (["--field", "*=inf"], "finite numbers ≥ 0"),
])
def test_non_finite_field_rules_are_refused(tmp_path, capsys, args, says):
    """--field a=1,nan flagged identical files as changed ("allowed nan"); *=inf passed any
    difference, while --rel inf was refused."""
    a = tmp_path / "a.json"
    a.write_text('{"a": 1}')
    assert main(["compare", str(a), str(a), *args]) == 2
    assert says in capsys.readouterr().err


@pytest.mark.parametrize("text", ["rel = 1" + "0" * 400, "rel = inf", "[fields]\n\"a\" = { abs = "
                                  "1" + "0" * 400 + " }"])
def test_huge_or_infinite_thresholds_are_refused(tmp_path, capsys, text):
    """An integer too large for a float in a thresholds file was an internal error
    (OverflowError), inf passed any difference."""
    a, th = tmp_path / "a.json", tmp_path / "th.toml"
    a.write_text('{"a": 1}')
    th.write_text(text + "\n")
    assert main(["compare", str(a), str(a), "--thresholds", str(th)]) == 2
    assert "must be finite numbers ≥ 0" in capsys.readouterr().err


def test_a_huge_tolerance_is_a_clear_error():
    """max = 10**400 in a tolerances file: OverflowError, exit 3."""
    from asv_jsbsim.errors import ToleranceError
    from asv_jsbsim.studies.validation.tolerances import parse_tolerances

    doc = {"tolerances": {"linearisation": {"full": {"zeta_jsbsim": {
        "max": 10**400, "reason": "x"}}}}}
    with pytest.raises(ToleranceError, match="max: expected a finite number"):
        parse_tolerances(doc)


def test_baselines_from_two_installs_compare_equal(tmp_path, capsys):
    """Two identical gates whose tolerances file sits at different paths (CI and a laptop)
    differed by 'tolerances_file', exit 1."""
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps({"tolerances_file": "/ci/validation/tolerances.toml", "q": 1.0}))
    b.write_text(json.dumps({"tolerances_file": "/home/me/tolerances.toml", "q": 1.0}))
    assert main(["compare", str(a), str(b)]) == 0
    assert main(["compare", str(a), str(b), "--no-default-ignore"]) == 1


def test_files_of_different_kinds_are_not_compared(tmp_path, capsys):
    """A results.jsonl against a summary.json, or two JSON results of different formats, gave
    exit 1 with every field 'changed'; they are not comparable: exit 2."""
    rows, summ = tmp_path / "results.jsonl", tmp_path / "summary.json"
    rows.write_text('{"header": {"format": "asv-jsbsim-montecarlo/1"}}\n'
                    '{"run": 0, "controller": "c", "status": "ok", "metrics": {"a": 1}}\n')
    summ.write_text('{"runs": 1, "c": {"a": {"mean": 1}}}')
    assert main(["compare", str(rows), str(summ)]) == 2
    assert "different kinds of result" in capsys.readouterr().err
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text('{"format": "asv-jsbsim gate baseline", "x": 1}')
    b.write_text('{"format": "asv-jsbsim-bench/1", "x": 1}')
    assert main(["compare", str(a), str(b)]) == 2
    b.write_text('{"format": "asv-jsbsim gate baseline", "x": 1}')
    assert main(["compare", str(a), str(b)]) == 0
