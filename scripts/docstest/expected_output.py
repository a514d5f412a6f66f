"""Compares what a block printed with the text output block shown after it.

Lines compare exactly (trailing blanks and blank lines at the end aside),
with one wildcard, the ellipsis character U+2026: inside a line it stands
for any text (numbers that vary: times, ids, a PID); a line that is just
the ellipsis stands for any number of lines, none included."""

import re

ELLIPSIS = "\u2026"


def _lines(text):
    lines = [line.rstrip() for line in text.split("\n")]
    while lines and not lines[-1]:
        lines.pop()
    return lines


def _line_pattern(line):
    parts = [re.escape(part) for part in line.split(ELLIPSIS)]
    return re.compile("^" + ".*?".join(parts) + "$")


def _match(expected, actual):
    # Backtracking over the whole-line wildcards; pages show few lines.
    if not expected:
        return not actual
    head, rest = expected[0], expected[1:]
    if head == ELLIPSIS:
        return any(_match(rest, actual[k:]) for k in range(len(actual) + 1))
    return (bool(actual) and _line_pattern(head).match(actual[0]) is not None
            and _match(rest, actual[1:]))


def mismatch(expected_text, actual_text):
    """None when they match; otherwise a message showing both."""
    expected, actual = _lines(expected_text), _lines(actual_text)
    if _match(expected, actual):
        return None
    return ("the output does not match the text output block "
            f"({ELLIPSIS} matches anything):\n--- expected\n" +
            "\n".join(expected) + "\n--- printed\n" + "\n".join(actual))
