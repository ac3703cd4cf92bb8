"""Tests of the SPHysics 2-D deck reader (pysph_driver.deck) on the five real decks."""
from __future__ import annotations

import dataclasses
import logging
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import SPHYSICS_CASE1, SPHYSICS_DECKS

from pysph_driver.deck import Beach, Box, Deck, looks_like_deck, read_deck, read_deck_text, read_motion_file
from pysph_driver.errors import InputError

LEGACY = SPHYSICS_DECKS
REFERENCE = SPHYSICS_CASE1
CASES = ["Case1", "Case2", "Case3", "Case4", "Case7"]


def deck_path(case: str) -> Path:
    return LEGACY / case / f"{case}.txt"


def deck_text(case: str) -> str:
    return deck_path(case).read_bytes().decode()


def lines_of(case: str) -> list[str]:
    return deck_text(case).replace("\r\n", "\n").split("\n")


def replace_line(case: str, number: int, new: str) -> str:
    """Deck text with 1-based line ``number`` replaced by ``new`` (may hold several lines)."""
    lines = lines_of(case)
    lines[number - 1] = new
    return "\n".join(lines)


def parse(text: str, name: str = "Case.txt", **kw) -> Deck:
    return read_deck_text(text, name, **kw)


def error_of(text: str, name: str = "Case.txt") -> InputError:
    with pytest.raises(InputError) as info:
        parse(text, name)
    return info.value


def without_lines(obj):
    """A dataclass tree as plain data, without the line-number maps (and the source)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: without_lines(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if f.name not in ("lines", "source", "path", "trailing_lines")}
    if isinstance(obj, (list, tuple)):
        return [without_lines(v) for v in obj]
    if isinstance(obj, dict):
        return {k: without_lines(v) for k, v in obj.items()}
    return obj


# ----------------------------------------------------------------------------- real decks

@pytest.mark.parametrize("case", CASES)
def test_real_decks_parse(case):
    deck = read_deck(deck_path(case))
    assert deck.source == str(deck_path(case))
    assert deck.path == deck_path(case)
    assert deck.start_option == 0
    assert deck.compiler == 3
    assert deck.trailing_lines == []
    assert isinstance(deck.domain, Box if case in ("Case1", "Case2") else Beach)
    assert looks_like_deck(deck_text(case))


def test_case1_values_and_lines():
    d = read_deck(deck_path("Case1"))
    assert (d.kernel, d.time_stepping, d.verlet_every) == (5, 1, None)
    assert (d.density_filter, d.filter_every, d.kernel_correction) == (2, 30, 0)
    assert (d.viscosity_kind, d.viscosity_value, d.vorticity) == (1, 0.3, 0)
    assert (d.eos, d.h_swl, d.coefficient, d.temperature) == (1, 2.0, 10.0, None)
    assert (d.boundary, d.dbc_every, d.wall_viscosity) == (2, 15, None)
    assert (d.geometry, d.lattice) == (1, 2)
    box = d.box
    assert d.beach is None and box is not None
    assert (box.lx, box.lz, box.dx, box.dz) == (4.0, 4.0, 0.03, 0.03)
    assert box.floor_angle_deg == 0.0 and box.periodic == (0, 0, 0)
    assert box.walls == box.obstacles == box.wavemakers == box.gates == []
    assert box.floating_bodies == []
    assert (box.initial_condition, box.correct_pressure) == (2, 0)
    assert [tuple(r) for r in box.fill_regions] == [(0.03, 1.0, 0.03, 2.0)]
    assert (d.tmax, d.out_interval, d.out_start) == (3.0, 0.02, 0.0)
    assert d.detail == (0.0005, 1.0, -1.0)
    assert (d.dt0, d.variable_dt, d.cfl, d.h_coef) == (0.0001, 1, 0.2, 0.92)
    assert (d.riemann, d.tvd, d.beta_lim) == (0, None, None)
    assert (d.compiler, d.precision) == (3, 1)
    assert d.unsupported() == []
    # line numbers (1-based) of the values
    assert d.lines["dbc_every"] == 14
    assert d.lines["lattice"] == 16
    assert box.lines["dx"] == 18 and box.lines["periodic"] == 20
    assert box.fill_regions[0].lines == {"x": 28, "z": 29}
    assert d.lines["tmax"] == d.lines["out_interval"] == 31
    assert d.lines["h_coef"] == 36 and d.lines["precision"] == 39


def test_case1_agrees_with_sphysics_indat():
    """The generator's own INDAT for Case1 holds what it read (and derived) from the deck."""
    indat = (REFERENCE / "INDAT").read_text().split()
    v = [float(x) for x in indat]
    d = read_deck(deck_path("Case1"))
    box = d.box
    assert [int(x) for x in v[0:10]] == [d.kernel, d.time_stepping, d.density_filter,
                                         d.viscosity_kind, d.boundary, *box.periodic,
                                         d.lattice, d.eos]
    assert v[10] == d.h_swl
    assert d.tait_b == pytest.approx(v[11], rel=1e-6)
    assert v[13] == d.coefficient
    assert v[16] == pytest.approx(d.viscosity_value, rel=1e-6)
    assert (v[18], v[20]) == (box.lx, box.lz)
    assert (v[21], v[23]) == pytest.approx((box.dx, box.dz), rel=1e-6)
    assert d.h == pytest.approx(v[24], rel=1e-6)
    assert int(v[28]) == d.variable_dt
    assert v[29] == pytest.approx(d.dt0, rel=1e-6)
    assert (v[30], v[31], v[32]) == pytest.approx((d.tmax, d.out_interval, d.out_start),
                                                   rel=1e-6)
    assert (v[33], v[34], v[35]) == pytest.approx(d.detail, rel=1e-6)
    assert int(v[36]) == d.start_option
    assert v[37] == pytest.approx(d.cfl, rel=1e-6)
    assert [int(x) for x in v[39:42]] == [d.kernel_correction, d.riemann, 0]
    assert int(v[43]) == d.vorticity
    assert [int(x) for x in v[44:47]] == [0, d.filter_every, d.dbc_every]


