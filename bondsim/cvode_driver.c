/* One smooth segment of an ODE simulation with SUNDIALS CVODE (BDF, dense
 * direct linear solver, analytic Jacobian, root finding), run entirely in C
 * on a model's native functions (see bondsim/native.py).
 *
 * A torn DAE  x' = f(t, x, w), 0 = g(t, x, w)  (its library has a residual
 * yp - f, g instead of a right-hand side) is integrated in its state-space
 * form x' = f(t, x, w(x)), as bondsim/solve/torn.py does in Python: at every
 * evaluation the torn unknowns w are found by Newton's method on g from the
 * last solution (dense LU of g_w by SUNDIALS' own routines), and the Jacobian
 * is the Schur complement f_x - f_w g_w^-1 g_x of the full one.  A point where
 * Newton fails is a recoverable error: CVODE retries with a smaller step.
 *
 * Built by bondsim against the SUNDIALS libraries that scikit-sundae ships
 * (the ones already loaded into the process), so no header of SUNDIALS is
 * needed: the few declarations below are those of the SUNDIALS 7 C API.
 * SUNINDEX is defined on the compiler's command line to the index type of
 * that SUNDIALS build.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef double sunrealtype;
typedef SUNINDEX sunindextype;
typedef struct _SUNContext *SUNContext;
typedef struct _generic_N_Vector *N_Vector;
typedef struct _generic_SUNMatrix *SUNMatrix;
typedef struct _generic_SUNLinearSolver *SUNLinearSolver;
typedef int (*CVRhsFn)(sunrealtype, N_Vector, N_Vector, void *);
typedef int (*CVRootFn)(sunrealtype, N_Vector, sunrealtype *, void *);
typedef int (*CVLsJacFn)(sunrealtype, N_Vector, N_Vector, SUNMatrix, void *, N_Vector, N_Vector, N_Vector);

int SUNContext_Create(int comm, SUNContext *ctx);
int SUNContext_Free(SUNContext *ctx);
int SUNContext_ClearErrHandlers(SUNContext ctx);
N_Vector N_VNew_Serial(sunindextype length, SUNContext ctx);
sunrealtype *N_VGetArrayPointer(N_Vector v);
void N_VDestroy(N_Vector v);
SUNMatrix SUNDenseMatrix(sunindextype M, sunindextype N, SUNContext ctx);
sunrealtype *SUNDenseMatrix_Data(SUNMatrix A);
void SUNMatDestroy(SUNMatrix A);
SUNLinearSolver SUNLinSol_Dense(N_Vector y, SUNMatrix A, SUNContext ctx);
SUNMatrix SUNSparseMatrix(sunindextype M, sunindextype N, sunindextype NNZ, int sparsetype, SUNContext ctx);
sunrealtype *SUNSparseMatrix_Data(SUNMatrix A);
sunindextype *SUNSparseMatrix_IndexValues(SUNMatrix A);
sunindextype *SUNSparseMatrix_IndexPointers(SUNMatrix A);
SUNLinearSolver SUNLinSol_SuperLUMT(N_Vector y, SUNMatrix A, int num_threads, SUNContext ctx);
int SUNLinSolFree(SUNLinearSolver S);
void *CVodeCreate(int lmm, SUNContext ctx);
int CVodeInit(void *mem, CVRhsFn f, sunrealtype t0, N_Vector y0);
int CVodeSVtolerances(void *mem, sunrealtype rtol, N_Vector atol);
int CVodeSetUserData(void *mem, void *data);
int CVodeSetLinearSolver(void *mem, SUNLinearSolver LS, SUNMatrix A);
int CVodeSetJacFn(void *mem, CVLsJacFn jac);
int CVodeRootInit(void *mem, int nrtfn, CVRootFn g);
int CVodeSetRootDirection(void *mem, int *rootdir);
int CVodeSetMaxNumSteps(void *mem, long int mxsteps);
int CVodeSetMaxStep(void *mem, sunrealtype hmax);
int CVodeSetMaxOrd(void *mem, int maxord);
int CVodeSetStopTime(void *mem, sunrealtype tstop);
int CVode(void *mem, sunrealtype tout, N_Vector yout, sunrealtype *tret, int itask);
int CVodeGetRootInfo(void *mem, int *rootsfound);
int CVodeGetNumRhsEvals(void *mem, long int *nfevals);
int CVodeGetNumSteps(void *mem, long int *nsteps);
int CVodeGetNumJacEvals(void *mem, long int *njevals);
int CVodeGetNumErrTestFails(void *mem, long int *netfails);
int CVodeGetNumNonlinSolvConvFails(void *mem, long int *nncfails);
void CVodeFree(void **mem);
sunindextype SUNDlsMat_denseGETRF(sunrealtype **a, sunindextype m, sunindextype n, sunindextype *p);
void SUNDlsMat_denseGETRS(sunrealtype **a, sunindextype n, sunindextype *p, sunrealtype *b);

#define CV_BDF 2
#define CV_NORMAL 1
#define CV_ROOT_RETURN 2
#define CV_MEM_FAIL (-20)
#define CSC_MAT 0

typedef void (*model_fn)(double, const double *, const double *, const double *, double *);
typedef void (*residual_fn)(double, const double *, const double *, const double *, const double *, double *);

/* A torn DAE's unknowns w beside its states x: the whole solver vector y = (x, w) at the last
 * solution, and the work space of Newton's method and of the Schur complement. */
