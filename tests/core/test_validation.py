"""Broken studies fail before any work, naming the key path or line."""

from __future__ import annotations

import pytest

from geoslope.study.config import StudyError, parse_study

from .conftest import run_cli

BROKEN = {
    "unknown key": ("surfaces: {plugin: toy-circle, radius: 6.4, colour: red}\n",
                    "surfaces.colour", "unknown key"),
    "wrong type": ("seed: 1\nscene:\n  height: tall\nsurfaces: {plugin: toy-circle}\n",
                   "scene.height", "line 3"),
    "unknown plugin": ("surfaces: {plugin: spiral}\n", "surfaces.plugin", "toy-circle"),
    "negative radius": ("surfaces:\n  plugin: toy-circle\n  radius: -2\n",
                        "surfaces.radius", "greater than 0"),
    "yaml syntax": ("surfaces: {plugin: toy-circle\nseed: 1\n", "line", "YAML syntax error"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_validate_rejects(case, third_party, tmp_path):
    text, where, what = BROKEN[case]
    study = tmp_path / "broken.yaml"
    # an output folder that must not appear: validation never starts work
    study.write_text(text + "outputs: {dir: never}\n" if case != "yaml syntax" else text)
    for command in ("validate", "run"):
        out = run_cli([command, str(study)], site=third_party)
        assert out.returncode == 2, (command, out.stdout, out.stderr)
        assert where in out.stderr and what in out.stderr, out.stderr
        assert not (tmp_path / "never").exists()


def test_all_errors_reported_together():
    with pytest.raises(StudyError) as info:
        parse_study("seed: -1\nscene: {angle: 120}\nreduction: {start: 2, stop: 1}\n")
    paths = " ".join(w for w, _ in info.value.errors)
    assert "seed" in paths and "scene.angle" in paths and "reduction" in paths


def test_overrides_apply_and_are_validated():
    with pytest.raises(StudyError) as info:
        parse_study("seed: 1\n", overrides=["scene.height=-3"])
    assert "scene.height" in str(info.value)
    with pytest.raises(StudyError):
        parse_study("seed: 1\n", overrides=["nonsense"])