def test_case2_gate_and_two_fill_regions():
    d = read_deck(deck_path("Case2"))
    assert (d.kernel, d.density_filter, d.filter_every, d.dbc_every) == (3, 0, None, 1)
    assert (d.h_swl, d.coefficient, d.viscosity_value) == (0.15, 13.0, 0.08)
    box = d.box
    assert (box.lx, box.lz, box.dx) == (2.0, 0.16, 0.005)
    [gate] = box.gates
    assert gate.x == 0.388
    assert gate.z_range == (0.0, 0.16)
    assert gate.velocity == (0.0, 1.5)
    assert gate.start_time == 0.0
    assert gate.lines == {"x": 24, "z_range": 25, "velocity": 26, "start_time": 27}
    assert [tuple(r) for r in box.fill_regions] == [(0.005, 0.376, 0.005, 0.15),
                                                    (0.40, 1.995, 0.005, 0.018)]
    assert box.fill_regions[1].lines == {"x": 35, "z": 36}
    assert (d.tmax, d.out_interval) == (1.2, 0.01)
    assert d.trailing_lines == []  # the two trailing blank lines are fine


def test_case3_beach_with_flap_paddle():
    d = read_deck(deck_path("Case3"))
    assert (d.time_stepping, d.density_filter, d.filter_every) == (3, 1, 30)
    assert (d.viscosity_kind, d.viscosity_value) == (3, 1.0e-6)
    assert (d.boundary, d.wall_viscosity, d.dbc_every) == (1, 1.0e-5, None)
    assert (d.geometry, d.lattice, d.precision) == (2, 1, 2)
    b = d.beach
    assert d.box is None
    assert (b.lx, b.lz, b.dx, b.dz) == (3.75, 0.3, 0.01, 0.01)
    assert (b.flat_length, b.slope_deg) == (1.0, 4.2364)
    assert b.wavemaker_no_left_wall == 1 and b.obstacles == []
    [wm] = b.wavemakers
    assert (wm.paddle_type, wm.x_centre, wm.paddle_swl, wm.flap_length) == (2, 0.13, 0.15,
                                                                            0.1344)
    assert wm.motion_file is None
    assert (wm.z_range, wm.start_time) == ((0.0, 0.3), 0.0)
    [f] = wm.frequencies
    assert tuple(f) == (0.2422, 1.4, 0.0, 0.0)
    assert f.value_is_stroke and f.stroke == 0.2422 and f.amplitude == pytest.approx(0.1211)
    assert wm.lines["paddle_type"] == 24 and f.lines["value"] == 31
    assert b.gates == [] and b.sliding_wedge is None and b.floating_bodies == []
    assert tuple(b.water_flat) == (0.0, 1.0, 0.025, 0.18)
    assert tuple(b.water_inclined) == (1.01, 3.75, 0.025, 0.18)
    assert b.solitary_wave is None
    assert (d.tmax, d.out_interval, d.dt0) == (5.0, 0.05, 0.000045)
    # the line numbers let later stages point at the deck
    err = InputError("paddle type 2 (piston-flap) is not supported", source="Case3.txt",
                     line=wm.lines["paddle_type"])
    assert str(err) == "Case3.txt, line 24: paddle type 2 (piston-flap) is not supported"


