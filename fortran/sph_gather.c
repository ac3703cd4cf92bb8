/* Partner data of the pair loop (sph_forces): the packed per-particle records of the
   listed partners, transposed into contiguous buffers, one buffer per field.

   A record is 4 or 8 doubles (one cache line for 8).  With AVX2 four records are loaded
   as 4-wide vectors and transposed in registers (unpack + 128-bit permute), so that each
   buffer is written a whole vector at a time, instead of the lane-by-lane inserts gcc makes
   of the same copy written in Fortran (about 1.5x faster on an AMD Zen 2,
   docs/performance.md).  Without AVX2 the plain copy runs; the values copied are the same
   either way. */
#include <stddef.h>
#ifdef __AVX2__
#include <immintrin.h>
#endif

/* rec: nf x N doubles (Fortran rec(nf, N)), nf = 4 or 8; idx: n 1-based particle indices;
   out[f][k] = rec(f + 1, idx[k]) for f < nout (nout <= nf) */
static void gather(int n, const int *idx, const double *rec, int nf, double *const *out, int nout)
{
    int k = 0;
#ifdef __AVX2__
    for (; k + 4 <= n; k += 4) {
        const double *r0 = rec + (size_t)nf * (size_t)(idx[k] - 1);
        const double *r1 = rec + (size_t)nf * (size_t)(idx[k + 1] - 1);
        const double *r2 = rec + (size_t)nf * (size_t)(idx[k + 2] - 1);
        const double *r3 = rec + (size_t)nf * (size_t)(idx[k + 3] - 1);
        for (int h = 0; h < nout; h += 4) {
            __m256d a0 = _mm256_loadu_pd(r0 + h), a1 = _mm256_loadu_pd(r1 + h);
            __m256d a2 = _mm256_loadu_pd(r2 + h), a3 = _mm256_loadu_pd(r3 + h);
            __m256d t0 = _mm256_unpacklo_pd(a0, a1), t1 = _mm256_unpackhi_pd(a0, a1);
            __m256d t2 = _mm256_unpacklo_pd(a2, a3), t3 = _mm256_unpackhi_pd(a2, a3);
            __m256d f[4] = {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20),
                            _mm256_permute2f128_pd(t0, t2, 0x31), _mm256_permute2f128_pd(t1, t3, 0x31)};
            for (int q = 0; q < 4 && h + q < nout; q++) _mm256_storeu_pd(out[h + q] + k, f[q]);
        }
    }
#endif
    for (; k < n; k++) {
        const double *r = rec + (size_t)nf * (size_t)(idx[k] - 1);
        for (int f = 0; f < nout; f++) out[f][k] = r[f];
    }
}

/* Left-packing permutations for the neighbour scan below: for the 4-bit mask m of the
   lanes to keep, pack4[m] holds the kept lanes' numbers in order, then the others, so that
   a permutation of 4 ints by it moves the kept lanes to the front.  Filled when the
   library loads. */
#ifdef __AVX2__
static int pack4[16][8];

__attribute__((constructor)) static void fill_pack4(void)
{
    for (int m = 0; m < 16; m++) {
        int q = 0;
        for (int l = 0; l < 4; l++) if (m & (1 << l)) pack4[m][q++] = l;
        for (int l = 0; l < 4; l++) if (!(m & (1 << l))) pack4[m][q++] = l;
        for (; q < 8; q++) pack4[m][q] = q;
    }
}

static inline void append_packed(__m128i j, int mask, int *list, int *count)
{
    __m256i perm = _mm256_loadu_si256((const __m256i *)pack4[mask]);
    __m256i packed = _mm256_permutevar8x32_epi32(_mm256_castsi128_si256(j), perm);
    _mm_storeu_si128((__m128i *)(list + *count), _mm256_castsi256_si128(packed));
    *count += __builtin_popcount((unsigned)mask);
}
#endif

/* Neighbour scan (sph_neighbours' list build): the candidates j = j1..j2 (1-based, a run of
   cells) of particle i at (xi, zi) closer than sqrt(r2max), j /= i, and fluid unless i is
   fluid; appended in order to the SPH partners (sph, *nsph) or, with repulsive walls, when
   either particle is not fluid, to the wall partners (wall, *nwall).  A list that reaches
   cap entries keeps overwriting its last entry (the pair loop reports the clumping).  With
   AVX2, four candidates at a time without branches: the accept/reject branch of the plain
   loop is mispredicted for about a third of the candidates. */
