"""Reads the code blocks of a Markdown page and their markers.

Every fence of a user page says what the docs test does with it, in its
info string (docs/dev/testing.md, "The docs test"):

  ```bash run            executed; must exit 0
  ```bash run exit=1     executed; must exit 1 (a documented "no")
  ```python run          executed, in order, in one process per page
  ```ts run              concatenated per page into one module, run by node
  ```LANG no-run: WHY    shown only; WHY says why ("never returns", ...)
  ```text output         what the run block just before it prints
"""

import dataclasses
import re

RUN_LANGUAGES = ("bash", "python", "ts", "cpp")
_FENCE = re.compile(r"^(\s*)(```+|~~~+)(.*)$")
_EXIT = re.compile(r"^exit=(\d+)$")


@dataclasses.dataclass
class Block:
    path: str  # as given, e.g. docs/api.md
    line: int  # 1-based line of the opening fence
    info: str  # the whole info string
    lang: str = ""
    kind: str = ""  # "run", "no-run" or "output"
    reason: str = ""  # no-run only
    exit_status: int = 0  # run only
    text: str = ""  # the body, indentation of the fence removed
    output: "Block | None" = None  # run only: the text output block after it

    @property
    def where(self):
        return f"{self.path}:{self.line}"


class MarkerError(Exception):
    """A fence without a valid marker; the message names file:line."""


def _parse_info(block):
    info = block.info.strip()
    m = re.match(r"^(\S+)\s+no-run:\s*(.*)$", info)
    if m:
        block.lang, block.kind, block.reason = m.group(1), "no-run", m.group(2)
        if not block.reason.strip():
            raise MarkerError(f"{block.where}: no-run needs a reason "
                              f"(```{block.lang} no-run: WHY)")
        return
    words = info.split()
    if words == ["text", "output"]:
        block.lang, block.kind = "text", "output"
        return
    if len(words) >= 2 and words[1] == "run":
        block.lang, block.kind = words[0], "run"
        if block.lang not in RUN_LANGUAGES:
            raise MarkerError(
                f"{block.where}: ```{block.lang} run: only "
                f"{', '.join(RUN_LANGUAGES)} blocks can run")
        for word in words[2:]:
            m = _EXIT.match(word)
            if not m:
                raise MarkerError(f"{block.where}: unknown run option "
                                  f"'{word}' (known: exit=N)")
            block.exit_status = int(m.group(1))
        return
    raise MarkerError(
        f"{block.where}: code block without a marker (info string "
        f"'{info}'): write ```LANG run, ```LANG no-run: REASON or "
        f"```text output (docs/dev/testing.md, \"The docs test\")")


def read_blocks(path, text):
    """The page's blocks in order, output blocks attached to their run block.

    Raises MarkerError listing every bad fence of the page."""
    blocks, errors = [], []
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence, info = m.group(1), m.group(2), m.group(3)
        block = Block(path=path, line=i + 1, info=info)
        body = []
        i += 1
        while i < len(lines):
            close = _FENCE.match(lines[i])
            if (close and close.group(2).startswith(fence[0] * len(fence))
                    and not close.group(3).strip()):
                break
            line = lines[i]
            # A fence inside a list item is indented; so is its body.
            body.append(line[len(indent):] if line.startswith(indent) else
                        line.lstrip())
            i += 1
        else:
            errors.append(f"{block.where}: fence never closed")
        i += 1
        block.text = "\n".join(body) + "\n"
        try:
            _parse_info(block)
        except MarkerError as e:
            errors.append(str(e))
            continue
        if block.kind == "output":
            before = blocks[-1] if blocks else None
            if before is None or before.kind != "run" or before.output:
                errors.append(f"{block.where}: a text output block must "
                              f"follow a run block directly")
                continue
            before.output = block
            continue
        blocks.append(block)
    if errors:
        raise MarkerError("\n".join(errors))
    return blocks
