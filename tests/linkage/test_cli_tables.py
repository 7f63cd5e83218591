"""linkage.cli_tables: cells say what a value is (indeterminate, not a number), wide tables keep
their lead columns, units come from the deck, and a sweep that stopped shows only the positions
it reached, with its status."""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from linkage.analysis.deck_runner import run_deck
from linkage.cli_tables import INDETERMINATE, MAX_COLUMNS, deck_run_tables, fmt_number, joint_header, table
from linkage.io import DeckWarning, parse_deck

FOURBAR = (Path(__file__).resolve().parents[2] / "examples" / "decks" / "fourbar.imp").read_text()


def _deck(text: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeckWarning)
        return parse_deck(text, **kw)


def test_cells_mark_indeterminate_and_non_finite_values_and_clean_round_off():
    assert fmt_number(None).strip() == INDETERMINATE
    assert fmt_number(math.nan).strip() == fmt_number(math.inf).strip() == "n/a"
    assert fmt_number(3e-13).strip() == "0"
    assert float(fmt_number(1.23456789).strip()) == 1.23457


def test_a_wide_table_continues_below_with_its_lead_columns():
    n = MAX_COLUMNS + 3
    headers = ["step"] + [f"c{k}" for k in range(n)]
    rows = [[k + 1] + [float(k * 100 + j) for j in range(n)] for k in range(2)]
    lines = table("T", headers, rows)
    header_lines = [ln for ln in lines if "c0" in ln or "c7" in ln]
    assert len(header_lines) == 2 and all(ln.split()[0] == "step" for ln in header_lines)
    assert header_lines[0].split()[1:] == [f"c{k}" for k in range(MAX_COLUMNS)]
    assert header_lines[1].split()[1:] == [f"c{k}" for k in range(MAX_COLUMNS, n)]


def test_headers_carry_the_units_the_deck_is_read_in():
    deck = _deck(FOURBAR, length_unit_m=0.0254, force_unit_N=4.44822)
    assert joint_header(deck, "JA") == ["JA [deg]"]
    assert joint_header(deck, "JD", rate=1) == ["JD [rad/s]"]
    assert joint_header(deck, "JD", rate=2) == ["JD [rad/s^2]"]


def test_a_stopped_sweep_prints_only_the_positions_it_reached_and_its_status():
    """The example four-bar with the rocker pivot moved from x = 5 to 7 is not a Grashof crank:
    the crank cannot turn the whole way and the sweep stops at the end of the assembly range."""
    moved = (FOURBAR.replace("9,6,0 / 5,0,0", "9,6,0 / 7,0,0")
             .replace("DATA/LINK(RCKR,JD) = 5,0,0 / 5,0,1", "DATA/LINK(RCKR,JD) = 7,0,0 / 7,0,1")
             .replace("DATA/LINK(FRAM,JD) = 5,0,0 / 5,0,1 / 6,0,0", "DATA/LINK(FRAM,JD) = 7,0,0 / 7,0,1 / 8,0,0"))
    deck = _deck(moved)
    run = run_deck(deck)
    assert run.status.value == "stopped"
    reached = len(run.input_values)
    assert 1 < reached < 25
    text = deck_run_tables(run, deck)
    assert text.rstrip().endswith("status: stopped") and "stopped at" in text
    block = text.split("JOINT POSITIONS")[1].split("\n\n")[0].splitlines()[2:]
    assert len(block) == reached
    # input values are kept in deck units (degrees for a revolute)
    np.testing.assert_allclose([float(r.split()[1]) for r in block], run.input_values, rtol=1e-5)
    assert "n/a" not in block and all(INDETERMINATE not in r for r in block)
