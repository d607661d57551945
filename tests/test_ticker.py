"""Progress as plain lines when stderr is not a terminal (logs, CI)."""
import io

from gearbox_base.ticker import Ticker


def test_plain_lines_at_intervals_and_at_the_end():
    out = io.StringIO()
    with Ticker(10, "designs", every_s=0.0, stream=out) as t:
        for i in range(10):
            t.advance(note=f"best {i}")
    lines = out.getvalue().splitlines()
    assert len(lines) == 10 and lines[0].startswith("designs: 1/10 (10 %)") and "ETA" in lines[0]
    assert lines[-1].startswith("designs: 10/10 (100 %)") and "ETA" not in lines[-1] and lines[-1].endswith("best 9")
    quiet = io.StringIO()
    with Ticker(5, "x", enabled=False, stream=quiet) as t:
        t.advance(5)
    assert quiet.getvalue() == ""
