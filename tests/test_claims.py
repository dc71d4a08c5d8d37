"""The claims ledger stays current: CI regenerates it and compares it with the
committed docs/validation.md (verdicts, and every printed number to one unit in its
last digit), and the comparison itself is checked to catch changes."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

import validate_claims as vc  # noqa: E402

# the claims the issue asks the ledger to cover (issue 4, "The claims ledger")
REQUIRED = (
    "EM-sy",
    "EM-sy-limits",
    "EM-3curve",
    "EM-3curve-low",
    "EM-3curve-high",
    "EM-nu1",
    "F2a-n",
    "SI-eps-form",
    "EM-eta0-form",
    "EM-eta0-3kPa",
    "EM-eta0-2kPa",
    "EM-eta0-40kPa",
    "EM-eta0-600kPa",
    "SI-plateau-30/eps",
    "SI-plateau-30eps",
    "EM-overshoot-rest",
    "EM-overshoot-post_hop",
    "EM-overshoot-trained",
    "EM-carbopol-10",
    "EM-carbopol-2.4",
    "F4c-diff-gap",
    "EM-noprecond-ratio",
)


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("ledger") / "v.md"
    rows = vc.main(out, fast=True)
    assert rows and out.exists()
    return out.read_text()


def test_committed_ledger_is_current(generated):
    committed = (ROOT / "docs" / "validation.md").read_text()
    diffs = vc.compare_ledgers(committed, generated)
    assert not diffs, (
        "docs/validation.md is stale; regenerate it with "
        "`python examples/validate_claims.py --out docs/validation.md`:\n"
        + "\n".join(diffs)
    )


def test_ledger_covers_the_issue(generated):
    table = vc.parse_table(generated)
    missing = [k for k in REQUIRED if k not in table]
    assert not missing
    assert {r["verdict"] for r in table.values()} <= set(vc.VERDICTS)
    # every row carries a computed number
    assert all(vc.numbers(r["this package"]) for r in table.values())


def test_comparison_catches_changes(generated):
    table = vc.parse_table(generated)
    key = "EM-3curve-high"
    row = table[key]
    # a changed verdict
    flipped = generated.replace(
        f"| {row['this package']} | {row['verdict']} |",
        f"| {row['this package']} | {vc.AMBIGUOUS} |",
    )
    assert any("verdict" in d for d in vc.compare_ledgers(generated, flipped))
    # a changed number (0.7290 -> 0.7300) and a tolerated rounding flip (-> 0.7291)
    assert "exact 0.7290" in row["this package"]
    moved = generated.replace("exact 0.7290", "exact 0.7300")
    assert any(key in d for d in vc.compare_ledgers(generated, moved))
    flip = generated.replace("exact 0.7290", "exact 0.7291")
    assert vc.compare_ledgers(generated, flip) == []
    # a lost row
    lost = "\n".join(
        ln for ln in generated.splitlines() if not ln.startswith(f"| {key} ")
    )
    assert any("rows differ" in d for d in vc.compare_ledgers(generated, lost))


@pytest.mark.parametrize(
    ("text", "unit"),
    [("0.054", 1e-3), ("1760", 10.0), ("2.0e-05", 1e-6), ("7", 1.0), ("0", 0.0)],
)
def test_last_digit_unit(text, unit):
    assert vc.last_digit_unit(text) == pytest.approx(unit)
