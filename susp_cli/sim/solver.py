"""Sparse symmetric positive definite solver for the resistance matrix R_FU.

Every time step solves ``R U = b`` for two right-hand sides with the same
6N x 6N SPD block-sparse matrix (dimensionless: the entries are in the drag
units of ``susp_cli.sim``, lengths in a_S). The values change at every step,
the sparsity pattern only when the neighbour list is rebuilt, so the work is
split in three calls:

- ``set_pattern`` once per neighbour-list rebuild: symbolic analysis and
  fill-reducing ordering, where the backend can keep them;
- ``factorize`` once per step: numeric factorization only;
- ``solve`` once or twice per step.

The input is always the UPPER triangle (incl. diagonal) in CSR form. Read as
CSC, the same three arrays are the LOWER triangle of the symmetric matrix,
which is what CHOLMOD takes; MKL PARDISO takes upper CSR directly.

Backends (``SPDSolver.name``), fastest first as measured by
``benchmarks/solvers.py`` on the 2-core development machine:

- ``pardiso32``: the same PARDISO in single precision, with iterative
  refinement in double precision to a relative residual of 1e-5 (falls back
  to a double-precision factorization for a step where refinement stalls);
  the fastest: factorization and solves take about 0.65 and 0.45 of the
  double-precision ones at N = 2000.
- ``pardiso``: MKL PARDISO through the ``mkl_rt`` library that ``pypardiso``
  loads; analysis once per pattern (phase 11), numeric refactorization
  (phase 22) every step, multithreaded (``threads``; None keeps MKL's default,
  which follows MKL_NUM_THREADS, else all cores). Two threads help on an idle
  2-core machine and hurt on a loaded one.
- ``cholmod``: CHOLMOD supernodal Cholesky from ``cvxopt``; symbolic once
  per pattern, numeric every step.
- ``cholespy``: CHOLMOD through ``cholespy``; it re-runs the ordering and
  symbolic analysis at every factorization (its constructor is the only
  entry point), so it loses to the two above.
- ``qdldl``: QDLDL (simplicial LDL^T, AMD ordering), numeric refactor via
  ``update``.
- ``superlu``: scipy's SuperLU with a symmetric ordering and no pivoting;
  always available, re-orders at every factorization.
- ``cg``: block-Jacobi (6x6) preconditioned conjugate gradients, warm-started
  from the previous solution, relative residual 1e-10. Never chosen by
  ``auto``: with the lubrication singularity (entries up to ~1e3 x the drag,
  condition numbers ~3e3) it needs 100-250 iterations, 10-40x a direct solve.

Packages: ``pypardiso`` (MKL, the two PARDISO backends) is the one default
dependency on x86-64; ``cvxopt``, ``cholespy`` and ``qdldl`` are the
``solvers`` extra of pyproject.toml (``BACKEND_PACKAGES``).  "auto" falls back along
``AUTO_ORDER`` to what is installed (with a warning once per process when that
is not the default); a backend named explicitly but not installed raises
:class:`BackendUnavailable`, whose message says what to install.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from numba import njit
import scipy.sparse.linalg as spla

# Order in which "auto" tries the backends (fastest first, from the benchmark).
AUTO_ORDER: tuple[str, ...] = ("pardiso32", "pardiso", "cholmod", "cholespy", "qdldl", "superlu")
BACKENDS: tuple[str, ...] = AUTO_ORDER + ("cg",)

# The package each backend imports and the extra of pyproject.toml that brings
# it: MKL PARDISO is the default dependency on x86-64 (no extra), the others
# are the [solvers] extra; superlu and cg need only scipy.
BACKEND_PACKAGES: dict[str, tuple[str, str | None]] = {
    "pardiso32": ("pypardiso", None),
    "pardiso": ("pypardiso", None),
    "cholmod": ("cvxopt", "solvers"),
    "cholespy": ("cholespy", "solvers"),
    "qdldl": ("qdldl", "solvers"),
}


def install_hint(package: str, extra: str | None) -> str:
    """What to run to get ``package``: its extra of susp, or the package itself."""
    if extra is None:
        return f"pip install {package} (a default dependency of susp on x86-64)"
    return f"install the {extra} extra (pip install '.[{extra}]' in the susp folder) or pip install {package}"


DEFAULT_BACKEND = AUTO_ORDER[0]


class SolverError(RuntimeError):
    """The factorization failed (matrix not positive definite) or the solver was misused."""


class BackendUnavailable(ImportError):
    """A named backend whose package is not installed; the message says what to install."""


def unavailable_reason(name: str) -> str | None:
    """Why backend ``name`` cannot be used here ("needs cvxopt, ...: pip install ..."), or None if it can."""
    try:
        _make(name, None)
    except (ImportError, OSError, AttributeError) as exc:
        pkg, extra = BACKEND_PACKAGES.get(name, ("?", None))
        return f"needs {pkg}, which does not load here ({type(exc).__name__}: {exc}): {install_hint(pkg, extra)}"
    return None


def _upper_to_full(indptr: np.ndarray, indices: np.ndarray, n: int):
    """Pattern of the full symmetric matrix from its upper triangle.

    Returns (indptr, indices, src) of the full CSR (sorted), where
    ``full_data = upper_data[src]``. The pattern is symmetric, so the same
    arrays are also the full matrix in CSC form.
    """
    nnz = indices.size
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    off = rows != indices
    r = np.concatenate([rows, indices[off]])
    c = np.concatenate([indices, rows[off]])
    src = np.concatenate([np.arange(nnz, dtype=np.int64), np.flatnonzero(off)])
    # Sort entries by (row, col): a stable full CSR with no duplicates.
    order = np.lexsort((c, r))
    full_indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(r, minlength=n), out=full_indptr[1:])
    return full_indptr, c[order], src[order]


def _upper_csr_to_upper_csc(indptr: np.ndarray, indices: np.ndarray, n: int):
    """Upper triangle as CSC: (indptr, indices, src) with ``csc_data = csr_data[src]``."""
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    order = np.lexsort((rows, indices))  # by column, then row
    csc_indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(indices, minlength=n), out=csc_indptr[1:])
    return csc_indptr, rows[order], order


class _Backend:
    """Common interface: set_pattern(indptr, indices, n), factorize(data), solve(b).

    solve gets b of shape (n,) or (n, k), float64, C-contiguous, and returns x
    of the same shape.
    """

    name = ""

    def forget_ordering(self) -> None:
        """The next set_pattern computes its ordering afresh (backends that reuse one)."""

    def factor_cost(self) -> float | None:
        """Cost of a factorization in units of one solve with it (two right-hand
        sides), from the symbolic analysis of the current pattern; None where the
        backend does not report it."""
        return None

    def precondition(self, b):
        """The factor applied as a preconditioner (FactorReuseSolver): its solve,
        without what a backend adds to make it exact."""
        return self.solve(b)


# --------------------------------------------------------------------------- MKL PARDISO

_MKL_DOMAIN_PARDISO = 4


def _point_pypardiso_at_mkl_rt() -> None:
    """Tell pypardiso where the mkl wheel put mkl_rt, unless the user did (PYPARDISO_MKL_RT).

    Without it pypardiso finds the library by a recursive glob of all of sys.prefix,
    once on import and once per PyPardisoSolver: ~1.5 s each in a virtual environment
    with the test and cluster extras, paid by every job process.  The wheel's place
    ({prefix}/lib, or Library/bin on Windows) is looked at directly; anything else
    is left to pypardiso's own search.
    """
    if os.environ.get("PYPARDISO_MKL_RT"):
        return
    prefix = Path(sys.prefix)
    found = sorted((str(p) for pattern in ("lib/libmkl_rt.so*", "lib/libmkl_rt*.dylib", "Library/bin/mkl_rt*.dll")
                    for p in prefix.glob(pattern)), key=len)
    if found:
        os.environ["PYPARDISO_MKL_RT"] = found[0]


class _PardisoBackend(_Backend):
    """MKL PARDISO, real SPD (mtype 2), upper-triangle CSR, zero-based indices."""

    name = "pardiso"
    _lib = None
    _dtype = np.float64

    def __init__(self, threads: int | None = None):
        _point_pypardiso_at_mkl_rt()
        import pypardiso  # locates and loads mkl_rt

        if _PardisoBackend._lib is None:
            lib = pypardiso.PyPardisoSolver().libmkl
            f = lib.pardiso
            pi32 = ctypes.POINTER(ctypes.c_int32)
            f.argtypes = [ctypes.c_void_p, pi32, pi32, pi32, pi32, pi32, ctypes.c_void_p,
                          ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, pi32,
                          ctypes.c_void_p, pi32, ctypes.c_void_p, ctypes.c_void_p, pi32]
            f.restype = None
            _PardisoBackend._lib = lib
        self._f = _PardisoBackend._lib.pardiso
        if threads is not None:
            # Thread count for PARDISO only; leaves MKL's BLAS settings alone.
            _PardisoBackend._lib.MKL_Domain_Set_Num_Threads(
                ctypes.c_int(int(threads)), ctypes.c_int(_MKL_DOMAIN_PARDISO))
        self._pt = np.zeros(64, dtype=np.int64)  # opaque solver handle, must persist
        self._iparm = np.zeros(64, dtype=np.int32)
        ip = self._iparm
        ip[0] = 1    # we set iparm ourselves
        ip[1] = 3    # nested-dissection ordering, parallel (OpenMP) METIS: 6 % faster steps at N = 2000
        ip[9] = 8    # pivot perturbation 1e-8 (unused for SPD, set for completeness)
        ip[17] = -1  # report nnz(L)
        ip[23] = 1   # two-level parallel factorization: faster solve with 2 threads
        ip[27] = 1 if self._dtype == np.float32 else 0  # single or double precision throughout
        ip[34] = 1   # zero-based indices
        self._n = 0
        self._active = False
        self._factored = False
        self._perm = np.zeros(0, dtype=np.int32)
        self._perm_uses = 0
        self._nnz_l_fresh = 0

    reuse_ordering = True
    ORDERING_MAX_REUSE = 20
    ORDERING_FILL_GROWTH = 1.1

    def forget_ordering(self) -> None:
        self._perm = np.zeros(0, dtype=np.int32)

    def _call(self, phase: int, data, nrhs: int = 1, b=None, x=None) -> None:
        err = ctypes.c_int32(0)
        one = ctypes.c_int32(1)
        self._f(self._pt.ctypes.data, ctypes.byref(one), ctypes.byref(one),
                ctypes.byref(ctypes.c_int32(2)), ctypes.byref(ctypes.c_int32(phase)),
                ctypes.byref(ctypes.c_int32(self._n)),
                None if data is None else data.ctypes.data,
                self._ia.ctypes.data, self._ja.ctypes.data, self._perm.ctypes.data,
                ctypes.byref(ctypes.c_int32(nrhs)), self._iparm.ctypes.data,
                ctypes.byref(ctypes.c_int32(0)),
                None if b is None else b.ctypes.data, None if x is None else x.ctypes.data,
                ctypes.byref(err))
        if err.value != 0:
            if err.value == -4:
                raise SolverError("PARDISO: zero pivot, the matrix is not positive definite")
            raise SolverError(f"PARDISO failed in phase {phase} with error {err.value}")

    def _release(self) -> None:
        if self._active:
            self._call(-1, None)
            self._active = False
            self._factored = False

    def threads_in_use(self) -> int:
        """Threads PARDISO runs on (MKL's setting for its domain)."""
        with contextlib.suppress(Exception):
            return max(1, int(self._lib.MKL_Domain_Get_Max_Threads(ctypes.c_int(_MKL_DOMAIN_PARDISO))))
        return 1

    def set_pattern(self, indptr, indices, n):
        self._release()
        n = int(n)
        self._ia = np.ascontiguousarray(indptr, dtype=np.int32)
        self._ja = np.ascontiguousarray(indices, dtype=np.int32)
        # The fill-reducing ordering (METIS, most of phase 11) of the last new
        # pattern is reused for the next ones of the same size: between two
        # neighbour-list rebuilds particles move a fraction of a radius, so the
        # ordering stays good; it is recomputed when the factor has grown by
        # ORDERING_FILL_GROWTH or after ORDERING_MAX_REUSE reuses.
        reuse = (self.reuse_ordering and n == self._n and self._perm.size == n
                 and self._perm_uses < self.ORDERING_MAX_REUSE)
        self._n = n
        if not reuse:
            self._perm = np.zeros(n, dtype=np.int32)
        self._iparm[4] = 1 if reuse else 2  # 1: use perm; 2: compute the ordering and return it in perm
        self._iparm[17] = -1  # ask for nnz(L) again (a reported value switches the report off)
        self._iparm[18] = -1  # and for the factorization's flop count
        # Phase 11 (ordering + symbolic) does not read the values for SPD
        # matrices without scaling/matching; the identity-like ones keep it safe.
        self._call(11, np.ones(self._ja.size, dtype=self._dtype))
        self._active = True
        nnz_l = int(self._iparm[17])
        self.nnz_l, self.factor_mflops = nnz_l, float(self._iparm[18])
        if reuse:
            self._perm_uses += 1
            if nnz_l > self.ORDERING_FILL_GROWTH * self._nnz_l_fresh:
                self._perm_uses = self.ORDERING_MAX_REUSE  # fill grew: a new ordering next time
        else:
            self._perm_uses = 0
            self._nnz_l_fresh = nnz_l

    def factorize(self, data):
        # PARDISO may read A again in the solve (refinement): keep it alive
        self._data = np.ascontiguousarray(data, dtype=self._dtype)
        self._call(22, self._data)
        self._factored = True

    def solve(self, b):
        nrhs = 1 if b.ndim == 1 else b.shape[1]
        bf = np.asfortranarray(b, dtype=self._dtype)
        x = np.empty_like(bf, order="F")
        self._call(33, self._data, nrhs, bf, x)
        return np.ascontiguousarray(x, dtype=np.float64)

    def __del__(self):
        try:
            self._release()
        except Exception:  # interpreter shutdown: nothing left to free
            pass


@njit(cache=True)
def upper_residual(indptr, indices, data, x, b, r):
    """r = b - A x for a symmetric A stored as its upper triangle (CSR); x, b,
    r of shape (n, k).  One pass over the matrix for all k columns."""
    nrow = indptr.shape[0] - 1
    k = x.shape[1]
    r[:, :] = b
    acc = np.empty(k)
    for row in range(nrow):
        acc[:] = 0.0
        for p in range(indptr[row], indptr[row + 1]):
            col = indices[p]
            v = data[p]
            for c in range(k):
                acc[c] += v * x[col, c]
            if col != row:
                for c in range(k):
                    r[col, c] -= v * x[row, c]
        for c in range(k):
            r[row, c] -= acc[c]


# Relative residual |b - A x| / |b| that the single-precision solve is refined
# to.  The error of x is at most cond(A) times it; cond(A) <= ~1e4-1e5 because
# the lubrication is regularised (largest entries ~ 1/delta_lub = 1e3 x drag)
# and the drag bounds the smallest eigenvalue, so the velocities are good to
# ~1e-5 or better: far below the time-stepping error of a step (and a single
# solve alone already gives residuals ~1e-6).
RTOL_SINGLE = 1e-5


# Solve flops per second over factorization flops per second (see factor_cost)
FACTOR_FLOP_EFFICIENCY = 0.2


class _Pardiso32Backend(_Backend):
    """MKL PARDISO in single precision, refined in double to a relative residual.

    The factorization and triangular solves run in float32 (about 1.5 x
    faster factorization and half the memory traffic of the solves); the
    residual ``b - A x`` is computed in float64 and corrected with the
    single-precision factor (iterative refinement) until
    ``|b - A x| <= rtol |b|`` per column.  The residual costs about a solve,
    so it is checked on every ``VERIFY_EVERY``-th solve (and on every solve
    for a while after one that needed correcting); the others are checked
    for finiteness only, as every backend's.  The resistance matrix is well
    conditioned enough that one correction usually suffices (single-precision
    error ~1e-6).  Should refinement stall (condition number near
    1/eps_single), the step is refactorized in double precision instead.
    """

    name = "pardiso32"
    VERIFY_EVERY = 8

    def __init__(self, threads: int | None = None, rtol: float = RTOL_SINGLE, max_refine: int = 6):
        class _Single(_PardisoBackend):
            _dtype = np.float32

        self._single = _Single(threads)
        self._threads = threads
        self._double = None  # made on the first stall
        self.rtol = rtol
        self.max_refine = max_refine
        self.refinements = 0   # corrections in the last solve
        self.fallbacks = 0     # steps refactorized in double precision
        self._solves = 0
        self._strict = 0       # solves left that are checked whatever VERIFY_EVERY says

    def set_pattern(self, indptr, indices, n):
        self._pattern = (indptr, indices, n)
        self._ip = np.ascontiguousarray(indptr, dtype=np.int64)
        self._ix = np.ascontiguousarray(indices, dtype=np.int64)
        self._single.set_pattern(indptr, indices, n)
        self._solves = 0  # the first solve of a new pattern is checked
        if self._double is not None:
            self._double.set_pattern(indptr, indices, n)

    def forget_ordering(self) -> None:
        self._single.forget_ordering()
        if self._double is not None:
            self._double.forget_ordering()

    def factorize(self, data):
        self._data = np.ascontiguousarray(data, dtype=np.float64)
        self._use_double = False
        try:
            self._single.factorize(self._data)
        except SolverError:
            # not positive definite in single precision: this step in double
            # (which raises if the matrix really is not SPD)
            self._factor_double()

    def factor_cost(self) -> float | None:
        # Flops of the factorization over those of a two-column solve
        # (4 nnz(L) per column), times the solve's lower efficiency per flop:
        # dense supernodal BLAS-3 runs ~5x faster per flop than a PCG
        # iteration (triangular solves, memory-bound, plus the matrix product
        # and the Python around them).  Measured on the engine's matrices with
        # benchmarks/factor_reuse.py, AMD EPYC, one thread: a factorization
        # took 17 PCG iterations' time at flops ratio 84 (delta 1.84, N 1000),
        # 9 at 31 (delta 4, N 1000), 3 at 24 (delta 4, N 500).  Only this backend
        # reports it: it already solves to rtol, so PCG to the same rtol keeps
        # its accuracy; the double-precision backends are asked for exact
        # solves and factorize every step.
        # With several threads the factorization speeds up and the PCG
        # iterations hardly do: count it as that many times cheaper.
        single = self._single
        if not self.nnz_l or single.factor_mflops <= 0:
            return None
        return FACTOR_FLOP_EFFICIENCY * 1e6 * single.factor_mflops / (8.0 * self.nnz_l) / single.threads_in_use()

    @property
    def nnz_l(self) -> int:
        return getattr(self._single, "nnz_l", 0)

    def precondition(self, b):
        """The factor's solution without refinement (PCG corrects it): the
        single-precision one, or the double one on a step that fell back."""
        if self._use_double:
            return self._double.solve(b)
        return self._single.solve(b)

    def _factor_double(self) -> None:
        if self._double is None:
            self._double = _PardisoBackend(self._threads)
            self._double.set_pattern(*self._pattern)
        self._double.factorize(self._data)
        self._use_double = True
        self.fallbacks += 1

    def solve(self, b):
        if self._use_double:
            return self._double.solve(b)
        B = np.ascontiguousarray(b.reshape(b.shape[0], -1), dtype=np.float64)
        X = self._single.solve(B).reshape(B.shape)
        self.refinements = 0
        # The residual (a double-precision product with the whole matrix,
        # about the cost of the solve) is checked on the first solve of a
        # pattern and every VERIFY_EVERY-th after it while the checks pass,
        # and on every solve for the next VERIFY_EVERY after one that needed
        # refinement.
        self._solves += 1
        if self._strict == 0 and (self._solves - 1) % self.VERIFY_EVERY:
            return X.reshape(b.shape)
        self._strict = max(0, self._strict - 1)
        R = np.empty_like(B)
        bnorm = np.sqrt((B * B).sum(axis=0))
        bnorm[bnorm == 0.0] = 1.0
        while True:
            upper_residual(self._ip, self._ix, self._data, X, B, R)
            if np.all(np.sqrt((R * R).sum(axis=0)) <= self.rtol * bnorm):
                if self.refinements:
                    self._strict = self.VERIFY_EVERY
                return X.reshape(b.shape)
            if self.refinements == self.max_refine or not np.all(np.isfinite(R)):
                break
            X += self._single.solve(R).reshape(B.shape)
            self.refinements += 1
        # refinement stalled: this step in double precision
        self._factor_double()
        return self._double.solve(b)


# --------------------------------------------------------------------------- CHOLMOD (cvxopt)


class _CvxoptCholmodBackend(_Backend):
    name = "cholmod"

    def __init__(self):
        import cvxopt
        import cvxopt.cholmod

        self._cvx = cvxopt
        self._chol = cvxopt.cholmod

    def set_pattern(self, indptr, indices, n):
        cvx = self._cvx
        # Upper CSR read as CSC is the lower triangle: column c = row c of the upper.
        cols = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
        self._A = cvx.spmatrix(np.ones(indices.size), cvx.matrix(indices.astype(np.int64)),
                               cvx.matrix(cols), (int(n), int(n)))
        # spmatrix stores CCS sorted by (col, row): same order as our data
        # because the column indices of each upper row are sorted.
        self._chol.options["supernodal"] = 2
        self._chol.options["postorder"] = True
        self._F = self._chol.symbolic(self._A, uplo="L")
        self._n = int(n)

    def factorize(self, data):
        self._A.V = self._cvx.matrix(data)
        try:
            self._chol.numeric(self._A, self._F)
        except ArithmeticError as e:
            raise SolverError(f"CHOLMOD: matrix not positive definite (column {e.args[0]})") from e

    def solve(self, b):
        B = self._cvx.matrix(np.asfortranarray(b.reshape(self._n, -1)))
        self._chol.solve(self._F, B)
        return np.array(B).reshape(b.shape)


# --------------------------------------------------------------------------- cholespy


class _CholespyBackend(_Backend):
    name = "cholespy"

    def __init__(self):
        import cholespy

        self._mod = cholespy

    def set_pattern(self, indptr, indices, n):
        self._ip = np.ascontiguousarray(indptr, dtype=np.int32)
        self._ix = np.ascontiguousarray(indices, dtype=np.int32)
        self._n = int(n)

    def factorize(self, data):
        try:
            # CHOLMOD with stype -1 inside: our upper CSR is its lower CSC.
            self._s = self._mod.CholeskySolverD(self._n, self._ip, self._ix,
                                                np.ascontiguousarray(data, dtype=np.float64),
                                                self._mod.MatrixType.CSC)
        except ValueError as e:
            raise SolverError(f"cholespy: {e}") from e

    def solve(self, b):
        x = np.empty_like(b)
        self._s.solve(b, x)
        return x


# --------------------------------------------------------------------------- QDLDL


class _QdldlBackend(_Backend):
    name = "qdldl"

    def __init__(self):
        import qdldl

        self._mod = qdldl

    def set_pattern(self, indptr, indices, n):
        self._cp, self._ri, self._src = _upper_csr_to_upper_csc(indptr, indices, n)
        self._n = int(n)
        self._s = None

    def _csc(self, data):
        return sp.csc_matrix((data[self._src], self._ri, self._cp), shape=(self._n, self._n))

    def factorize(self, data):
        A = self._csc(data)
        try:
            if self._s is None:
                # AMD ordering + symbolic once per pattern, inside the constructor.
                self._s = self._mod.Solver(A, upper=True)
            else:
                self._s.update(A, upper=True)
        except ValueError as e:
            self._s = None
            raise SolverError(f"qdldl: {e}") from e
        # LDL^T factors indefinite matrices too: SPD <=> all pivots D > 0.
        if not np.all(self._s.factors()[1] > 0):
            raise SolverError("qdldl: non-positive pivot, the matrix is not positive definite")

    def solve(self, b):
        if b.ndim == 1:
            return np.asarray(self._s.solve(b))
        return np.column_stack([self._s.solve(np.ascontiguousarray(b[:, k]))
                                for k in range(b.shape[1])])


# --------------------------------------------------------------------------- SuperLU (scipy)


class _SuperLUBackend(_Backend):
    name = "superlu"

    def set_pattern(self, indptr, indices, n):
        self._fp, self._fi, self._src = _upper_to_full(indptr, indices, n)
        self._n = int(n)

    def factorize(self, data):
        A = sp.csc_matrix((data[self._src], self._fi, self._fp), shape=(self._n, self._n))
        try:
            # Symmetric minimum-degree ordering on A+A^T and diagonal pivots: the
            # right settings for SPD (the default COLAMD with partial pivoting is
            # several times slower here).
            self._lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                 options={"SymmetricMode": True})
        except RuntimeError as e:
            raise SolverError(f"SuperLU: {e}") from e
        # No pivoting (perm_r = perm_c), so the pivots are the diagonal of U:
        # all positive <=> the symmetric matrix is positive definite.
        if not np.all(self._lu.U.diagonal() > 0):
            raise SolverError("SuperLU: non-positive pivot, the matrix is not positive definite")

    def solve(self, b):
        return self._lu.solve(b)


