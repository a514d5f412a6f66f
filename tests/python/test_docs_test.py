"""The docs test itself (scripts/docs_test.py, docs/dev/testing.md "The docs
test"): its markers, its output comparison, and that a documented command
which does not match the code fails it, naming the page's line."""

import os
import subprocess
import sys

import pytest

from conftest import BUILD, ROOT, skip_or_fail

sys.path.insert(0, str(ROOT / "scripts"))
from docstest.expected_output import mismatch  # noqa: E402
from docstest.fences import MarkerError, read_blocks  # noqa: E402

FENCE = "```"


def page(*lines):
    return "\n".join(lines) + "\n"


def test_every_fence_needs_a_marker_named_by_file_and_line():
    text = page("# t", "", FENCE + "sh", "ls", FENCE, "", FENCE + "python",
                "x = 1", FENCE)
    with pytest.raises(MarkerError) as e:
        read_blocks("docs/t.md", text)
    assert "docs/t.md:3: code block without a marker" in str(e.value)
    assert "docs/t.md:7: code block without a marker" in str(e.value)


def test_markers_are_read():
    text = page(FENCE + "bash run", "d2ctl fk 0 0", FENCE,
                FENCE + "text output", "o = …", FENCE,
                FENCE + "bash run exit=1", "d2ctl reach 0 -300", FENCE,
                FENCE + "cpp no-run: an excerpt", "int x;", FENCE,
                "  " + FENCE + "python run", "  print(1)", "  " + FENCE)
    run, no, excerpt, indented = read_blocks("p.md", text)
    assert (run.kind, run.lang, run.output.text) == ("run", "bash", "o = …\n")
    assert (no.exit_status, no.output) == (1, None)
    assert (excerpt.kind, excerpt.reason) == ("no-run", "an excerpt")
    assert indented.text == "print(1)\n"  # a fence inside a list item


@pytest.mark.parametrize("info", ["sh run", "bash no-run:", "bash run now",
                                  "text"])
def test_bad_markers_are_refused(info):
    with pytest.raises(MarkerError):
        read_blocks("p.md", page(FENCE + info, "x", FENCE))


def test_an_output_block_must_follow_a_run_block():
    text = page(FENCE + "bash no-run: output", "x", FENCE,
                FENCE + "text output", "x", FENCE)
    with pytest.raises(MarkerError, match="p.md:4: a text output block"):
        read_blocks("p.md", text)


def test_the_ellipsis_matches_text_in_a_line_and_lines_of_its_own():
    assert mismatch("o = (…) mm", "o = (1.5, -2) mm\n") is None
    assert mismatch("first\n…\nlast", "first\na\nb\nlast\n") is None
    assert mismatch("first\n…\nlast", "first\nlast") is None
    assert mismatch("a  \n\n", "a\n") is None
    assert mismatch("o = 1 mm", "o = 2 mm") is not None
    assert mismatch("a\nb", "a") is not None


def run_docs_test(tmp_path, text):
    if not (BUILD / "bin" / "d2ctl").exists():
        skip_or_fail(f"{BUILD}/bin/d2ctl is not built")
    doc = tmp_path / "page.md"
    doc.write_text(text)
    env = dict(os.environ, D2DELTA_BUILD_DIR=str(BUILD))
    env.pop("D2DELTA_DOCS_TEST_NETNS", None)
    done = subprocess.run(
        ["/usr/bin/python3", str(ROOT / "scripts" / "docs_test.py"),
         str(doc)], env=env, capture_output=True, text=True, timeout=120)
    if "SKIPPED" in done.stdout:
        skip_or_fail(done.stdout.strip())
    return done


def test_a_page_that_matches_the_code_passes(tmp_path):
    done = run_docs_test(tmp_path, page(
        FENCE + "bash run", "d2ctl fk 0.2 -0.1", FENCE,
        FENCE + "text output", "o = (-4.801082059, -124.382498598) mm", "…",
        FENCE))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "all" in done.stdout and "passed" in done.stdout


def test_a_command_or_an_output_that_does_not_match_fails(tmp_path):
    done = run_docs_test(tmp_path, page(
        "text", "",
        FENCE + "bash run", "d2ctl fk 0.2 -0.1 --no-such-flag", FENCE,
        FENCE + "bash run", "d2ctl fk 0.2 -0.1", FENCE,
        FENCE + "text output", "o = (1, 2) mm", FENCE))
    assert done.returncode == 1
    assert "page.md:3 (bash): exit status 2, expected 0" in done.stderr
    assert "page.md:6 (bash): the output does not match" in done.stderr


def test_a_link_that_leads_nowhere_is_named_by_file_and_line(tmp_path):
    from docstest.links import broken
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "api.md").write_text("")
    text = page("[api](api.md) [web](https://example.org) [x](api.md#errors)",
                "see [gone](dev/gone.md)")
    assert broken(str(tmp_path), "docs/page.md", text) == [
        "docs/page.md:2: link to dev/gone.md, which does not exist"]
