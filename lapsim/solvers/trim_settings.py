"""Numbers of the steady-state trim solver shared by its searches (the multisection of
:mod:`lapsim.solvers.steady_state` and the fold search of :mod:`lapsim.solvers.fold`): one place, so both read the
same values and neither module imports the other for them.
"""

#: Absolute tolerance on the normalised trim residuals (forces ÷ m·g, moment ÷ m·g·l).
TOL = 1e-10
#: Step of the forward-difference Jacobian columns (in the unknowns' own units: rad, slip ratio).
FD_STEP = 1e-7
#: Corrector iterations of a re-try from a converged trim (secant or tangent predictor): a failed trial point
#: bounds the limit search only if it fails after this many.
RETRY_ITER = 15
