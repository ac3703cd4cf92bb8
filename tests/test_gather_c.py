"""The C kernels of the pair loop and the list build (fortran/sph_gather.c): the AVX2 paths
(transposes, left-packing by a mask table) against the plain C paths of the same file and
against numpy, on random partners.  The Fortran core is built with -march=native, so on an
AVX2 machine the plain paths only run for the remainders; here each file is compiled twice,
with and without AVX2, and both must give what the rules say."""
from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "fortran" / "sph_gather.c"
FLUID, WALL = 1, 2


def _has_avx2() -> bool:
    try:
        return " avx2 " in " " + Path("/proc/cpuinfo").read_text().replace("\n", " ") + " "
    except OSError:
        return False


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    out = {}
    variants = {"plain": ["-mno-avx2"]}
    if _has_avx2():
        variants["avx2"] = ["-mavx2", "-mfma"]
    for name, flags in variants.items():
        so = tmp_path_factory.mktemp("gather") / f"gather_{name}.so"
        subprocess.run([cc, "-O2", "-shared", "-fPIC", *flags, str(SOURCE), "-o", str(so)], check=True)
        out[name] = ctypes.CDLL(str(so))
    return out


def _ptr(a: np.ndarray, ctype):
    return a.ctypes.data_as(ctypes.POINTER(ctype))


def _scan(lib, j1, j2, i, xi, zi, r2max, x, z, kind, fluid_i, repulsive, cap=2047):
    sph = np.zeros(cap + 8, np.int32)
    wall = np.zeros(cap + 8, np.int32)
    ns, nw = ctypes.c_int(0), ctypes.c_int(0)
    lib.sph_scan_cells(ctypes.c_int(j1), ctypes.c_int(j2), ctypes.c_int(i), ctypes.c_double(xi),
                       ctypes.c_double(zi), ctypes.c_double(r2max), _ptr(x, ctypes.c_double),
                       _ptr(z, ctypes.c_double), _ptr(kind, ctypes.c_int), ctypes.c_int(FLUID),
                       ctypes.c_int(fluid_i), ctypes.c_int(repulsive), ctypes.c_int(cap),
                       _ptr(sph, ctypes.c_int), ctypes.byref(ns), _ptr(wall, ctypes.c_int), ctypes.byref(nw))
    return sph[:ns.value].tolist(), wall[:nw.value].tolist()


@pytest.mark.parametrize("fluid_i", [1, 0])
@pytest.mark.parametrize("repulsive", [0, 1])
def test_neighbour_scan_follows_the_listing_rule(libs, fluid_i, repulsive):
    rng = np.random.default_rng(7 + 2 * fluid_i + repulsive)
    n = 203                                      # not a multiple of 4: the remainder runs too
    x = rng.uniform(0.0, 1.0, n)
    z = rng.uniform(0.0, 1.0, n)
    kind = np.where(rng.random(n) < 0.7, FLUID, WALL).astype(np.int32)
    i = 57                                       # 1-based; inside the scanned run
    xi, zi, r2max = x[i - 1], z[i - 1], 0.35 ** 2
    j1, j2 = 11, 190
    # the rule (sph_neighbours.scan_particle): closer than sqrt(r2max), not i itself, fluid
    # unless i is fluid; with repulsive walls, pairs with a non-fluid particle are wall pairs
    j = np.arange(j1, j2 + 1)
    near = ((xi - x[j - 1]) ** 2 + (zi - z[j - 1]) ** 2 < r2max) & (j != i)
    fluid_j = kind[j - 1] == FLUID
    ok = near & (fluid_j | bool(fluid_i))
    to_wall = ok & bool(repulsive) & ~(fluid_j & bool(fluid_i))
    expect = (j[ok & ~to_wall].tolist(), j[to_wall].tolist())
    assert ok.sum() > 20                          # the run is not trivial
    if fluid_i and repulsive:
        assert len(expect[0]) > 10 and len(expect[1]) > 5
    for name, lib in libs.items():
        assert _scan(lib, j1, j2, i, xi, zi, r2max, x, z, kind, fluid_i, repulsive) == expect, name


