"""Fuzz test of the deck reader: broken decks give a Deck or a one-line InputError, never
any other exception."""
from __future__ import annotations

import logging
import random
import re

import pytest
from conftest import SPHYSICS_DECKS

from pysph_driver.deck import Deck, looks_like_deck, read_deck, read_deck_text
from pysph_driver.errors import InputError

LEGACY = SPHYSICS_DECKS
CASES = ["Case1", "Case2", "Case3", "Case4", "Case7"]
SEED = 20240611
N_PER_CASE = 260          # 5 x 260 = 1300 text mutants, plus the files below

GARBAGE = ["", " ", "abc", "2.5", "-1", "-0.0", "0", "1", "2", "3", "5", "1e999", "nan",
           "inf", "Infinity", "1.d-3", "1,,2", ",", "/", "'", "'unterminated", "1=yes",
           "9" * 5000, "0x10", "1_000", "\x00", "\u00e9\u00e8", "1e-400", "+", ".", "e5",
           "0,0,0", "1 1 1 1 1", "\t", "\x0c", "FocusWavePaddle.dat", "-1e308,-1e308",
           "4.0,4.0", "0.03,1.", "100000000000000000000000"]


def _source_lines(case: str) -> tuple[list[str], str]:
    raw = (LEGACY / case / f"{case}.txt").read_bytes().decode()
    eol = "\r\n" if "\r\n" in raw else "\n"
    return raw.split(eol), eol


def _garbage(rng: random.Random) -> str:
    if rng.random() < 0.2:
        return "".join(chr(rng.randrange(0, 0x250)) for _ in range(rng.randrange(1, 12)))
    return rng.choice(GARBAGE)


def mutate(lines: list[str], rng: random.Random) -> tuple[str, list[str]]:
    """One random mutation of a deck's lines: (kind, new lines)."""
    lines = list(lines)
    n = len(lines)
    kind = rng.choice(["delete", "delete_many", "swap", "duplicate", "garbage_value",
                       "garbage_line", "truncate_lines", "truncate_chars", "insert_junk",
                       "blank_lines", "combo"])
    if kind == "delete":
        del lines[rng.randrange(n)]
    elif kind == "delete_many":
        for _ in range(rng.randrange(2, 6)):
            if lines:
                del lines[rng.randrange(len(lines))]
    elif kind == "swap":
        i = rng.randrange(n - 1)
        lines[i], lines[i + 1] = lines[i + 1], lines[i]
    elif kind == "duplicate":
        i = rng.randrange(n)
        lines.insert(i, lines[i])
    elif kind == "garbage_value":
        # replace the value part (before the first blank) of a line
        i = rng.randrange(n)
        parts = re.split(r"([ \t]+)", lines[i], maxsplit=1)
        parts[0] = _garbage(rng)
        lines[i] = "".join(parts)
    elif kind == "garbage_line":
        lines[rng.randrange(n)] = _garbage(rng)
    elif kind == "truncate_lines":
        lines = lines[:rng.randrange(n)]
    elif kind == "truncate_chars":
        text = "\n".join(lines)
        return kind, text[:rng.randrange(len(text))].split("\n")
    elif kind == "insert_junk":
        lines.insert(rng.randrange(n + 1), _garbage(rng) + "  junk comment")
    elif kind == "blank_lines":
        for _ in range(rng.randrange(1, 5)):
            lines.insert(rng.randrange(len(lines) + 1), rng.choice(["", " ", "\t", " \t "]))
    else:
        for _ in range(rng.randrange(2, 4)):
            kind2, lines = mutate(lines, rng)
            if not lines:
                break
    return kind, lines