typedef struct {
    int n, ns, nw;      /* whole vector, states, torn unknowns */
    int iterations;     /* Newton's limit */
    double tolerance;   /* relative error of w at which it is converged */
    double contraction; /* a rate of successive steps above which g_w is evaluated again */
    int factored;       /* whether lu holds g_w from an earlier evaluation */
    long evaluations[2]; /* residuals and full Jacobians Newton's method evaluated */
    residual_fn residual;
    double *y, *saved;  /* the last solution; a copy of it and of lu while an output is solved */
    double *res, *zero; /* the residual (yp - f, g) and the yp = 0 it is evaluated at */
    double *start, *b;  /* w before a Newton solve; one right-hand side of g_w */
    double *dense;      /* the full Jacobian, column-major n x n */
    double *lu, **lu_cols;
    sunindextype *pivots, *saved_pivots; /* g_w factored in place (column-major nw x nw) */
    int saved_factored;
} torn_t;

typedef struct {
    int n, nnz, sparse; /* n: CVODE's unknowns (a torn DAE's states) */
    model_fn rhs, jac, ind;
    const double *p, *z;
    const int *colptr, *rowind; /* the (full) Jacobian's pattern, compressed columns */
    double *jbuf;               /* its nnz values */
    torn_t *torn;               /* NULL for an ODE */
} model_t;

/* A trial point outside the model's domain gives non-finite numbers: a
 * recoverable failure, so CVODE retries with a smaller step. */
static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

static int f_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    model_t *m = data;
    double *out = N_VGetArrayPointer(ydot);
    m->rhs(t, N_VGetArrayPointer(y), m->p, m->z, out);
    return all_finite(out, m->n) ? 0 : 1;
}

static int f_jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data, N_Vector t1, N_Vector t2,
                 N_Vector t3)
{
    model_t *m = data;
    int n = m->n;
    m->jac(t, N_VGetArrayPointer(y), m->p, m->z, m->jbuf);
    if (m->sparse) { /* the pattern is set again: the linear solver may reorder it */
        sunrealtype *values = SUNSparseMatrix_Data(J);
        sunindextype *rows = SUNSparseMatrix_IndexValues(J), *cols = SUNSparseMatrix_IndexPointers(J);
        for (int k = 0; k <= n; k++)
            cols[k] = m->colptr[k];
        for (int q = 0; q < m->nnz; q++) {
            rows[q] = m->rowind[q];
            values[q] = m->jbuf[q];
        }
    } else {
        double *col_major = SUNDenseMatrix_Data(J);
        memset(col_major, 0, sizeof(double) * (size_t)n * (size_t)n);
        for (int k = 0; k < n; k++)
            for (int q = m->colptr[k]; q < m->colptr[k + 1]; q++)
                col_major[(size_t)k * n + m->rowind[q]] = m->jbuf[q];
    }
    return all_finite(m->jbuf, m->nnz) ? 0 : 1;
}

static int f_root(sunrealtype t, N_Vector y, sunrealtype *g, void *data)
{
    model_t *m = data;
    m->ind(t, N_VGetArrayPointer(y), m->p, m->z, g);
    return 0;
}

