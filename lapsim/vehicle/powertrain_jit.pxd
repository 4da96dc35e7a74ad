# The C-level interface of lapsim/vehicle/powertrain_jit.py that lapsim/vehicle/brakes_jit.py and
# lapsim/vehicle/combined_jit.py cimport (Cython's augmenting .pxd; the .py is the source, see its docstring).

cdef double CAP_DEFAULT
cdef Py_ssize_t F_M, F_KDRAG, F_CAY, F_SHARE, F_SPLIT, I_DRIVE, NE, T_BRAKE
cdef Py_ssize_t E_NEED0, E_NEED1, E_FZAY, IL_FOUND, NIL

cdef double nmin(double a, double b) noexcept nogil
cdef double nmax(double a, double b) noexcept nogil
cdef double lift_accel(const double[:, ::1] F, Py_ssize_t k, double v, bint rear) noexcept nogil
cdef (double, double, double) loads_caps(const double[:, ::1] F, const long long[:, ::1] I, Py_ssize_t k,
                                         const double[:, ::1] TB, Py_ssize_t tab, bint comb, double[:, ::1] el,
                                         Py_ssize_t e, double v, double a, double[::1] fz, Py_ssize_t j0,
                                         Py_ssize_t j1, Py_ssize_t rule) noexcept nogil
cdef (double, double, double, double, double) combined_caps(const double[:, ::1] F, const long long[:, ::1] I,
                                                            Py_ssize_t k, const double[:, ::1] TB,
                                                            double[:, ::1] el, Py_ssize_t e, double v, double a,
                                                            double[::1] fz) noexcept nogil
cdef void illinois_start(double[:, ::1] B, Py_ssize_t s, double lo, double hi, double f_lo,
                         double f_hi) noexcept nogil
cdef double illinois_next(double[:, ::1] B, Py_ssize_t s) noexcept nogil
cdef bint illinois_record(double[:, ::1] B, Py_ssize_t s, double x, double fx, double xtol,
                          double ftol) noexcept nogil
cdef double illinois_result(double[:, ::1] B, Py_ssize_t s) noexcept nogil