def test_case4_sliding_wedge_recorded_and_unsupported():
    d = read_deck(deck_path("Case4"))
    b = d.beach
    assert (b.lx, b.lz, b.flat_length, b.slope_deg) == (9.5, 4.0, 2.25, 26.565051)
    assert b.wavemaker_no_left_wall == 0 and b.wavemakers == []
    w = b.sliding_wedge
    assert w is not None
    assert (w.top_above_swl, w.specific_weight) == (0.3, 2.14)
    assert (w.length, w.height, w.width) == (0.91, 0.455, 0.61)
    assert w.discretisation == (0.04, 0.04)   # asked because the boundary is repulsive
    assert w.lines == {"top_above_swl": 26, "specific_weight": 27, "size": 28,
                       "discretisation": 29}
    assert tuple(b.water_flat) == (0.05, 2.20, 0.05, 3.5)
    assert tuple(b.water_inclined) == (2.25, 9.5, 0.05, 3.5)
    assert (d.tmax, d.out_interval, d.cfl) == (3.0, 0.015, 0.1)
    assert d.detail == (0.0, 1.0, -1.0)
    assert d.unsupported() == [(25, "sliding (Raichlen) wedge")]


def test_case7_trapezoid_prescribed_paddle_riemann():
    d = read_deck(deck_path("Case7"))
    assert (d.viscosity_kind, d.viscosity_value, d.coefficient, d.h_swl) == (2, 1e-6, 30.0,
                                                                            0.5)
    b = d.beach
    assert (b.lx, b.lz, b.dx, b.flat_length, b.slope_deg) == (13.0, 0.8, 0.02, 1.48, 2.8624)
    [obs] = b.obstacles
    assert obs.shape == 2 and obs.kind is None
    assert obs.corners == [(9.605, 0.40625), (10.065, 0.6085), (10.28, 0.6085),
                           (10.62, 0.457)]
    assert (obs.lines["corner1"], obs.lines["corner4"]) == (24, 27)
    [wm] = b.wavemakers
    assert wm.paddle_type == 3 and wm.x_centre == 0.0
    assert wm.motion_file_raw == "FocusWavePaddle.dat"
    assert wm.motion_file == LEGACY / "Case7" / "FocusWavePaddle.dat"
    assert wm.motion_file.is_file()
    assert (wm.paddle_swl, wm.flap_length, wm.z_range) == (0.5, None, (0.0, 0.7))
    assert [tuple(f) for f in wm.frequencies] == [(0.0, 0.0, 0.0, 0.0)]
    assert wm.lines["motion_file"] == 31
    assert (d.riemann, d.tvd, d.beta_lim) == (1, 1, 1.3)
    assert d.lines["tvd"] == 58
    [(line, text)] = d.unsupported()
    assert line == 57 and "Riemann solver 1" in text and "TVD 1" in text and "1.3" in text
    assert (d.tmax, d.out_interval, d.cfl, d.dt0) == (12.0, 0.04, 0.4, 0.00005)