/* ---- torn DAEs: the torn unknowns solved inside every evaluation ---- */

static void torn_free(torn_t *w)
{
    if (!w)
        return;
    free(w->y);
    free(w->lu_cols);
    free(w->pivots);
    free(w->saved_pivots);
    free(w);
}

/* The work space of a torn DAE of n unknowns, ns of them states, starting from y0 (NULL when out of memory). */
static torn_t *torn_new(int n, int ns, void *residual, const double *newton, const double *y0)
{
    torn_t *w = calloc(1, sizeof(torn_t));
    if (!w)
        return NULL;
    int nw = n - ns;
    size_t doubles = 3 * (size_t)n + (size_t)ns + 2 * (size_t)nw + (size_t)n * n + 2 * (size_t)nw * nw;
    w->n = n, w->ns = ns, w->nw = nw;
    w->iterations = (int)newton[0], w->tolerance = newton[1], w->contraction = newton[2];
    w->residual = (residual_fn)residual;
    w->y = calloc(doubles, sizeof(double));
    w->lu_cols = malloc(sizeof(double *) * (size_t)nw);
    w->pivots = malloc(sizeof(sunindextype) * (size_t)nw);
    w->saved_pivots = malloc(sizeof(sunindextype) * (size_t)nw);
    if (!w->y || !w->lu_cols || !w->pivots || !w->saved_pivots) {
        torn_free(w);
        return NULL;
    }
    w->saved = w->y + n; /* (n + nw·nw: y and lu) */
    w->res = w->saved + n + (size_t)nw * nw;
    w->zero = w->res + n;
    w->start = w->zero + ns;
    w->b = w->start + nw;
    w->dense = w->b + nw;
    w->lu = w->dense + (size_t)n * n;
    for (int j = 0; j < nw; j++)
        w->lu_cols[j] = w->lu + (size_t)j * nw;
    memcpy(w->y, y0, sizeof(double) * (size_t)n);
    return w;
}

/* The full Jacobian at the last solution into torn->dense. */
static void full_jacobian(model_t *m, double t)
{
    torn_t *w = m->torn;
    size_t n = (size_t)w->n;
    m->jac(t, w->y, m->p, m->z, m->jbuf);
    memset(w->dense, 0, sizeof(double) * n * n);
    for (size_t k = 0; k < n; k++)
        for (int q = m->colptr[k]; q < m->colptr[k + 1]; q++)
            w->dense[k * n + m->rowind[q]] = m->jbuf[q];
}

/* g_w of the full Jacobian factored (LU, partial pivoting); 0 where it is singular or not finite. */
static int factor_tears(torn_t *w)
{
    size_t n = (size_t)w->n, ns = (size_t)w->ns, nw = (size_t)w->nw;
    for (size_t j = 0; j < nw; j++)
        for (size_t i = 0; i < nw; i++)
            w->lu[j * nw + i] = w->dense[(ns + j) * n + ns + i];
    if (!all_finite(w->lu, (int)(nw * nw)))
        return 0;
    return SUNDlsMat_denseGETRF(w->lu_cols, w->nw, w->nw, w->pivots) == 0;
}

/* g_w at the current iterate, evaluated and factored; 0 where it is singular or not finite. */
static int refactor(model_t *m, double t)
{
    m->torn->evaluations[1]++;
    full_jacobian(m, t);
    return m->torn->factored = factor_tears(m->torn);
}

/* The torn unknowns consistent with the states x, by Newton's method on g from the last solution
 * (into torn->y, as TornODE.solve in bondsim/solve/torn.py).  The steps solve with the last factored
 * g_w: the Jacobian is evaluated only where there is none, where a step was not finite, or where
 * successive steps shrank by a rate above the contraction.  Converged where the error left, the step
 * size (relative to 1 + |w|, largest entry) times rate/(1 - rate) (the step itself for a first step
 * or a rate above 1/2), is within the tolerance.  1 when converged, else 0 with the last solution
 * kept and g_w forgotten. */
