"""inclino coverage: gcovr's JSON to per-file line/branch figures and untaken branches."""

from __future__ import annotations

from pathlib import Path

from inclino.verification import coverage as cov


def test_group_from_counts_and_lists_untaken_branches(tmp_path: Path) -> None:
    src = tmp_path / "build" / "l2" / "generated" / "inc_x.c"
    src.parent.mkdir(parents=True)
    src.write_text("int f(int a)\n{\n    if (a > 3) {\n        return 1;\n    }\n"
                   "    return 0;\n}\n")
    data = {"files": [{"file": "build/l2/generated/inc_x.c", "lines": [
        {"line_number": 3, "count": 5, "function_name": "f", "branches": [
            {"branchno": 0, "count": 5}, {"branchno": 1, "count": 0}]},
        {"line_number": 4, "count": 0, "branches": []},
        {"line_number": 6, "count": 5, "branches": []},
    ]}]}
    g = cov.group_from(data, "generated", "build/l2/", tmp_path)
    [f] = g.files
    assert f.path == "generated/inc_x.c"
    assert (f.lines_hit, f.lines, f.branches_taken, f.branches) == (2, 3, 1, 2)
    assert f.untaken == [{"line": 3, "branch": 1, "line_count": 5, "function": "f",
                          "source": "if (a > 3) {"}]
    assert g.lines == (2, 3) and g.branches == (1, 2)
    text = cov.table([g])
    assert "generated/inc_x.c" in text and "50.0 %" in text
    assert cov.to_json([g], {"verify": "x"})["groups"][0]["branches"] == [1, 2]