# ----------------------------------------------------------------------------- formatting

@pytest.mark.parametrize("case", CASES)
def test_crlf_lf_and_cr_give_identical_decks(case):
    crlf = deck_text(case)
    assert "\r\n" in crlf
    lf = crlf.replace("\r\n", "\n")
    cr = lf.replace("\n", "\r")
    base = parse(crlf, "x.txt")
    assert parse(lf, "x.txt") == base
    assert parse(cr, "x.txt") == base


def _reseparate(text: str, sep: str) -> str:
    """Rewrite the separators between the leading values of each line with ``sep``."""
    out = []
    for line in text.split("\n"):
        m = re.match(r"^([-+.\deE]+(?:\s*,\s*[-+.\deE]+)*)(.*)$", line)
        if m:
            values = re.split(r"\s*,\s*", m.group(1))
            line = sep.join(values) + m.group(2)
        out.append(line)
    return "\n".join(out)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("sep", [" ", "\t", ",", ", ", " , ", "   "])
def test_comma_and_space_separators(case, sep):
    lf = deck_text(case).replace("\r\n", "\n")
    assert parse(_reseparate(lf, sep), "x.txt") == parse(lf, "x.txt")


def test_blank_lines_are_skipped_but_line_numbers_follow_the_file():
    lf = deck_text("Case3").replace("\r\n", "\n")
    spaced = lf.replace("\n", "\n\n \t\n")
    a, b = parse(lf), parse(spaced)
    assert without_lines(a) == without_lines(b)
    assert b.beach.wavemakers[0].lines["paddle_type"] == 3 * 24 - 2


def test_fortran_numbers_and_integral_reals(caplog):
    text = deck_text("Case1")
    text = text.replace("0.3   \t\t\tViscosity", "3.d-1  Viscosity")
    text = text.replace("0.0001,1     \t\tInput dt", "1.0E-4,1  Input dt")
    text = text.replace("0.92     \t\th=", ".92D0 h=")
    text = text.replace("15                      ndt_DBC", "15.  ndt_DBC")
    with caplog.at_level(logging.WARNING, logger="pysph_driver.deck"):
        d = parse(text)
    assert d.viscosity_value == pytest.approx(0.3)
    assert d.dt0 == pytest.approx(1e-4) and d.h_coef == pytest.approx(0.92)
    assert d.dbc_every == 15
    assert any("15." in r.getMessage() for r in caplog.records)


def test_tabs_only_and_no_comment_deck():
    values = [ln.split()[0] if ln.strip() else "" for ln in lines_of("Case2")]
    assert parse("\t\n".join(values)) == parse(deck_text("Case2"))


# ----------------------------------------------------------------------------- detection

def test_looks_like_deck():
    for case in CASES:
        assert looks_like_deck(deck_text(case))
        assert looks_like_deck(deck_text(case).replace("\r\n", "\n"))
        assert looks_like_deck("\n\n" + deck_text(case))
    toml = [
        '[case]\nname = "dam break"\n[geometry]\nlx = 4.0\n',
        'title = "flume"\n\n[domain]\nlength = 10\n',
        '# a TOML case\n0\n1\n1\n',
        '1 = "a"\n2 = "b"\n3 = "c"\n',
        '0 =1\n5\n1\n',
        'kernel = 5\nstart = 0\n',
        '0.5\n5\n1\n',
        '[[gates]]\nx = 0.3\n',
        '',
        '0\n',
    ]
    for text in toml:
        assert not looks_like_deck(text), text
    assert looks_like_deck("0.  start\n5, kernel\n1\n")
    assert not looks_like_deck("4 start\n5 kernel\n1 stepping\n")   # start option 4
    assert not looks_like_deck("0 start\n4 kernel\n1 stepping\n")   # kernel 4