# --------------------------------------------------------------------------- block-Jacobi CG


class _CGBackend(_Backend):
    """Preconditioned CG, warm-started from the last solution of each column."""

    name = "cg"

    def __init__(self, rtol: float = 1e-10, maxiter: int = 20000, block: int = 6):
        self.rtol = rtol
        self.maxiter = maxiter
        self.block = block
        self.iterations: list[int] = []  # per column, last solve

    def set_pattern(self, indptr, indices, n):
        self._fp, self._fi, self._src = _upper_to_full(indptr, indices, n)
        self._n = int(n)
        bs = self.block if n % self.block == 0 else 1
        self._bs = bs
        rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(self._fp))
        inblock = rows // bs == self._fi // bs
        self._bpos = np.flatnonzero(inblock)  # positions in the full data
        self._bidx = (rows[inblock] // bs, rows[inblock] % bs, self._fi[inblock] % bs)
        self._x0 = None

    def factorize(self, data):
        full = data[self._src]
        self._A = sp.csr_matrix((full, self._fi, self._fp), shape=(self._n, self._n))
        nb, bs = self._n // self._bs, self._bs
        D = np.zeros((nb, bs, bs))
        D[self._bidx] = full[self._bpos]
        try:
            Dinv = np.linalg.inv(np.linalg.cholesky(D))  # L^-1 per block
        except np.linalg.LinAlgError as e:
            raise SolverError("cg: a diagonal block is not positive definite") from e
        Dinv = np.einsum("bki,bkj->bij", Dinv, Dinv)  # (L L^T)^-1 = L^-T L^-1
        # Block-diagonal sparse matrix: one compiled SpMV per application.
        self._M = sp.bsr_matrix((Dinv, np.arange(nb), np.arange(nb + 1)),
                                shape=(self._n, self._n)).tocsr()

    def solve(self, b):
        B = b.reshape(self._n, -1)
        if self._x0 is None or self._x0.shape != B.shape:
            self._x0 = np.zeros_like(B)
        X = np.empty_like(B)
        self.iterations = []
        for k in range(B.shape[1]):
            it = [0]

            def count(_xk, it=it):
                it[0] += 1

            x, info = spla.cg(self._A, B[:, k], x0=self._x0[:, k], rtol=self.rtol, atol=0.0,
                              maxiter=self.maxiter, M=self._M, callback=count)
            if info != 0:
                raise SolverError(f"cg: no convergence to rtol {self.rtol} in {self.maxiter} iterations")
            X[:, k] = x
            self.iterations.append(it[0])
        self._x0 = X.copy()
        return X.reshape(b.shape)


_FACTORIES = {
    "pardiso32": _Pardiso32Backend,
    "pardiso": _PardisoBackend,
    "cholmod": _CvxoptCholmodBackend,
    "cholespy": _CholespyBackend,
    "qdldl": _QdldlBackend,
    "superlu": _SuperLUBackend,
    "cg": _CGBackend,
}


def available_backends() -> list[str]:
    """Names of the backends whose libraries import on this machine."""
    out = []
    for name in BACKENDS:
        try:
            _make(name, None)
        except ImportError:
            continue
        out.append(name)
    return out


def double_precision_backend() -> str:
    """The fastest available backend that solves in double precision
    throughout (for checks at round-off level, e.g. exact scaling identities)."""
    return next(b for b in available_backends() if b not in ("pardiso32", "cg"))


_WARNED: set[str] = set()


def _warn_slower_default(name: str) -> None:
    """Once per process: "auto" is not on the fastest backend (its package is missing)."""
    if name in _WARNED:
        return
    _WARNED.add(name)
    import warnings

    pkg, extra = BACKEND_PACKAGES[DEFAULT_BACKEND]
    warnings.warn(f"solver auto: {DEFAULT_BACKEND} (MKL PARDISO, the fastest) needs {pkg}, which does not load "
                  f"here; using {name}, about 2x (cholmod) to 13x (superlu) slower per step "
                  f"(benchmarks/solvers.py): {install_hint(pkg, extra)}", RuntimeWarning, stacklevel=3)


def _make(name: str, threads: int | None) -> _Backend:
    if name == "pardiso":
        return _PardisoBackend(threads)
    if name == "pardiso32":
        return _Pardiso32Backend(threads)
    return _FACTORIES[name]()


class SPDSolver:
    """Factor-once, solve-many sparse SPD solver with a reusable pattern.

    backend: "auto" (the fastest backend that imports, in ``AUTO_ORDER``) or a
    name from ``BACKENDS``. threads: thread count for the multithreaded
    backend (pardiso); None keeps the library default (all cores).
    """

    def __init__(self, backend: str = "auto", threads: int | None = None):
        if backend != "auto" and backend not in _FACTORIES:
            raise ValueError(f"backend = {backend!r}: must be 'auto' or one of {', '.join(BACKENDS)}")
        if backend == "auto":
            for cand in AUTO_ORDER:
                try:
                    self._b = _make(cand, threads)
                    break
                except (ImportError, OSError, AttributeError):
                    # Missing package or a broken shared library: try the next one.
                    continue
            if self._b.name != DEFAULT_BACKEND:
                _warn_slower_default(self._b.name)
        else:
            try:
                self._b = _make(backend, threads)
            except (ImportError, OSError, AttributeError) as exc:
                pkg, extra = BACKEND_PACKAGES.get(backend, ("?", None))
                raise BackendUnavailable(f"solver backend {backend!r} needs {pkg}, which does not load here "
                                         f"({type(exc).__name__}: {exc}): {install_hint(pkg, extra)}") from exc
        self.name: str = self._b.name
        self._n: int | None = None
        self._nnz = 0
        self._factored = False

    def forget_ordering(self) -> None:
        """Make the next set_pattern compute a new fill-reducing ordering (a
        run continued from a checkpoint starts with one)."""
        self._b.forget_ordering()

    @property
    def backend(self) -> _Backend:
        """The backend object (for diagnostics, e.g. CG iteration counts)."""
        return self._b

    def set_pattern(self, indptr: np.ndarray, indices: np.ndarray, n: int) -> None:
        """CSR pattern of the UPPER triangle (incl. diagonal), sorted column indices
        per row, int64. Called after each neighbour-list rebuild; does the
        symbolic analysis/ordering once."""
        indptr = np.ascontiguousarray(indptr, dtype=np.int64)
        indices = np.ascontiguousarray(indices, dtype=np.int64)
        n = int(n)
        if indptr.shape != (n + 1,) or indptr[0] != 0 or indptr[-1] != indices.size:
            raise ValueError(f"indptr must have length n + 1 = {n + 1}, start at 0 and end at nnz")
        if indices.size:
            rows = np.repeat(np.arange(n), np.diff(indptr))
            if np.any(indices < rows) or np.any(indices >= n):
                raise ValueError("indices must lie in the upper triangle, in [row, n)")
            first = indptr[:-1][np.diff(indptr) > 0]
            step = np.diff(indices)
            step[first[first > 0] - 1] = 1  # row boundaries may go down
            if np.any(step <= 0):
                raise ValueError("column indices must be sorted and unique within each row")
        diag_present = np.zeros(n, dtype=bool)
        diag_present[indices[indices == np.repeat(np.arange(n), np.diff(indptr))]] = True
        if not diag_present.all():
            raise ValueError("the pattern must contain the whole diagonal")
        self._b.set_pattern(indptr, indices, n)
        self._n, self._nnz = n, indices.size
        self._factored = False

    def factorize(self, data: np.ndarray) -> None:
        """Numeric factorization for values in the pattern's order (float64).
        Raises SolverError if the matrix is not positive definite."""
        if self._n is None:
            raise SolverError("factorize() called before set_pattern()")
        data = np.ascontiguousarray(data, dtype=np.float64)
        if data.shape != (self._nnz,):
            raise ValueError(f"data must have shape ({self._nnz},), got {data.shape}")
        self._factored = False
        self._b.factorize(data)
        self._factored = True

    @property
    def provenance(self) -> str:
        """How the solves were done, for the job file's ``solver`` attribute."""
        return self.name

    def solve(self, b: np.ndarray) -> np.ndarray:
        """b of shape (n,) or (n, k); returns x with the same shape."""
        if not self._factored:
            raise SolverError("solve() called before a successful factorize()")
        b = np.ascontiguousarray(b, dtype=np.float64)
        if b.ndim not in (1, 2) or b.shape[0] != self._n:
            raise ValueError(f"b must have shape ({self._n},) or ({self._n}, k), got {b.shape}")
        x = self._b.solve(b)
        # Cheap last guard: some backends (PARDISO on a diagonal matrix) let a
        # negative pivot through as NaN instead of an error.
        if not np.all(np.isfinite(x)):
            raise SolverError(f"{self.name}: non-finite solution, the matrix is not positive definite")
        return x


# --------------------------------------------------------------------------- factor reuse

# A PCG step costs at least 2 solves, a matrix product and, in practice, two
# to four iterations: below this factorization cost (in solves) it does not
# pay (benchmarks/factor_reuse.py: at F = 4.7, delta 4 and N 500, the reuse
# ran 0.7 x as fast as factorizing every step).
REUSE_MIN_FACTOR_COST = 7.0


class FactorReuseSolver:
    """An :class:`SPDSolver` that keeps its factor over several steps.

    Between two steps the particles move by ~``disp_max`` (1e-3 a_S), so the
    resistance matrix changes little and the factor of an earlier one is an
    excellent preconditioner: the system is solved by preconditioned
    conjugate gradients (the flexible variant, since a single-precision factor
    is not exactly the inverse of anything symmetric) to the relative residual
    ``rtol`` per column, the accuracy :class:`_Pardiso32Backend` refines to.

    When to factorize again is decided on cost, counted in solves: a
    factorization costs ``F`` (the backend's :meth:`_Backend.factor_cost`,
    from the symbolic analysis), a PCG step 2 + its iterations (plus its
    matrix products).  The factor is renewed at the next step once the last
    step cost more than the average per step since the last factorization
    (the optimal renewal rule for costs that grow with the factor's age); a
    solve that would cost more than a fresh factorization is abandoned and
    redone with one at once.  A backend that does not report ``F``, or an
    ``F`` below ``REUSE_MIN_FACTOR_COST`` (a PCG step cannot pay), factorizes every step as
    :class:`SPDSolver` does.  A factor stays usable across a neighbour-list
    rebuild (the same 6N unknowns); the new pattern goes to the backend at the
    next factorization.

    The schedule depends only on the iteration counts and the symbolic
    analysis, so runs are reproducible; :meth:`forget_ordering` (called at
    every checkpoint) also forces a fresh factor, so that a run resumed from a
    checkpoint continues bit for bit.  Non-SPD matrices are still refused: by
    the backend when it factorizes, and by a breakdown of the iteration
    (p.Ap <= 0), which forces a factorization.
    """

    def __init__(self, backend: str = "auto", threads: int | None = None, *, rtol: float = RTOL_SINGLE,
                 max_iterations: int = 50):
        self._inner = SPDSolver(backend, threads=threads)
        self.name: str = self._inner.name
        self.rtol = rtol
        self.max_iterations = max_iterations
        self._pattern = None        # the current pattern (indptr, indices, n), int64
        self._inner_has_pattern = False
        self._data = None
        self._have_factor = False   # a factor (of this or an earlier matrix) exists
        self._fresh = False         # the factor is of the current matrix
        self._refactor = True       # factorize at the next factorize() call
        self._cost_f = None         # a factorization, in solves
        self._cost_mv = 0.0         # a product with the matrix, in solves
        self._cost_since = 0.0      # solves spent since the last factorization
        self._steps_since = 0
        self.factorizations = 0
        self.iterations = 0         # PCG iterations over all solves
        self.abandoned = 0          # PCG solves given up for a fresh factorization

    @property
    def provenance(self) -> str:
        """How the solves were done, for the job file's ``solver`` attribute."""
        if not self._reuse_pays():
            return self.name
        return (f"{self.name}, factor reused across steps (flexible PCG to relative residual "
                f"{self.rtol:g}, renewed on cost)")

    def set_pattern(self, indptr: np.ndarray, indices: np.ndarray, n: int) -> None:
        """As :meth:`SPDSolver.set_pattern`; the backend gets it at the next factorization."""
        n = int(n)
        if self._pattern is not None and n != self._pattern[2]:
            self._refactor = True  # another size: the old factor is of no use
        self._pattern = (np.ascontiguousarray(indptr, dtype=np.int64),
                         np.ascontiguousarray(indices, dtype=np.int64), n)
        self._inner_has_pattern = False
        if not self._have_factor or self._refactor:
            self._give_pattern()

    def _give_pattern(self) -> None:
        self._have_factor = self._fresh = False
        self._inner.set_pattern(*self._pattern)  # validates the pattern
        self._inner_has_pattern = True

    def forget_ordering(self) -> None:
        self._inner.forget_ordering()
        self._refactor = True

    def _reuse_pays(self) -> bool:
        return self._cost_f is not None and self._cost_f >= REUSE_MIN_FACTOR_COST

    def _factorize_now(self) -> None:
        if not self._inner_has_pattern:
            self._give_pattern()
        self._have_factor = self._fresh = False
        self._inner.factorize(self._data)
        self._have_factor = self._fresh = True
        self._cost_f = self._inner._b.factor_cost()
        # a product with the matrix against a two-column solve: nnz(A_upper) / (2 nnz(L))
        nnz_l = getattr(self._inner._b, "nnz_l", 0)
        self._cost_mv = self._pattern[1].size / (2.0 * nnz_l) if nnz_l else 0.0
        self._refactor = not self._reuse_pays()
        self._cost_since = (self._cost_f or 0.0) + 1.0
        self._steps_since = 1
        self.factorizations += 1

    def factorize(self, data: np.ndarray) -> None:
        """Take the matrix values (pattern order, float64); factorize them
        only when the schedule says so."""
        if self._pattern is None:
            raise SolverError("factorize() called before set_pattern()")
        data = np.ascontiguousarray(data, dtype=np.float64)
        if data.shape != self._pattern[1].shape:
            raise ValueError(f"data must have shape ({self._pattern[1].size},), got {data.shape}")
        self._data = data
        self._fresh = False
        if self._refactor or not self._have_factor:
            self._factorize_now()

    def solve(self, b: np.ndarray) -> np.ndarray:
        """b of shape (n,) or (n, k); returns x with the same shape."""
        if self._data is None or not self._have_factor:
            raise SolverError("solve() called before a successful factorize()")
        b = np.ascontiguousarray(b, dtype=np.float64)
        n = self._pattern[2]
        if b.ndim not in (1, 2) or b.shape[0] != n:
            raise ValueError(f"b must have shape ({n},) or ({n}, k), got {b.shape}")
        if not self._fresh:
            x = self._pcg(b.reshape(n, -1))
            if x is not None:
                return x.reshape(b.shape)
            self.abandoned += 1
            self._factorize_now()  # too dear or broke down: this step with its own factor
        return self._inner.solve(b)

    def _pcg(self, B: np.ndarray) -> np.ndarray | None:
        ip, ix, _ = self._pattern
        A = self._data
        per_iteration = 1.0 + self._cost_mv
        # beyond this many iterations a fresh factorization is cheaper for this step
        cap = min(self.max_iterations, int((self._cost_f + 1.0 - 2.0 - self._cost_mv) / per_iteration))
        M = self._inner._b.precondition
        tol = self.rtol * np.sqrt((B * B).sum(axis=0))
        X = M(B)          # the stale factor's solution
        R = np.empty_like(B)
        upper_residual(ip, ix, A, X, B, R)
        Z = M(R)
        P = Z.copy()
        zero = np.zeros_like(B)
        NAP = np.empty_like(B)            # -A P, by the residual kernel with b = 0
        rz = (R * Z).sum(axis=0)
        it = 0
        while True:
            active = np.sqrt((R * R).sum(axis=0)) > tol   # columns still short of rtol
            if not active.any():
                break
            if it >= cap:
                self.iterations += it
                return None
            it += 1
            upper_residual(ip, ix, A, P, zero, NAP)
            pap = -(P * NAP).sum(axis=0)
            if not np.all(pap[active] > 0.0):
                self.iterations += it
                return None  # breakdown: the matrix is not SPD (or the iteration lost it)
            alpha = np.where(active, rz / np.where(active, pap, 1.0), 0.0)
            X += alpha * P
            R += alpha * NAP
            Z_new = M(R)
            # flexible (Polak-Ribiere) beta: robust to a slightly nonlinear preconditioner
            beta = np.where(active, (R * (Z_new - Z)).sum(axis=0) / np.where(active, rz, 1.0), 0.0)
            Z = Z_new
            rz = (R * Z).sum(axis=0)
            P = Z + beta * P
        if not np.all(np.isfinite(X)):
            return None
        self.iterations += it
        cost = 2.0 + self._cost_mv + it * per_iteration
        self._steps_since += 1
        self._cost_since += cost
        if cost * self._steps_since > self._cost_since:
            self._refactor = True  # dearer than the average since the factorization: renew it
        return X