static int solve_tears(model_t *m, double t, const double *x)
{
    torn_t *w = m->torn;
    int ns = w->ns, nw = w->nw, refresh = !w->factored;
    double *tears = w->y + ns, *step = w->res + ns, previous = INFINITY;
    memcpy(w->start, tears, sizeof(double) * (size_t)nw);
    memcpy(w->y, x, sizeof(double) * (size_t)ns);
    for (int iteration = 0; iteration < w->iterations; iteration++) {
        int fresh = refresh;
        w->evaluations[0]++;
        w->residual(t, w->y, w->zero, m->p, m->z, w->res);
        if (fresh && !refactor(m, t))
            break;
        for (int i = 0; i < nw; i++)
            step[i] = -step[i];
        SUNDlsMat_denseGETRS(w->lu_cols, nw, w->pivots, step);
        refresh = !all_finite(step, nw);
        if (refresh && fresh)
            break;
        if (refresh) /* (the step is not taken) */
            continue;
        double size = 0.0, rate;
        for (int i = 0; i < nw; i++) {
            tears[i] += step[i];
            size = fmax(size, fabs(step[i]) / (1.0 + fabs(tears[i])));
        }
        if (fresh)
            previous = INFINITY; /* (a rate only between steps on one g_w; 0 for a first step) */
        rate = size / previous;
        if (size * (rate > 0.0 && rate < 0.5 ? rate / (1.0 - rate) : 1.0) <= w->tolerance)
            return 1;
        refresh = rate > w->contraction;
        previous = size;
    }
    memcpy(tears, w->start, sizeof(double) * (size_t)nw);
    w->factored = 0; /* (g_w of an iterate that led nowhere: it could lead the next solve to another root) */
    return 0;
}

/* x' = f(t, x, w(x)): the residual yp - f at yp = 0, negated. */
static int torn_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    model_t *m = data;
    torn_t *w = m->torn;
    double *out = N_VGetArrayPointer(ydot);
    if (!solve_tears(m, t, N_VGetArrayPointer(y)))
        return 1;
    w->residual(t, w->y, w->zero, m->p, m->z, w->res);
    for (int i = 0; i < w->ns; i++)
        out[i] = -w->res[i];
    return all_finite(out, w->ns) ? 0 : 1;
}

/* The Schur complement f_x - f_w g_w^-1 g_x of the full Jacobian at (x, w(x)), column by column. */
static int torn_jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data, N_Vector t1, N_Vector t2,
                    N_Vector t3)
{
    model_t *m = data;
    torn_t *w = m->torn;
    size_t n = (size_t)w->n, ns = (size_t)w->ns, nw = (size_t)w->nw;
    double *col_major = SUNDenseMatrix_Data(J);
    if (!solve_tears(m, t, N_VGetArrayPointer(y)))
        return 1;
    full_jacobian(m, t); /* (its g_w factored is the freshest for the next Newton solves) */
    if (!(w->factored = factor_tears(w)))
        return 1;
    for (size_t k = 0; k < ns; k++) {
        for (size_t i = 0; i < nw; i++) /* g_w^-1 g_x, column k */
            w->b[i] = w->dense[k * n + ns + i];
        SUNDlsMat_denseGETRS(w->lu_cols, w->nw, w->pivots, w->b);
        for (size_t r = 0; r < ns; r++) {
            double fw_b = 0.0;
            for (size_t i = 0; i < nw; i++)
                fw_b += w->dense[(ns + i) * n + r] * w->b[i];
            col_major[k * ns + r] = w->dense[k * n + r] - fw_b;
        }
    }
    return all_finite(col_major, (int)(ns * ns)) ? 0 : 1;
}

static int torn_root(sunrealtype t, N_Vector y, sunrealtype *g, void *data)
{
    model_t *m = data;
    solve_tears(m, t, N_VGetArrayPointer(y));
    m->ind(t, m->torn->y, m->p, m->z, g);
    return 0;
}

/* Keep (0) or restore (1) the last solution and the factored g_w. */
static void keep(torn_t *w, int restore)
{
    size_t n = (size_t)w->n, lu = (size_t)w->nw * w->nw, pivots = sizeof(sunindextype) * (size_t)w->nw;
    double *from = restore ? w->saved : w->y, *to = restore ? w->y : w->saved;
    memcpy(to, from, sizeof(double) * n);
    memcpy(restore ? w->lu : w->saved + n, restore ? w->saved + n : w->lu, sizeof(double) * lu);
    memcpy(restore ? w->pivots : w->saved_pivots, restore ? w->saved_pivots : w->pivots, pivots);
    if (restore)
        w->factored = w->saved_factored;
    else
        w->saved_factored = w->factored;
}

