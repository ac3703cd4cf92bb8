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

/* physics.precision = "mixed": single-precision records of 8 floats (32 bytes; x, z relative
   to the domain's corner, u, w, rho, p, m, c) into 8 float buffers; with AVX2 eight records
   are loaded as 8-wide vectors and transposed in registers (unpack, shuffle, 128-bit
   permute). */
void sph_gather_records_sp(int n, const int *idx, const float *rec, float *x, float *z, float *u,
                           float *w, float *rho, float *p, float *m, float *c)
{
    float *const out[8] = {x, z, u, w, rho, p, m, c};
    int k = 0;
#ifdef __AVX2__
    for (; k + 8 <= n; k += 8) {
        __m256 a[8], t[8], s[8];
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
            _mm256_storeu_ps(out[q] + k, _mm256_permute2f128_ps(s[q], s[q + 4], 0x20));
            _mm256_storeu_ps(out[q + 4] + k, _mm256_permute2f128_ps(s[q], s[q + 4], 0x31));
        }
    }
#endif
    for (; k < n; k++) {
        const float *r = rec + 8 * (size_t)(idx[k] - 1);
        for (int f = 0; f < 8; f++) out[f][k] = r[f];
    }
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
