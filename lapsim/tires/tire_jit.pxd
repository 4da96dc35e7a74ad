# Declarations of lapsim/tires/tire_jit.py for the compiled module and for the kernels that cimport it
# (Cython pure-Python mode: this file augments the .py; the .py is the one source of every value).

# model ids and the rows' layouts (assigned in the .py)
cdef int TIRE_MF, TIRE_FRICTION, TIRE_FIALA, TIRE_LINEAR, UNLOADED_BIT, FRICTION_C1_BITS, FIALA_C1_BITS
cdef Py_ssize_t MODEL, FR_MUX, FR_MUY, FR_K, FR_FZ0, FR_KP, FR_AP, FR_FZSX, FR_FZSY, FR_PSX, FR_PSY
cdef Py_ssize_t FI_CA, FI_CK, FI_MUS, FI_MUK, FI_W, LI_CA, LI_CK
cdef double _ALPHA_MAX

cpdef (double, double, double) tire_point(const double[::1] P, double fz, double kappa, double alpha, double gamma,
                                          double side, long long[::1] counts) noexcept nogil
cpdef (double, double, double) tire_point_d(const double[::1] P, double fz, double kappa, double alpha,
                                            double gamma, double side, long long[::1] counts,
                                            double[:, ::1] D) noexcept nogil
cpdef int tire_bits(const double[::1] P, double fz, double kappa, double alpha, double gamma,
                    double side) noexcept nogil
cpdef int tire_c1_bits(const double[::1] P) noexcept nogil
