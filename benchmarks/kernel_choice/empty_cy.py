"""The fixed cost of a Cython extension module of this kind: one function taking typed memoryviews (the
memoryview support code Cython emits for every module that uses them).  Built by build.py like mf52_cy."""

import cython


@cython.boundscheck(False)
@cython.wraparound(False)
def copy(src: cython.double[::1], dst: cython.double[::1]):
    i: cython.Py_ssize_t
    for i in range(src.shape[0]):
        dst[i] = src[i]
