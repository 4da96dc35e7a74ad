# Declarations of lapsim/solvers/fold_jit.py for the compiled module (Cython pure-Python mode: this file augments
# the .py; the .py is the one source of every value).

cdef Py_ssize_t C_W, C_A_FIRST, C_A_CAP, C_DTOL, C_THETA, C_GROW, C_ETA, C_RU_EVERY, C_TOL, C_A_TOL, C_DN_TOL
cdef Py_ssize_t C_G_FINE, C_MAX_IT, C_MAX_HALVINGS, C_G_TOL, C_BR_TOL, C_MAX_EVALS, C_PROBE, C_EXPO, C_VERIFY
cdef Py_ssize_t C_V_REL, C_V_ITER, C_V_LAM, C_V_STALL_N, C_V_STALL_F, C_V_STEP, N_CONFIG
cdef Py_ssize_t C_DIP, C_S_PAST, C_PAST_STEP, C_PAST_EVALS, C_MAX_FOLDS, C_G_RISE, C_THETA_PAST, C_PAST_FIRST
cdef Py_ssize_t C_PAST_SMOOTH, C_PAST_BIG
cdef long long FOLD, CAP, NO_START, STUCK, NO_CONV, SINGULAR, CAP_FAIL, KINK, TRIMS_ABOVE, PAST_HIGHER
cdef long long PAST_NONE, PAST_DIP, PAST_ARC, PAST_BUDGET, PAST_FAILED, PAST_FOLDS, PAST_ASPREDICTED
cdef Py_ssize_t N_TIRE_BITS
cdef double _NAN, _INF, LIN_OVER, LIN_MAX, S_PAST_C1

cpdef (bint, int, int, int) lm_trims(const double[::1] x0, double v, double c, const double[::1] par,
                                     const long long[::1] kappa_idx, Py_ssize_t n_drv, const double[::1] TFP,
                                     const double[::1] TRP, const double[::1] side, bint compliant,
                                     const long long[::1] dint, const double[::1] dflt, double h, double tol,
                                     int max_iter, const double[::1] step_max, double lam_fail, int stall_n,
                                     double stall_f, long long[:, ::1] counts, double[:, ::1] WB, double[:, ::1] CS,
                                     double[:, ::1] XK, double[:, :, ::1] JB, double[:, ::1] D, double[:, ::1] LS,
                                     double[::1] x) noexcept nogil
