"""Documented defaults are the code's: docs are read and compared with the plugin schemas.

(The numba-dem source's bond strength defaults are being replaced by a calibration and
are not checked here.)
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from pydantic_core import PydanticUndefined

from geoslope.method.settings import ReductionConfig
from geoslope.roles.presets import DEFAULT_METHOD
from geoslope.roles.registry import get_registry
from geoslope.study.config import DEFAULT_PLUGINS

DOCS = Path(__file__).resolve().parents[2] / "docs"


def plugin(role: str, name: str):
    return get_registry().get(role, name)


def default(model, key: str):
    return model.model_fields[key].default


def table(doc: str, header: str, section: str = "") -> dict[str, str]:
    """First column (a `key`) -> second column of the markdown table under `header`, the
    first one after the heading `section` (if given)."""
    text = (DOCS / doc).read_text()
    start = text.index(header, text.index(section) if section else 0)
    rows = {}
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0].strip("`")] = cells[1]
    return rows


def literal(cell: str):
    """A documented default as a value: a number, a `word`, true/false, a `[list, of, words]`,
    or None for prose and dashes."""
    cell = cell.strip()
    if re.fullmatch(r"-?\d+(\.\d+)?(e-?\d+)?", cell):
        return float(cell)
    if m := re.fullmatch(r"`([\w-]+)`", cell):
        return m.group(1)
    if cell in ("true", "false"):
        return cell == "true"
    if m := re.fullmatch(r"`\[(.*)\]`", cell):
        return [item.strip() for item in m.group(1).split(",")]
    return None


@pytest.mark.parametrize("name, section", [("liggghts-run", "## 1. Run LIGGGHTS"),
                                           ("liggghts", "## 3. Analyse imported dumps")])
def test_liggghts_source_table_matches_the_schema(name, section):
    params = plugin("source", name).Params
    rows = table("liggghts.md", "| key | default | meaning |", section)
    assert set(rows) == set(params.model_fields), "the table lists every key, and only those"
    for key, cell in rows.items():
        value = default(params, key)
        if cell == "required":
            assert value is PydanticUndefined, key
        elif literal(cell) is None:  # prose: a default worked out at import
            assert value is None, (key, cell, value)
        elif isinstance(literal(cell), float):
            assert float(value) == literal(cell), key
        else:
            assert value == literal(cell), key


@pytest.mark.parametrize("claim, actual", [
    (r"impact factor \((\d+) in the `paper` weights",
     lambda: default(plugin("weights", "paper").Params, "impact_factor")),
    (r"\| `([\w-]+)` \(default\) \|", lambda: DEFAULT_METHOD),
    (r"\| `[\w-]+` \(default\) \| `[\w-]+` \| `([\w-]+)` \|",
     lambda: DEFAULT_PLUGINS["criterion"]),
    (r"\(`broken-fraction`: ≥ ([\d.]+) of",
     lambda: default(plugin("criterion", "broken-fraction").Params, "threshold")),
    (r"`normal_band` \(default (\d+)\)",
     lambda: default(plugin("weights", "mohr-coulomb").Params, "normal_band")),
    (r"default `residual_cohesion` (\d+)",
     lambda: default(plugin("weights", "mohr-coulomb").Params, "residual_cohesion")),
    (r"the impact factor defaults to (\d+)",
     lambda: default(plugin("weights", "mohr-coulomb").Params, "impact_factor")),
    (r"- `([\w-]+)` \(default\)", lambda: default(ReductionConfig, "mode")),
])
def test_method_defaults_match_the_code(claim, actual):
    found = re.search(claim, (DOCS / "method.md").read_text())
    assert found, f"docs/method.md no longer says {claim!r}"
    documented = found.group(1)
    value = actual()
    assert (float(documented) == float(value) if isinstance(value, float) else
            documented == value), (documented, value)


def test_search_block_defaults_match_the_settings_model():
    """The ``search:`` block of docs/method.md §3b is `SearchConfig` with its defaults."""
    import yaml

    from geoslope.study.circle_search import SearchConfig

    text = (DOCS / "method.md").read_text()
    block = re.search(r"```yaml\n(search:.*?)```", text, re.S)
    assert block, "docs/method.md lost its search: block"
    documented = yaml.safe_load(block.group(1))["search"]
    assert documented == SearchConfig().model_dump()


def test_softening_table_defaults_match_the_schemas():
    rows = table("softening.md", "| plugin | parameters | law | ratio(D) |")
    checked = 0
    for name, cell in rows.items():
        params = plugin("softening", name).Params
        documented = dict(re.findall(r"`(\w+)`[^;]*?default ([\d.]+)", cell))
        assert set(documented) == set(params.model_fields), (name, cell)
        for key, value in documented.items():
            assert default(params, key) == float(value), (name, key)
            checked += 1
    assert checked == 3


def test_readme_limits_are_the_defaults():
    from geoslope.study.config import LimitsConfig

    text = (DOCS.parent / "README.md").read_text()
    found = re.search(r"`limits: \{surfaces: (\d+), particles: (\d+)\}` by default", text)
    assert found, "README no longer states the default limits"
    assert (int(found.group(1)), int(found.group(2))) == (
        default(LimitsConfig, "surfaces"), default(LimitsConfig, "particles"))
