"""`gearbox compare`'s verdict sees the quantity: B − 1 (not B), every force row (RMS, min, max, peak),
and its own word for a transient that did not settle."""
import pytest

from mbs.analyses.compare import TOLERANCE, verdict
from mbs.post.metrics import LSC_FLOOR, lsc_rel_diff


def _block(rms=(1000.0, 1000.0), y_min=(-2000.0, -2000.0), B=(1.0030, 1.0030)):
    def pair(a, b, rel):
        return {"transient": a, "exact": b, "rel_diff": rel}
    return {"bearings": {"input": {"rms_resultant_N": pair(*rms, (rms[0] - rms[1]) / rms[1]),
                                   "Y_min_N": pair(*y_min, (y_min[0] - y_min[1]) / abs(y_min[1]))}},
            "lsc": {"differential": {"B": pair(*B, lsc_rel_diff(*B))}}}


def test_lsc_is_compared_as_b_minus_one_with_a_floor():
    assert lsc_rel_diff(1.0031, 1.0030) == pytest.approx(0.0001 / 0.003)       # 3.3 % of the signal
    assert abs((1.0031 - 1.0030) / 1.0030) < 1e-4                                # what a tolerance on B saw
    assert lsc_rel_diff(1.0 + 2e-6, 1.0 + 1e-6) == pytest.approx(1e-6 / LSC_FLOOR)   # perfect sharing: the floor


def test_a_shift_of_b_minus_one_is_a_difference_the_old_rule_called_agreement():
    v = verdict(_block(B=(1.0031, 1.0030)), "exact", settling={"settled": True})
    assert v["verdict"] == "differ" and "LSC differential B" in v["at"]
    assert verdict(_block(B=(1.00301, 1.0030)), "exact", settling={"settled": True})["verdict"] == "agree"


def test_every_force_row_counts_not_only_the_rms():
    v = verdict(_block(y_min=(-2030.0, -2000.0)), "exact", settling={"settled": True})   # RMS equal, min 1.5 % off
    assert v["verdict"] == "differ" and v["at"] == "input Y_min_N"
    assert v["max_abs_rel_diff"] == pytest.approx(0.015) and 0.015 > TOLERANCE


def test_an_unsettled_transient_gets_its_own_word_and_the_remedy():
    v = verdict(_block(), "exact", settling={"settled": False, "last_chunk_rel_change": 3e-3})
    assert v["verdict"] == "not settled" and not v["agree"]
    assert "3.0e-03" in v["text"] and "--initial exact" in v["text"] and "--settle" in v["text"]
    agreeing = verdict(_block(), "exact", settling={"settled": True})
    assert agreeing["verdict"] == "agree" and agreeing["agree"]