# ----------------------------------------------------------------------------- errors

def test_truncated_deck_names_last_line_and_question():
    lines = lines_of("Case1")
    err = error_of("\n".join(lines[:30]), "Case1.txt")
    assert err.line == 30 and err.source == "Case1.txt"
    assert str(err).startswith("Case1.txt, line 30: ")
    assert "tmax" in str(err) and "truncated" in str(err)
    err = error_of("\n".join(lines[:10]) + "\n\n\n", "Case1.txt")
    assert err.line == 10 and "h_SWL" in str(err)


def test_missing_compiler_and_precision_are_accepted():
    lines = lines_of("Case1")
    d = parse("\n".join(lines[:37]))
    assert (d.compiler, d.precision, d.riemann) == (None, None, 0)
    d = parse("\n".join(lines[:38]))
    assert (d.compiler, d.precision) == (3, None)
    assert parse("\n".join(lines[:37])).tmax == 3.0


def test_extra_lines_after_the_end_are_a_warning(caplog):
    text = deck_text("Case1") + "\r\n7  what is this\r\n\r\n8\r\n"
    with caplog.at_level(logging.WARNING, logger="pysph_driver.deck"):
        d = parse(text, "Case1.txt")
    assert d.trailing_lines == [41, 43]  # line 40 is the blank after the precision
    assert any("line 41" in r.getMessage() for r in caplog.records)


def test_empty_file(tmp_path):
    for content in (b"", b"\r\n \n\t\n"):
        p = tmp_path / "Empty.txt"
        p.write_bytes(content)
        with pytest.raises(InputError) as info:
            read_deck(p)
        assert "empty" in str(info.value) and "Empty.txt" in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError) as info:
        read_deck(tmp_path / "Nope.txt")
    assert "Nope.txt" in str(info.value)


@pytest.mark.parametrize("line,new,words", [
    (2, "4      Kernel", ["line 2", "kernel must be one of", "5 (Wendland", "found 4"]),
    (1, "7 start", ["line 1", "start option must be", "found 7"]),
    (2, "2.5    Kernel", ["line 2", "expected an integer", "'2.5'"]),
    (2, "five   Kernel", ["line 2", "kernel", "expected 1 integer", "'five'"]),
    (17, "4.0  \t\tBox dimension LX,LZ?", ["line 17", "expected 2 numbers", "found 1",
                                          "'Box'"]),
    (17, "4.0,,4.0", ["line 17", "empty"]),
    (18, "-0.03,0.03  spacing", ["line 18", "dx must be > 0"]),
    (18, "0.03,nan", ["line 18", "expected 2 numbers"]),
    (18, "0.03,1e999", ["line 18", "expected 2 numbers"]),
    (20, "0,2,0   periodic", ["line 20", "periodic flags must be 0 or 1"]),
    (21, "2    Add wall", ["line 21", "'add wall inside the box' flag must be one of 0 (no), 1 (yes); found 2"]),
    (15, "3   Geometry", ["line 15", "geometry 3", "not supported"]),
    (15, "4   Geometry", ["line 15", "geometry of the zone must be", "found 4"]),
    (16, "3   lattice", ["line 16", "lattice must be one of 1 (SC), 2 (BCC); found 3"]),
    (28, "0.03,4.5  Cube", ["line 28", "outside the domain 0..4"]),
    (28, "1.0,0.03  Cube", ["line 28", "minimum 1 must be < maximum 0.03"]),
    (31, "-3.0,0.02  tmax", ["line 31", "tmax must be > 0"]),
    (31, "3.0  tmax and out", ["line 31", "expected 2 numbers"]),
    (34, "0.0001,2  dt", ["line 34", "variable-dt flag"]),
    (35, "1.5  CFL", ["line 35", "CFL number must be in (0, 1]"]),
    (36, "0  h coef", ["line 36", "h coefficient must be > 0"]),
    (37, "2  Riemann", ["line 37", "artificial viscosity", "line 7"]),
    (37, "3  Riemann", ["line 37", "Riemann solver must be", "found 3"]),
    (38, "9  compiler", ["line 38", "compiler choice must be", "found 9"]),
    (39, "3  precision", ["line 39", "precision"]),
    (10, "4  EoS", ["line 10", "equation of state must be", "found 4"]),
    (11, "0  h_SWL", ["line 11", "h_SWL must be > 0"]),
    (3, "2  Verlet", ["line 5", "density filter must be", "found 30"]),  # line 4 read as N
    (3, "2  Verlet\n0  every", ["line 4", "Verlet correction interval must be >= 1"]),
])
def test_bad_values_name_line_and_option(line, new, words):
    err = error_of(replace_line("Case1", line, new), "Case1.txt")
    msg = str(err)
    assert "\n" not in msg and msg.startswith("Case1.txt, line ")
    for w in words:
        assert w in msg, (w, msg)


