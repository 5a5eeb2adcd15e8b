"""One status enum (the codes results files store) and one FS label."""

from __future__ import annotations

import json

import pytest

from geoslope.model.status import STATUS_LABELS, Status, fs_label, fs_status
from geoslope.study.config import StudyError, parse_study

from ..small_study import small_study


def test_status_codes_are_the_stored_ones():
    assert STATUS_LABELS == {0: "slid", 1: "> F_max", 2: "invalid",
                             3: "slid at F_0 (FS <= F_0)"}
    assert json.loads(json.dumps(STATUS_LABELS)) == {str(k): v for k, v in STATUS_LABELS.items()}


@pytest.mark.parametrize(("status", "label", "standing"), [
    (Status.SLID, "1.453", "slid"), (Status.SLID_AT_START, "<= 0.5", "<= 0.5"),
    (Status.NOT_SLID, "> 5.0", "> 5.0"), (None, "> 5.0", "> 5.0"),
    (Status.INVALID, "invalid", "invalid")])
def test_one_fs_label(status, label, standing):
    assert fs_label(1.45321, status, 0.5, 5.0) == label
    assert fs_status(status, 0.5, 5.0) == standing


def test_the_overlay_must_be_a_reference_of_the_study():
    text = small_study("references: [{plugin: bishop}]\noutputs: {overlay: janbu}\n")
    with pytest.raises(StudyError, match=r"outputs.overlay: 'janbu' is not a reference of the "
                       r"study; references: bishop"):
        parse_study(text)
    assert parse_study(text.replace("janbu", "bishop")).config.outputs.overlay == "bishop"
