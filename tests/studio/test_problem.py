"""reebkin.studio.problem: one line per problem, one aligned table."""

import pytest

from reebkin.studio.problem import Problem, format_table


def test_a_problem_is_one_line_and_the_table_is_aligned():
    problems = [Problem("error", "calibration.json", "c01", None, "K has fx = 0", "set the focal length"),
                Problem("warning", "c00/13.png", "c00", 13, "all white", "check it")]
    assert problems[0].line() == "calibration.json: camera 'c01': K has fx = 0; set the focal length"
    lines = format_table(problems).splitlines()
    column = lines[0].index("camera")
    assert len(lines) == 3 and lines[1].index(" c01 ") + 1 == lines[2].index(" c00 ") + 1 == column
    with pytest.raises(ValueError, match="severity"):
        Problem("fatal", "", "", None, "x", "y")



def test_empty_table_is_the_header():
    assert format_table([]).split() == ["severity", "file", "camera", "frame", "problem", "fix"]


def test_constructors_fill_empty_fields():
    p = Problem.warning(None, None, None, "m", "f")
    assert (p.severity, p.file, p.camera, p.frame, p.line()) == ("warning", "", "", None, "m; f")
