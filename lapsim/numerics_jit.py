# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True, infer_types=True
"""Numerical helpers shared by the compiled kernels (Cython pure-Python mode; C interface in ``numerics_jit.pxd``).

:func:`dense_solve` is the one dense linear solve of the kernels: the trim Newton's Levenberg–Marquardt step
(``lapsim.solvers.trim_jit.lm_step``) and the fold search's Newton and bordered systems (``lapsim.solvers.fold_jit``).
Kernels cimport it (``from cython.cimports.lapsim.numerics_jit import dense_solve``, with the plain import beside it
for ``LAPSIM_JIT=0``, docs/developing.md).  Its matrices are raw row-major arrays with a leading dimension (a C
array of the caller, ``cython.declare(cython.double[64])``; run as Python, anything indexable flat);
:func:`dense_solve_mv` takes C-contiguous memoryviews instead, and :func:`solve` is the Python entry.
"""

import cython
from cython.cimports.libc.math import fabs, isfinite

#: :func:`dense_solve`'s results
SOLVED = 0        #: every pivot and every solution component finite
SINGULAR = 1      #: a column's largest remaining |entry| is exactly 0 (``out`` not written)
NOT_FINITE = 2    #: a pivot or a solution component is not finite (``out`` written, with the non-finite values)
if cython.compiled:     # C variables there (numerics_jit.pxd): export their values to Python callers
    globals().update(SOLVED=SOLVED, SINGULAR=SINGULAR, NOT_FINITE=NOT_FINITE)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def dense_solve(M: cython.p_double, ld: cython.Py_ssize_t, b: cython.p_double, out: cython.p_double,
                n: cython.Py_ssize_t) -> cython.int:
    """out (n,) = M⁻¹ b for the n × n matrix M (row-major, row i at M[i·ld]) by Gaussian elimination with partial
    pivoting (the first row of largest |entry| in the column; rows whose multiplier is exactly 0 are left as they
    are); M and b (n,) are overwritten.  Stops at an exactly zero pivot (:data:`SINGULAR`); a non-finite pivot or
    solution component does not stop it (IEEE propagation, as the arithmetic gives it) but is reported
    (:data:`NOT_FINITE`); else :data:`SOLVED`."""
    cython.declare(best=cython.double, col=cython.Py_ssize_t, fac=cython.double, i=cython.Py_ssize_t,
                   j=cython.Py_ssize_t, piv=cython.Py_ssize_t, r=cython.Py_ssize_t, s=cython.double,
                   tmp=cython.double, finite=cython.bint)
    finite = True
    for col in range(n):
        piv = col
        best = fabs(M[col * ld + col])
        for r in range(col + 1, n):
            if fabs(M[r * ld + col]) > best:
                best = fabs(M[r * ld + col])
                piv = r
        if best == 0.0:
            return SINGULAR
        if not isfinite(best):
            finite = False
        if piv != col:
            for j in range(n):
                tmp = M[col * ld + j]
                M[col * ld + j] = M[piv * ld + j]
                M[piv * ld + j] = tmp
            tmp = b[col]
            b[col] = b[piv]
            b[piv] = tmp
        for r in range(col + 1, n):
            fac = M[r * ld + col] / M[col * ld + col]
            if fac != 0.0:
                for j in range(col, n):
                    M[r * ld + j] -= fac * M[col * ld + j]
                b[r] -= fac * b[col]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= M[i * ld + j] * out[j]
        out[i] = s / M[i * ld + i]
        if not isfinite(out[i]):
            finite = False
    return SOLVED if finite else NOT_FINITE


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def dense_solve_mv(M: cython.double[:, ::1], b: cython.double[::1], out: cython.double[::1],
                   n: cython.Py_ssize_t) -> cython.int:
    """:func:`dense_solve` of the leading n × n block of the C-contiguous M (≥ n, ≥ n) and b (≥ n,) into out
    (≥ n,) (memoryviews; M and b overwritten); its status."""
    st: cython.int
    if cython.compiled:     # the memoryviews' data as the C arrays dense_solve takes
        st = dense_solve(cython.address(M[0, 0]), M.shape[1], cython.address(b[0]), cython.address(out[0]), n)
    else:                   # run as Python: M's rows flat (a view of a C-contiguous array)
        st = dense_solve(M.reshape(-1), M.shape[1], b, out, n)
    return st


def solve(M: cython.double[:, ::1], b: cython.double[::1], out: cython.double[::1]) -> cython.int:
    """:func:`dense_solve` from Python: out (n,) = M⁻¹ b for M (n, n), b (n,) (both overwritten); the status
    (:data:`SOLVED`, :data:`SINGULAR`, :data:`NOT_FINITE`)."""
    return dense_solve_mv(M, b, out, b.shape[0])
