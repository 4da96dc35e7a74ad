# Declarations of lapsim/tires/mf52_jit.py for the compiled module and for the kernels that cimport it
# (Cython pure-Python mode: this file augments the .py; the .py is the one source of every value).

# the parameter layout's indices (assigned in the .py from LAYOUT's order)
cdef Py_ssize_t MODEL, MF61, MEASURED, SYMMETRIC, FZ_LO, FZ_HI, FZMIN, FZMAX, FNOMIN, KPUMIN, KPUMAX, ALPMIN, ALPMAX
cdef Py_ssize_t CAMMIN, CAMMAX, FZ0, INV_FZ0, LGAX, LGAY, LGAZ, LKYC, LKZC, SHX_0, SHX_1, SVX_0, SVX_1, MUX_0
cdef Py_ssize_t MUX_1, MPDX3, EX_0, EX_1, EX_2, PEX4, KX_0, KX_1, PKX3, CX, CY, MUY_0, MUY_1, MPDY3, KYDEN_0
cdef Py_ssize_t KYDEN_1, KY_C, PKY4, MPKY3, SVYG_0, SVYG_1, SVY_0, SVY_1, KYG0_0, KYG0_1, SHY_0, SHY_1, PHY3, PEY5
cdef Py_ssize_t EY_SIGN, EYCAM_0, EYCAM_1, EY_0, EY_1, SHT_0, SHT_1, SHTG_0, SHTG_1, BT_0, BT_1, BT_2, BT_L
cdef Py_ssize_t BT_CAM, QBZ4, QBZ5, QBZ6, CT, CT_ONE, DT_C, DT_0, DT_1, DT_CAM, QDZ3, QDZ4, ET_0, ET_1, ET_2, ET_G
cdef Py_ssize_t ETG_0, ETG_1, ET_G2PI, ET_ZERO, BR0, BR1, DR_C, DR0_0, DR0_1, DR1_0, DR1_1, DR2_0, DR2_1, SHXA
cdef Py_ssize_t SHXA_ON, BXA_0, BXA_1, RBX2, EXA_CONST, EXA, EXA_0, EXA_1, EXA_ZERO, RCX1, RCX_ONE, SHYK_0, SHYK_1
cdef Py_ssize_t SHYK_ON, BYK_0, BYK_1, RBY2, RBY3, EYK_CONST, EYK, EYK_0, EYK_1, EYK_ZERO, RCY1, RCY_ONE, SVYK_ON
cdef Py_ssize_t DVYK_0, DVYK_1, RVY3, RVY4, RVY5, RVY6, LVYKA, S_C, SFY_0, SFY_1, SG_0, SG_1
cdef double _EPS, _TWO_PI

cpdef double mirror(const double[::1] P, double side) noexcept nogil
cdef (double, double, double) point_w(const double[::1] P, double fz, double kappa, double alpha_w, double gamma_w,
                                       double m, bint combined, long long[::1] counts, bint want_d,
                                       double* D) noexcept nogil
cpdef (double, double, double) mf52_point(const double[::1] P, double fz, double kappa, double alpha, double gamma,
                                          double side, bint combined, long long[::1] counts) noexcept nogil
cpdef int branch_bits(const double[::1] P, double fz, double kappa, double alpha, double gamma,
                      double side) noexcept nogil