def test_neighbour_scan_caps_a_full_list(libs):
    # a list that reaches cap keeps overwriting its last entry (clumping is reported later)
    n = 64
    x = np.zeros(n)
    z = np.zeros(n)
    kind = np.full(n, FLUID, np.int32)
    for name, lib in libs.items():
        sph, wall = _scan(lib, 1, n, 1, 0.0, 0.0, 1.0, x, z, kind, 1, 0, cap=10)
        assert len(sph) == 10 and wall == [], name
        assert sph[:9] == list(range(2, 11)) and sph[9] == n, name


@pytest.mark.parametrize("single", [False, True])
def test_gather_transposes_records_masks_the_support_and_pads(libs, single):
    rng = np.random.default_rng(11 + single)
    ftype, ctype = (np.float32, ctypes.c_float) if single else (np.float64, ctypes.c_double)
    lanes = 8 if single else 4
    npart, n = 300, 61                           # 61: whole vectors and a remainder
    rec = rng.uniform(0.5, 1.5, (npart, 8)).astype(ftype)       # x, z, u, w, rho, p, m, c
    idx = rng.choice(np.arange(1, npart + 1), n, replace=False).astype(np.int32)
    xi, zi = ftype(1.0), ftype(1.0)
    r2max = ftype(0.2)
    idx[5] = 300
    rec[299, :2] = (xi, zi)                      # a coincident partner: masked too
    self_index = 7
    results = {}
    for name, lib in libs.items():
        bufs = [np.full(n + 8, -7.0, ftype) for _ in range(9)]  # r2 and the 8 fields
        jdx = np.zeros(n + 8, np.int32)
        kept = ctypes.c_int(-1)
        fn = lib.sph_gather_partners_sp if single else lib.sph_gather_partners
        fn.restype = ctypes.c_int
        padded = fn(ctypes.c_int(n), _ptr(idx, ctypes.c_int), _ptr(np.ascontiguousarray(rec.ravel()), ctype),
                    ctypes.c_int(self_index), ctype(xi), ctype(zi), ctype(r2max), ctypes.byref(kept),
                    _ptr(jdx, ctypes.c_int), *[_ptr(b, ctype) for b in bufs])
        results[name] = (padded, kept.value, jdx, bufs)
    part = rec[idx - 1]
    r2 = (xi - part[:, 0]) ** 2 + (zi - part[:, 1]) ** 2
    inside = (r2 < r2max) & (r2 >= 1e-18)
    assert 5 < inside.sum() < n - 5 and not inside[5]
    for name, (padded, kept, jdx, (r2_c, *fields)) in results.items():
        # the listed partners: transposed, the ones outside the support with zero mass
        assert kept == inside.sum(), name
        assert np.array_equal(jdx[:n], idx), name
        np.testing.assert_allclose(r2_c[:n], r2, rtol=1e-6 if single else 1e-14, atol=0, err_msg=name)
        for f in range(8):
            want = np.where(inside, part[:, 6], 0) if f == 6 else part[:, f]
            assert np.array_equal(fields[f][:n], want), (name, f)
        # then padded to whole vectors with partners that add nothing: zero mass, a zero
        # distance vector, a finite density and kernel argument, the particle's own index
        assert padded == -(-n // lanes) * lanes, name
        pad = slice(n, padded)
        assert np.all(fields[6][pad] == 0) and np.all(fields[4][pad] > 0), name
        assert np.all(fields[0][pad] == xi) and np.all(fields[1][pad] == zi), name
        assert np.all(r2_c[pad] == r2max) and np.all(jdx[pad] == self_index), name
        assert np.all(fields[0][padded:] == -7.0), name                 # nothing beyond