void sph_scan_cells(int j1, int j2, int i, double xi, double zi, double r2max, const double *x,
                    const double *z, const int *kind, int fluid_kind, int fluid_i, int repulsive,
                    int cap, int *sph, int *nsph, int *wall, int *nwall)
{
    int ns = *nsph, nw = *nwall, j = j1;
#ifdef __AVX2__
    const __m256d vxi = _mm256_set1_pd(xi), vzi = _mm256_set1_pd(zi), vmax = _mm256_set1_pd(r2max);
    const __m128i vfluid = _mm_set1_epi32(fluid_kind), vself = _mm_set1_epi32(i);
    const __m128i lanes = _mm_setr_epi32(0, 1, 2, 3);
    for (; j + 3 <= j2 && ns + 4 <= cap && nw + 4 <= cap; j += 4) {
        __m256d dx = _mm256_sub_pd(vxi, _mm256_loadu_pd(x + j - 1));
        __m256d dz = _mm256_sub_pd(vzi, _mm256_loadu_pd(z + j - 1));
        __m256d d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dz, dz));
        __m128i jj = _mm_add_epi32(_mm_set1_epi32(j), lanes);
        int near = _mm256_movemask_pd(_mm256_cmp_pd(d2, vmax, _CMP_LT_OQ));
        int fluid_j = _mm_movemask_ps(_mm_castsi128_ps(
            _mm_cmpeq_epi32(_mm_loadu_si128((const __m128i *)(kind + j - 1)), vfluid)));
        int self = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(jj, vself)));
        int ok = near & ~self & (fluid_i ? 0xF : fluid_j);
        int to_wall = repulsive ? (fluid_i ? ok & ~fluid_j : ok) : 0;
        append_packed(jj, ok & ~to_wall, sph, &ns);
        append_packed(jj, to_wall, wall, &nw);
    }
#endif
    for (; j <= j2; j++) {
        double dx = xi - x[j - 1], dz = zi - z[j - 1];
        int fluid_j = (kind[j - 1] == fluid_kind);
        if (!(dx * dx + dz * dz < r2max) || j == i || !(fluid_i || fluid_j)) continue;
        if (repulsive && !(fluid_i && fluid_j)) {
            nw = nw + 1 < cap ? nw + 1 : cap;
            wall[nw - 1] = j;
        } else {
            ns = ns + 1 < cap ? ns + 1 : cap;
            sph[ns - 1] = j;
        }
    }
    *nsph = ns;
    *nwall = nw;
}

/* The SPH partners of the particle at (xi, zi): their 8-field records (x, z, u, w, rho, p,
   m, c) into the buffers, their squared distances into r2, their indices into jdx, and a
   zero mass for those outside 1e-18 <= r^2 < r2max (beyond the kernel's support, or
   coincident), so that they add nothing to the pair loop's sums; *kept counts the others.
   The buffers are then padded to a multiple of the vector length (4 doubles) with partners
   that add nothing either (zero mass, zero distance vector, rho = 1, r^2 = r2max, index
   self), so that the pair loop's vectorised loops have no scalar remainder, which cost
   about a tenth of the loop for lists of 20-30 partners; the padded length is returned.
   The buffers need n + 4 entries.  With AVX2 four records are loaded as 4-wide vectors
   and transposed in registers (unpack + 128-bit permute), and the distances are computed
   from the transposed x and z while they are in registers. */
