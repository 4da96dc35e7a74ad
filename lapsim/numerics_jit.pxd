# The C-level interface of lapsim/numerics_jit.py, the kernels' shared numerical helpers (Cython's augmenting
# .pxd; the .py is the one source of every value).

cdef int SOLVED, SINGULAR, NOT_FINITE

cdef int dense_solve(double* M, Py_ssize_t ld, double* b, double* out, Py_ssize_t n) noexcept nogil
cdef int dense_solve_mv(double[:, ::1] M, double[::1] b, double[::1] out, Py_ssize_t n) noexcept nogil
