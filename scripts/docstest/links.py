"""Relative links of the docs must lead somewhere: a page that moves (to
docs/dev/, say) or a link with a typo fails the docs test, naming file:line."""

import os
import re

# [text](target) and ![alt](target); the #fragment is not checked.
_LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)\s]*)?\)")


def broken(root, path, text):
    """'file:line: ...' for each relative link of `path` (repo-relative)
    whose target does not exist."""
    problems = []
    base = os.path.dirname(os.path.join(root, path))
    for number, line in enumerate(text.split("\n"), 1):
        for m in _LINK.finditer(line):
            target = m.group(1)
            if re.match(r"^[a-z]+:", target):  # http:, https:, mailto:
                continue
            if not os.path.exists(os.path.normpath(os.path.join(base,
                                                                target))):
                problems.append(f"{path}:{number}: link to {target}, which "
                                "does not exist")
    return problems