int sph_gather_partners(int n, const int *idx, const double *rec, int self, double xi, double zi,
                        double r2max, int *kept, int *jdx, double *r2, double *x, double *z,
                        double *u, double *w, double *rho, double *p, double *m, double *c)
{
    double *const out[8] = {x, z, u, w, rho, p, m, c};
    int k = 0, cnt = 0;
#ifdef __AVX2__
    const __m256d vxi = _mm256_set1_pd(xi), vzi = _mm256_set1_pd(zi);
    const __m256d vmax = _mm256_set1_pd(r2max), vmin = _mm256_set1_pd(1.0e-18);
    for (; k + 4 <= n; k += 4) {
        const double *r[4];
        for (int q = 0; q < 4; q++) r[q] = rec + 8 * (size_t)(idx[k + q] - 1);
        __m256d f[8];
        for (int h = 0; h < 8; h += 4) {
            __m256d a0 = _mm256_loadu_pd(r[0] + h), a1 = _mm256_loadu_pd(r[1] + h);
            __m256d a2 = _mm256_loadu_pd(r[2] + h), a3 = _mm256_loadu_pd(r[3] + h);
            __m256d t0 = _mm256_unpacklo_pd(a0, a1), t1 = _mm256_unpackhi_pd(a0, a1);
            __m256d t2 = _mm256_unpacklo_pd(a2, a3), t3 = _mm256_unpackhi_pd(a2, a3);
            f[h] = _mm256_permute2f128_pd(t0, t2, 0x20);
            f[h + 1] = _mm256_permute2f128_pd(t1, t3, 0x20);
            f[h + 2] = _mm256_permute2f128_pd(t0, t2, 0x31);
            f[h + 3] = _mm256_permute2f128_pd(t1, t3, 0x31);
        }
        __m256d dx = _mm256_sub_pd(vxi, f[0]), dz = _mm256_sub_pd(vzi, f[1]);
        __m256d d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dz, dz));
        __m256d keep = _mm256_and_pd(_mm256_cmp_pd(d2, vmax, _CMP_LT_OQ), _mm256_cmp_pd(d2, vmin, _CMP_GE_OQ));
        f[6] = _mm256_and_pd(f[6], keep);
        for (int q = 0; q < 8; q++) _mm256_storeu_pd(out[q] + k, f[q]);
        _mm256_storeu_pd(r2 + k, d2);
        _mm_storeu_si128((__m128i *)(jdx + k), _mm_loadu_si128((const __m128i *)(idx + k)));
        cnt += __builtin_popcount((unsigned)_mm256_movemask_pd(keep));
    }
#endif
    for (; k < n; k++) {
        const double *r = rec + 8 * (size_t)(idx[k] - 1);
        double dx = xi - r[0], dz = zi - r[1], d = dx * dx + dz * dz;
        for (int f = 0; f < 8; f++) out[f][k] = r[f];
        r2[k] = d;
        jdx[k] = idx[k];
        if (!(d < r2max && d >= 1.0e-18)) m[k] = 0.0; else cnt++;
    }
    *kept = cnt;
    cnt = n;
    for (; cnt % 4 != 0; cnt++) {
        x[cnt] = xi; z[cnt] = zi; u[cnt] = 0.0; w[cnt] = 0.0;
        rho[cnt] = 1.0; p[cnt] = 0.0; m[cnt] = 0.0; c[cnt] = 0.0;
        r2[cnt] = r2max; jdx[cnt] = self;
    }
    return cnt;
}

/* the 4-field records whose first three fields are kept (the SPS stresses xx, xz, zz) */
void sph_gather_records3(int n, const int *idx, const double *rec, double *a, double *b, double *c)
{
    double *const out[3] = {a, b, c};
    gather(n, idx, rec, 4, out, 3);
}

/* physics.precision = "mixed": sph_gather_partners from single-precision records of 8
   floats (32 bytes; x, z relative to the domain's corner, u, w, rho, p, m, c), padded to a
   multiple of 8 (the buffers need n + 8 entries); with AVX2 eight records are loaded as
   8-wide vectors and transposed in registers (unpack, shuffle, 128-bit permute). */