def check_outcome(run, name: str, n_lines: int) -> str:
    """Run ``run()``; it must return a Deck or raise a proper one-line InputError."""
    try:
        deck = run()
    except InputError as err:
        msg = str(err)
        assert "\n" not in msg and "\r" not in msg, msg
        assert name in msg, msg
        assert re.search(r"\bline \d+\b", msg) or "empty" in msg, msg
        if err.line is not None:
            assert 1 <= err.line <= max(n_lines, 1), (err.line, n_lines, msg)
            assert f"line {err.line}" in msg
        return "error"
    assert isinstance(deck, Deck)
    assert all(1 <= ln <= n_lines for ln in deck.lines.values())
    assert all(1 <= ln <= n_lines for ln in deck.domain.lines.values())
    deck.unsupported()                       # must not fail on any parsed deck
    _ = (deck.h, deck.c0, deck.tait_b, deck.domain)
    return "parsed"


@pytest.fixture(autouse=True)
def _quiet_warnings(caplog):
    caplog.set_level(logging.ERROR, logger="pysph_driver.deck")


@pytest.mark.parametrize("case", CASES)
def test_mutated_decks(case):
    rng = random.Random(f"{SEED}-{case}")
    lines, eol = _source_lines(case)
    outcomes = {"error": 0, "parsed": 0}
    for k in range(N_PER_CASE):
        _, new = mutate(lines, rng)
        text = rng.choice([eol, "\n", "\r\n"]).join(new)
        name = f"{case}_mutant{k}.txt"
        n_lines = text.count("\n") + 1 if "\n" in text else text.count("\r") + 1
        outcomes[check_outcome(lambda: read_deck_text(text, name), name, n_lines)] += 1  # noqa: B023 - called at once
        looks_like_deck(text)                # must not raise either
    # the mutations are mostly fatal, but not all (e.g. a deleted trailing blank line)
    assert outcomes["error"] > N_PER_CASE // 2
    assert outcomes["parsed"] > 0


def test_files_random_bytes_truncated_and_empty(tmp_path):
    rng = random.Random(SEED)
    originals = [(LEGACY / c / f"{c}.txt").read_bytes() for c in CASES]
    count = 0
    for k in range(120):
        choice = k % 4
        if choice == 0:
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 400)))
        elif choice == 1:
            src = rng.choice(originals)
            data = src[:rng.randrange(len(src))]
        elif choice == 2:
            src = bytearray(rng.choice(originals))
            for _ in range(rng.randrange(1, 10)):
                src[rng.randrange(len(src))] = rng.randrange(256)
            data = bytes(src)
        else:
            data = rng.choice([b"", b"\n", b"\r\n\r\n", b" \t ", b"\xef\xbb\xbf",
                               b"\xff\xfe0\x00\n\x005\x00"])
        p = tmp_path / f"deck_{k}.txt"
        p.write_bytes(data)
        n_lines = max(data.count(b"\n"), data.count(b"\r")) + 1
        check_outcome(lambda: read_deck(p), p.name, n_lines)  # noqa: B023 - called at once
        count += 1
    assert count == 120


def test_empty_and_blank_files_say_empty(tmp_path):
    for k, data in enumerate([b"", b"\n\n", b"\r\n \t\r\n"]):
        p = tmp_path / f"blank{k}.txt"
        p.write_bytes(data)
        with pytest.raises(InputError) as info:
            read_deck(p)
        assert str(info.value) == f"{p}: file is empty (no SPHysics deck answers)"


@pytest.mark.parametrize("case", CASES)
def test_every_truncation_point(case):
    """Cutting a deck after any line either parses (only after the Riemann answers) or
    names the last line and says the file is truncated."""
    lines, eol = _source_lines(case)
    full = read_deck_text(eol.join(lines), "full.txt")
    last_needed = full.lines.get("tvd", full.lines["riemann"])
    for cut in range(1, len(lines)):
        text = eol.join(lines[:cut])
        try:
            deck = read_deck_text(text, f"{case}.txt")
        except InputError as err:
            assert cut < last_needed, (cut, str(err))
            assert "truncated" in str(err) and f"{case}.txt, line " in str(err)
            assert err.line == max(i + 1 for i in range(cut) if lines[i].strip())
        else:
            assert cut >= last_needed
            assert deck.tmax == full.tmax