def test_verlet_with_dbc_correction_is_refused():
    # Verlet (time stepping 2) asks "Verlet every N"; DBC correction every 15 then fails
    text = replace_line("Case1", 3, "2  Verlet\n40  ndt_VerletPerform")
    err = error_of(text, "Case1.txt")
    assert err.line == 15 and "Verlet" in str(err)
    d = parse(text.replace("15                      ndt_DBCPerform", "1  ndt_DBC"))
    assert (d.time_stepping, d.verlet_every, d.dbc_every) == (2, 40, 1)


def test_dbc_zero_means_one():
    assert parse(replace_line("Case1", 14, "0   ndt_DBC")).dbc_every == 1


def test_beach_errors():
    err = error_of(replace_line("Case3", 24, "4   paddle"), "Case3.txt")
    assert err.line == 24 and "paddle type of wavemaker 1 must be one of" in str(err)
    err = error_of(replace_line("Case3", 32, "0   Period"), "Case3.txt")
    assert err.line == 32 and "period" in str(err)
    err = error_of(replace_line("Case3", 20, "95  slope"), "Case3.txt")
    assert err.line == 20 and "slope" in str(err)
    err = error_of(replace_line("Case3", 19, "5.0  flat"), "Case3.txt")
    assert err.line == 19 and "flat bed" in str(err)
    # a sliding wedge with a wavemaker: the generator stops
    text = replace_line("Case3", 37, "1  wedge\n0.3\n2.1\n0.9,0.4,0.6\n0.04,0.04")
    err = error_of(text, "Case3.txt")
    assert err.line == 37 and "wedge" in str(err) and "line 22" in str(err)
    # Case7: a solid obstacle is not valid with the repulsive boundary
    text = replace_line("Case7", 23, "1  rect\n1  solid\n1\n9.0,9.5\n0.3,0.5\n90")
    err = error_of(text, "Case7.txt")
    assert err.line == 24 and "solid obstacle" in str(err)
    # trapezoid corners out of order
    err = error_of(replace_line("Case7", 26, "10.0,0.6085  top end"), "Case7.txt")
    assert err.line == 26 and "top end x" in str(err)


# ----------------------------------------------------------------------------- optional blocks