int sph_gather_partners_sp(int n, const int *idx, const float *rec, int self, float xi, float zi,
                           float r2max, int *kept, int *jdx, float *r2, float *x, float *z,
                           float *u, float *w, float *rho, float *p, float *m, float *c)
{
    float *const out[8] = {x, z, u, w, rho, p, m, c};
    int k = 0, cnt = 0;
#ifdef __AVX2__
    const __m256 vxi = _mm256_set1_ps(xi), vzi = _mm256_set1_ps(zi);
    const __m256 vmax = _mm256_set1_ps(r2max), vmin = _mm256_set1_ps(1.0e-18f);
    for (; k + 8 <= n; k += 8) {
        __m256 a[8], t[8], s[8], f[8];
        for (int q = 0; q < 8; q++) a[q] = _mm256_loadu_ps(rec + 8 * (size_t)(idx[k + q] - 1));
        for (int q = 0; q < 4; q++) {
            t[2 * q] = _mm256_unpacklo_ps(a[2 * q], a[2 * q + 1]);
            t[2 * q + 1] = _mm256_unpackhi_ps(a[2 * q], a[2 * q + 1]);
        }
        for (int q = 0; q < 2; q++) {
            s[4 * q + 0] = _mm256_shuffle_ps(t[4 * q], t[4 * q + 2], _MM_SHUFFLE(1, 0, 1, 0));
            s[4 * q + 1] = _mm256_shuffle_ps(t[4 * q], t[4 * q + 2], _MM_SHUFFLE(3, 2, 3, 2));
            s[4 * q + 2] = _mm256_shuffle_ps(t[4 * q + 1], t[4 * q + 3], _MM_SHUFFLE(1, 0, 1, 0));
            s[4 * q + 3] = _mm256_shuffle_ps(t[4 * q + 1], t[4 * q + 3], _MM_SHUFFLE(3, 2, 3, 2));
        }
        for (int q = 0; q < 4; q++) {
            f[q] = _mm256_permute2f128_ps(s[q], s[q + 4], 0x20);
            f[q + 4] = _mm256_permute2f128_ps(s[q], s[q + 4], 0x31);
        }
        __m256 dx = _mm256_sub_ps(vxi, f[0]), dz = _mm256_sub_ps(vzi, f[1]);
        __m256 d2 = _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dz, dz));
        __m256 keep = _mm256_and_ps(_mm256_cmp_ps(d2, vmax, _CMP_LT_OQ), _mm256_cmp_ps(d2, vmin, _CMP_GE_OQ));
        f[6] = _mm256_and_ps(f[6], keep);
        for (int q = 0; q < 8; q++) _mm256_storeu_ps(out[q] + k, f[q]);
        _mm256_storeu_ps(r2 + k, d2);
        _mm256_storeu_si256((__m256i *)(jdx + k), _mm256_loadu_si256((const __m256i *)(idx + k)));
        cnt += __builtin_popcount((unsigned)_mm256_movemask_ps(keep));
    }
#endif
    for (; k < n; k++) {
        const float *r = rec + 8 * (size_t)(idx[k] - 1);
        float dx = xi - r[0], dz = zi - r[1], d = dx * dx + dz * dz;
        for (int f = 0; f < 8; f++) out[f][k] = r[f];
        r2[k] = d;
        jdx[k] = idx[k];
        if (!(d < r2max && d >= 1.0e-18f)) m[k] = 0.0f; else cnt++;
    }
    *kept = cnt;
    cnt = n;
    for (; cnt % 8 != 0; cnt++) {
        x[cnt] = xi; z[cnt] = zi; u[cnt] = 0.0f; w[cnt] = 0.0f;
        rho[cnt] = 1.0f; p[cnt] = 0.0f; m[cnt] = 0.0f; c[cnt] = 0.0f;
        r2[cnt] = r2max; jdx[cnt] = self;
    }
    return cnt;
}

/* the 4-float records whose first three fields are kept (the SPS stresses, "mixed"); with
   SSE four records are transposed at once */
void sph_gather_records3_sp(int n, const int *idx, const float *rec, float *a, float *b, float *c)
{
    int k = 0;
#ifdef __AVX2__
    for (; k + 4 <= n; k += 4) {
        __m128 r0 = _mm_loadu_ps(rec + 4 * (size_t)(idx[k] - 1));
        __m128 r1 = _mm_loadu_ps(rec + 4 * (size_t)(idx[k + 1] - 1));
        __m128 r2 = _mm_loadu_ps(rec + 4 * (size_t)(idx[k + 2] - 1));
        __m128 r3 = _mm_loadu_ps(rec + 4 * (size_t)(idx[k + 3] - 1));
        _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
        _mm_storeu_ps(a + k, r0);
        _mm_storeu_ps(b + k, r1);
        _mm_storeu_ps(c + k, r2);
    }
#endif
    for (; k < n; k++) {
        const float *r = rec + 4 * (size_t)(idx[k] - 1);
        a[k] = r[0]; b[k] = r[1]; c[k] = r[2];
    }
}
