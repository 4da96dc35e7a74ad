# Declarations of lapsim/solvers/trim_jit.py for the compiled module and for the fold search that cimports it
# (Cython pure-Python mode: this file augments the .py; the .py is the one source of every value).

# the car row's layout (assigned in the .py)
cdef Py_ssize_t M, L, A_CG, B_CG, MG, TF, ACK, Q_CD, ROLL_F, ROLL_R
cdef Py_ssize_t XW, YW, TOE, GAMMA0, ROLL_CAMBER, CRR, K_TOE_FY, K_TOE_FX, K_TOE_MZ, K_CAM_FY, WR, LM_C0, LM_C_V2
cdef Py_ssize_t LM_C_AX, LM_C_AY, AT, N_PAR
cdef double _NAN

cdef (double, double, double) wheel_inputs(const double[::1] x, double v, double c, const double[::1] par,
                                           double[::1] fz, double[::1] kap, double[::1] th, double[::1] gam,
                                           double[::1] dw0, double[::1] ux, double[::1] uy) noexcept nogil
cdef (double, double, double) state(const double[::1] x, double v, double c, const double[::1] par,
                                    const long long[::1] kappa_idx, Py_ssize_t n_drv, const double[::1] tf,
                                    const double[::1] tr, const double[::1] side, bint compliant,
                                    long long[:, ::1] counts, double[:, ::1] W) noexcept nogil
cdef void cos_sin(double[::1] dw, double[:, ::1] cs) noexcept nogil
cdef void residuals(double v, double c, const double[::1] par, const long long[::1] dint, const double[::1] dflt,
                    double cb, double sb, double v2, double[:, ::1] W, double[:, ::1] cs,
                    double[::1] out) noexcept nogil
cdef void eval_one(const double[::1] x, double v, double c, const double[::1] par, const long long[::1] kappa_idx,
                   Py_ssize_t n_drv, const double[::1] TFP, const double[::1] TRP, const double[::1] side,
                   bint compliant, const long long[::1] dint, const double[::1] dflt, double h,
                   long long[:, ::1] counts, double[::1] f, double[:, ::1] jac, bint want_jac, double[:, ::1] W,
                   double[:, ::1] CS, double[:, ::1] XK, double[:, :, ::1] JB, double[:, ::1] D) noexcept nogil
cpdef void eval_jac(const double[::1] x, double v, double c, const double[::1] par, const long long[::1] kappa_idx,
                    Py_ssize_t n_drv, const double[::1] TFP, const double[::1] TRP, const double[::1] side,
                    const long long[::1] dint, const double[::1] dflt, long long[:, ::1] counts, double[::1] f,
                    double[:, ::1] JX, double[::1] RV, double[::1] RC, double[:, ::1] W, double[:, ::1] cs,
                    double[:, ::1] XK, double[:, :, ::1] JB, double[:, ::1] D) noexcept nogil
cdef void lm_step(double[:, ::1] J, double[::1] F, double lam, double[::1] dx) noexcept nogil
cdef double absmax(double[::1] f) noexcept nogil
cdef void lm_trial(double[:, ::1] J, double[::1] F, double lam, const double[::1] step_max, double[::1] x,
                   double[::1] dx, double[::1] xt) noexcept nogil
cdef bint lm_failed(double lam, double lam_fail, double norm, double norm0, bint conv, int it, int stall_n,
                    double stall_f) noexcept nogil
cdef (bint, bint, Py_ssize_t, Py_ssize_t, double, Py_ssize_t, Py_ssize_t) lm_solve(
    double[::1] x, double v, double c, const double[::1] par, const long long[::1] kappa_idx, Py_ssize_t n_drv,
    const double[::1] TFP, const double[::1] TRP, const double[::1] side, bint compliant, const long long[::1] dint,
    const double[::1] dflt, double h, double tol, int max_iter, const double[::1] step_max, double lam_fail,
    int stall_n, double stall_f, Py_ssize_t fmin, bint lazy, long long[:, ::1] counts, double[::1] f,
    double[:, ::1] jac, double[::1] ft, double[:, ::1] jt, double[::1] dx, double[::1] xt, double[:, ::1] W,
    double[:, ::1] CS, double[:, ::1] XK, double[:, :, ::1] JB, double[:, ::1] D, const double[::1] base,
    const long long[::1] sel, const long long[::1] rsel, bint absv, double[:, ::1] S,
    double[:, ::1] SJ) noexcept nogil