def test_box_with_walls_obstacles_wavemakers_bodies():
    lines = lines_of("Case1")
    lines[20] = "1  add wall\n2.0   Xwall\n1.0  Zwall\n1  another wall\n3.0\n0.5\n0"
    lines[21] = "1  add obstacle\n1  rectangular\n2  with walls\n2  density\n" \
                "2.0,2.5   x\n0.0,0.5   z\n90  slope\n0   no more"
    lines[22] = ("1  add wavemaker\n1  piston\n0.1  centre\n0,1.0  z range\n0  t0\n"
                 "2  nfreq\n0.05  amplitude\n1.0\n0\n0\n0.03\n1.2\n0.5\n5\n0   another")
    lines[24] = ("1  add floating body\n1  square\n0.2,0.1\n0.5\n1.0,1.0\n0,0\n0,0\n"
                 "10,0\n0.1\n1  another\n2  antifer\n0.3,0.1,0.2\n2.3\n2.0,0.0\n0,0\n0,0\n"
                 "0,0\n0.5\n0")
    d = parse("\n".join(lines))
    box = d.box
    assert [(w.x, w.height) for w in box.walls] == [(2.0, 1.0), (3.0, 0.5)]
    [obs] = box.obstacles
    assert (obs.shape, obs.kind, obs.density_factor) == (1, 2, 2)
    assert (obs.x_range, obs.z_range, obs.inclination_deg) == ((2.0, 2.5), (0.0, 0.5), 90.0)
    [wm] = box.wavemakers
    assert wm.paddle_type == 1 and wm.paddle_swl is None and wm.flap_length is None
    assert [tuple(f) for f in wm.frequencies] == [(0.05, 1.0, 0.0, 0.0), (0.03, 1.2, 0.5, 5.0)]
    f = wm.frequencies[0]
    assert not f.value_is_stroke and f.amplitude == 0.05 and f.stroke == 0.1
    sq, an = box.floating_bodies
    assert sq.body_type == 1 and sq.values["size"] == (0.2, 0.1)
    assert sq.values["angle_omega"] == (10.0, 0.0) and sq.values["friction"] == (0.1,)
    assert an.body_type == 2 and an.values["bottom_top_height"] == (0.3, 0.1, 0.2)
    assert [tuple(r) for r in box.fill_regions] == [(0.03, 1.0, 0.03, 2.0)]
    unsupported = d.unsupported()
    assert [text for _, text in unsupported] == ["floating body 1 (square cylinder)",
                                                 "floating body 2 (Antifer)"]
    assert unsupported[0][0] == sq.lines["type"]


def test_box_initial_conditions_1_and_3():
    lines = lines_of("Case1")
    head, tail = lines[:25], lines[30:]
    d = parse("\n".join(head + ["3  drop", "1.0,1.0  centre", "0.5  radius", "0,-1  vel"]
                        + tail))
    assert d.box.drop.centre == (1.0, 1.0) and d.box.drop.radius == 0.5
    assert d.box.fill_regions == [] and d.box.correct_pressure is None
    assert d.unsupported() == [(26, "initial condition 3 (round drop)")]
    d = parse("\n".join(head + ["1  set", "2", "1.0,1.0", "0,0", "2.0,1.0", "1,0"] + tail))
    assert [(p.x, p.z, p.u, p.w) for p in d.box.initial_particles] == [(1, 1, 0, 0),
                                                                       (2, 1, 1, 0)]


def test_beach_solitary_wave_and_gate():
    lines = lines_of("Case3")
    lines[35] = "1  gate\n2.0\n0,0.3\n0,1\n0.5\n0"
    lines[44] = "1  solitary\n1.0,2.0\n0,0\n0.0\n0.15\n0.03\n1.5"
    d = parse("\n".join(lines))
    b = d.beach
    [g] = b.gates
    assert (g.x, g.z_range, g.velocity, g.start_time) == (2.0, (0.0, 0.3), (0.0, 1.0), 0.5)
    s = b.solitary_wave
    assert (s.x_range, s.y_range, s.zmin, s.depth, s.amplitude, s.x0) == (
        (1.0, 2.0), (0.0, 0.0), 0.0, 0.15, 0.03, 1.5)
    assert [t for _, t in d.unsupported()] == ["solitary wave"]