/* The whole solver vector at (t, x) into out: x itself for an ODE; for a torn DAE x and its torn
 * unknowns, solved from the last solution, which is kept for the integration with its g_w (so its
 * evaluations do not depend on the output times). */
static void whole_vector(model_t *m, double t, N_Vector x, double *out)
{
    torn_t *w = m->torn;
    if (!w) {
        memcpy(out, N_VGetArrayPointer(x), sizeof(double) * (size_t)m->n);
        return;
    }
    keep(w, 0);
    solve_tears(m, t, N_VGetArrayPointer(x));
    memcpy(out, w->y, sizeof(double) * (size_t)w->n);
    keep(w, 1);
}

/* ---- one segment ---- */

/* CVODE on model m from (t0, x0): tolerances, linear solver, limits, root finding (the driver's
 * options as bondsim_cvode_segment takes them); the first negative CVODE flag, else 0. */
static int configure(void *mem, model_t *m, N_Vector x0, double t0, double rtol, N_Vector abstol,
                     SUNLinearSolver LS, SUNMatrix A, double t_stop, double max_step, long max_steps, int max_order,
                     int n_roots, int *dirs)
{
    int flag, torn = m->torn != NULL;
    if ((flag = CVodeInit(mem, torn ? torn_rhs : f_rhs, t0, x0)) < 0 || (flag = CVodeSetUserData(mem, m)) < 0
        || (flag = CVodeSVtolerances(mem, rtol, abstol)) < 0 || (flag = CVodeSetLinearSolver(mem, LS, A)) < 0
        || (flag = CVodeSetJacFn(mem, torn ? torn_jac : f_jac)) < 0
        || (flag = CVodeSetMaxNumSteps(mem, max_steps)) < 0 || (flag = CVodeSetStopTime(mem, t_stop)) < 0)
        return flag;
    if (max_step > 0 && (flag = CVodeSetMaxStep(mem, max_step)) < 0)
        return flag;
    if (max_order > 0 && (flag = CVodeSetMaxOrd(mem, max_order)) < 0)
        return flag;
    if (n_roots > 0 && ((flag = CVodeRootInit(mem, n_roots, torn ? torn_root : f_root)) < 0
                        || (flag = CVodeSetRootDirection(mem, dirs)) < 0))
        return flag;
    return 0;
}

/* CVODE over the output times until the last one or the first root: the outputs reached go to
 * t_res/y_res (n_res of them, whole solver vectors of n_full entries); at a root or a failure its
 * time and whole vector go to t_root/y_root.  Returns 0, CV_ROOT_RETURN or the negative flag. */
static int output_loop(void *mem, model_t *m, N_Vector x, int n_full, int n_out, const double *t_out,
                       double *t_res, double *y_res, int *n_res, double *t_root, double *y_root, int *roots_found)
{
    for (int k = 0; k < n_out; k++) {
        double t_ret;
        int flag = CVode(mem, t_out[k], x, &t_ret, CV_NORMAL);
        if (flag < 0 || flag == CV_ROOT_RETURN) { /* (a failure: where CVODE stopped, for the diagnosis) */
            *t_root = t_ret;
            whole_vector(m, t_ret, x, y_root);
            if (flag == CV_ROOT_RETURN)
                CVodeGetRootInfo(mem, roots_found);
            return flag;
        }
        t_res[k] = t_ret;
        whole_vector(m, t_ret, x, y_res + (size_t)k * n_full);
        *n_res = k + 1;
    }
    return 0;
}

/* Integrate from t0 over the output times t_out[0..n_out) (all > t0, the last
 * one t_end) until t_end or the first root.  y has n entries, the first n_states
 * of them states; with n_states < n the model is a torn DAE (its library's
 * residual instead of rhs; newton: the iteration limit, tolerance and
 * contraction of bondsim/solve/torn.py) and CVODE integrates its states alone,
 * with a dense Jacobian.  Outputs reached before a root go to t_res/y_res (n_res of them,
 * whole vectors).  Returns 0 at t_end, 2 at a root (t_root, y_root,
 * roots_found[k] = +1/-1 for the indicators that crossed), or the negative
 * CVODE flag (t_root, y_root: where CVODE stopped).  atol: n_states entries.
 * stats: right-hand sides, steps, Jacobians, error-test failures, nonlinear
 * convergence failures, and a torn DAE's residuals and full Jacobians in Newton's method. */
