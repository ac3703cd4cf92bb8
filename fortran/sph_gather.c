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

/* the 8-field records (x, z, u, w, rho, p, m, c) */
void sph_gather_records(int n, const int *idx, const double *rec, double *x, double *z, double *u,
                        double *w, double *rho, double *p, double *m, double *c)
{
    double *const out[8] = {x, z, u, w, rho, p, m, c};
    gather(n, idx, rec, 8, out, 8);
}

/* the 4-field records whose first three fields are kept (the SPS stresses xx, xz, zz) */
void sph_gather_records3(int n, const int *idx, const double *rec, double *a, double *b, double *c)
{
    double *const out[3] = {a, b, c};
    gather(n, idx, rec, 4, out, 3);
}
