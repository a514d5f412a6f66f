"""What a failed block reports: where it is, what went wrong, what it
printed."""

import dataclasses

from .expected_output import mismatch


@dataclasses.dataclass
class Failure:
    block: object
    what: str
    output: str

    @staticmethod
    def from_output_check(block, printed):
        """None when the block has no text output block or it matches."""
        if block.output is None:
            return None
        problem = mismatch(block.output.text, printed)
        if problem is None:
            return None
        return Failure(block, f"{problem}\n(text output at "
                       f"{block.output.where})", printed)

    def __str__(self):
        shown = self.output.rstrip("\n")
        return (f"FAILED {self.block.where} ({self.block.lang}): {self.what}"
                + (f"\n--- its output:\n{shown}" if shown else
                   "\n--- it printed nothing"))