int bondsim_cvode_segment(int n, int n_states, void *rhs, void *residual, void *jac, void *ind, int n_roots,
                          const int *directions, const double *p, const double *z, double t0, const double *y0,
                          int n_out, const double *t_out, double rtol, const double *atol, double max_step,
                          long max_steps, int max_order, int nnz, const int *colptr, const int *rowind, int sparse,
                          const double *newton, double *t_res, double *y_res, int *n_res,
                          double *t_root, double *y_root, int *roots_found, long *stats)
{
    SUNContext ctx = NULL;
    N_Vector x = NULL, abstol = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver LS = NULL;
    void *mem = NULL;
    int flag = CV_MEM_FAIL, torn = n_states < n;
    int *dirs = malloc(sizeof(int) * (size_t)(n_roots > 0 ? n_roots : 1));
    sparse = sparse && !torn; /* (the Schur complement is dense) */
    model_t m = {n_states, nnz, sparse, (model_fn)rhs, (model_fn)jac, (model_fn)ind, p, z, colptr, rowind, NULL, NULL};

    *n_res = 0;
    m.jbuf = malloc(sizeof(double) * (size_t)(nnz > 0 ? nnz : 1));
    m.torn = torn ? torn_new(n, n_states, residual, newton, y0) : NULL;
    if (!dirs || !m.jbuf || (torn && !m.torn) || SUNContext_Create(0, &ctx) != 0)
        goto done;
    memcpy(dirs, directions, sizeof(int) * (size_t)(n_roots > 0 ? n_roots : 0));
    SUNContext_ClearErrHandlers(ctx); /* flags are returned; nothing is printed */
    x = N_VNew_Serial(n_states, ctx);
    abstol = N_VNew_Serial(n_states, ctx);
    A = sparse ? SUNSparseMatrix(n_states, n_states, nnz, CSC_MAT, ctx) : SUNDenseMatrix(n_states, n_states, ctx);
    mem = CVodeCreate(CV_BDF, ctx);
    if (!x || !abstol || !A || !mem)
        goto done;
    memcpy(N_VGetArrayPointer(x), y0, sizeof(double) * (size_t)n_states);
    memcpy(N_VGetArrayPointer(abstol), atol, sizeof(double) * (size_t)n_states);
    LS = sparse ? SUNLinSol_SuperLUMT(x, A, 1, ctx) : SUNLinSol_Dense(x, A, ctx);
    if (!LS)
        goto done;
    flag = configure(mem, &m, x, t0, rtol, abstol, LS, A, t_out[n_out - 1], max_step, max_steps, max_order,
                     n_roots, dirs);
    if (flag < 0)
        goto done;
    flag = output_loop(mem, &m, x, n, n_out, t_out, t_res, y_res, n_res, t_root, y_root, roots_found);
    CVodeGetNumRhsEvals(mem, &stats[0]);
    CVodeGetNumSteps(mem, &stats[1]);
    CVodeGetNumJacEvals(mem, &stats[2]);
    CVodeGetNumErrTestFails(mem, &stats[3]);
    CVodeGetNumNonlinSolvConvFails(mem, &stats[4]);
    if (m.torn)
        memcpy(stats + 5, m.torn->evaluations, sizeof(long) * 2);
done:
    if (mem)
        CVodeFree(&mem);
    if (LS)
        SUNLinSolFree(LS);
    if (A)
        SUNMatDestroy(A);
    if (x)
        N_VDestroy(x);
    if (abstol)
        N_VDestroy(abstol);
    if (ctx)
        SUNContext_Free(&ctx);
    free(dirs);
    free(m.jbuf);
    torn_free(m.torn);
    return flag;
}

/* The values of every variable at n_rows instants: row k of out (width doubles apart) from t[k],
 * the states y + k n and the modes z + k z_stride (0: the same modes for every row), by the model
 * library's values function. */
void bondsim_values_rows(void *values, int n_rows, const double *t, const double *y, int n, const double *p,
                         const double *z, int z_stride, double *out, int width)
{
    model_fn f = (model_fn)values;
    for (int k = 0; k < n_rows; k++)
        f(t[k], y + (size_t)k * n, p, z + (size_t)k * z_stride, out + (size_t)k * width);
}