def test_unsupported_lists_options_with_lines():
    text = replace_line("Case1", 1, "1  restart")
    lines = text.split("\n")
    lines[2] = "4  Beeman"
    lines[5] = "2  gradient correction"
    lines[9] = "3  Morris"
    lines[19] = "1,0,0  periodic"
    d = parse("\n".join(lines))
    got = d.unsupported()
    assert [ln for ln, _ in got] == [1, 3, 6, 10, 20]
    assert "restart" in got[0][1] and "Beeman" in got[1][1]
    assert "kernel correction 2" in got[2][1] and "Morris" in got[3][1]
    assert "x=1" in got[4][1]
    lines = lines_of("Case1")
    lines[9:12] = ["2  ideal gas", "2  h_SWL", "300  TE0"]
    d = parse("\n".join(lines))
    assert (d.eos, d.coefficient, d.temperature, d.c0, d.tait_b) == (2, None, 300.0, None,
                                                                     None)
    assert d.unsupported() == [(10, "equation of state 2 (ideal gas)")]


def test_relative_motion_file_resolution(tmp_path):
    d = parse(deck_text("Case7"), "somewhere/Case7.txt", base_dir=tmp_path)
    assert d.beach.wavemakers[0].motion_file == tmp_path / "FocusWavePaddle.dat"
    text = deck_text("Case7").replace("FocusWavePaddle.dat", "'data\\My Paddle.dat'")
    d = parse(text, str(tmp_path / "Case7.txt"))
    wm = d.beach.wavemakers[0]
    assert wm.motion_file_raw == "data\\My Paddle.dat"
    assert wm.motion_file == tmp_path / "data" / "My Paddle.dat"


# ----------------------------------------------------------------------------- motion file

MOTION = LEGACY / "Case7" / "FocusWavePaddle.dat"


def test_real_motion_file_is_not_monotonic():
    """FocusWavePaddle.dat holds 401 rows 0..20 s (step 0.05), then restarts at 0.40 s with
    19599 rows whose times are printed to 2 decimals (repeated).  It is refused at line 402."""
    with pytest.raises(InputError) as info:
        read_motion_file(MOTION)
    err = info.value
    assert err.line == 402
    assert str(err).startswith(f"{MOTION}, line 402: time 0.4 is not greater than the time "
                               "20 of line 401")
    with pytest.raises(InputError):
        read_deck(deck_path("Case7")).beach.wavemakers[0].load_motion()


def test_motion_file_first_block(tmp_path):
    rows = MOTION.read_text().splitlines()[:401]
    p = tmp_path / "paddle.dat"
    p.write_text("\n".join(rows) + "\n\n")
    t, x, u = read_motion_file(p)
    assert t.shape == x.shape == u.shape == (401,)
    assert t.dtype == np.float64
    assert (t[0], x[0], u[0]) == (0.0, 0.1293650, -0.030650)
    assert t[-1] == 20.0 and np.all(np.diff(t) > 0)
    q = tmp_path / "paddle_commas.dat"
    q.write_bytes("\r\n".join(r.replace("\t", ", ") for r in rows).encode())
    t2, x2, u2 = read_motion_file(q)
    assert np.array_equal(t, t2) and np.array_equal(x, x2) and np.array_equal(u, u2)


@pytest.mark.parametrize("content,line,words", [
    ("0 0 0\n0.1 0.2\n", 2, ["expected 3 numbers"]),
    ("0 0 0\n0.1 abc 0\n", 2, ["expected 3 numbers"]),
    ("0 0 0\n0.1 0 0\n0.1 0 0\n", 3, ["not greater"]),
    ("0 0 0\n\n0.2 0 0\n0.1 0 0\n", 4, ["line 3", "strictly increasing"]),
    ("0 0 0\n", 1, ["at least two rows"]),
    ("\n\n", None, ["empty"]),
])
def test_motion_file_errors(tmp_path, content, line, words):
    p = tmp_path / "m.dat"
    p.write_text(content)
    with pytest.raises(InputError) as info:
        read_motion_file(p)
    assert info.value.line == line
    assert "m.dat" in str(info.value)
    for w in words:
        assert w in str(info.value)
