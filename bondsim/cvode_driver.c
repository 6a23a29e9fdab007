/* One smooth segment of an ODE simulation with SUNDIALS CVODE (BDF, dense
 * direct linear solver, analytic Jacobian, root finding), run entirely in C
 * on a model's native functions (see bondsim/native.py).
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

#define CV_BDF 2
#define CV_NORMAL 1
#define CV_ROOT_RETURN 2
#define CV_MEM_FAIL (-20)
#define CSC_MAT 0

typedef void (*model_fn)(double, const double *, const double *, const double *, double *);

typedef struct {
    int n, nnz, sparse;
    model_fn rhs, jac, ind;
    const double *p, *z;
    const int *colptr, *rowind; /* the Jacobian's pattern, compressed columns */
    double *jbuf;               /* its nnz values */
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

/* Integrate from t0 over the output times t_out[0..n_out) (all > t0, the last
 * one t_end) until t_end or the first root.  Outputs reached before a root go
 * to t_res/y_res (n_res of them).  Returns 0 at t_end, 2 at a root (t_root,
 * y_root, roots_found[k] = +1/-1 for the indicators that crossed), or the
 * negative CVODE flag (t_root, y_root: where CVODE stopped).  stats: right-hand sides, steps, Jacobians,
 * error-test failures, nonlinear convergence failures. */
int bondsim_cvode_segment(int n, void *rhs, void *jac, void *ind, int n_roots, const int *directions,
                          const double *p, const double *z, double t0, const double *y0, int n_out,
                          const double *t_out, double rtol, const double *atol, double max_step, long max_steps,
                          int max_order, int nnz, const int *colptr, const int *rowind, int sparse,
                          double *t_res, double *y_res, int *n_res, double *t_root, double *y_root,
                          int *roots_found, long *stats)
{
    SUNContext ctx = NULL;
    N_Vector y = NULL, abstol = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver LS = NULL;
    void *mem = NULL;
    int flag = CV_MEM_FAIL, *dirs = NULL;
    model_t m = {n, nnz, sparse, (model_fn)rhs, (model_fn)jac, (model_fn)ind, p, z, colptr, rowind, NULL};

    *n_res = 0;
    m.jbuf = malloc(sizeof(double) * (size_t)(nnz > 0 ? nnz : 1));
    if (!m.jbuf || SUNContext_Create(0, &ctx) != 0)
        goto done;
    SUNContext_ClearErrHandlers(ctx); /* flags are returned; nothing is printed */
    y = N_VNew_Serial(n, ctx);
    abstol = N_VNew_Serial(n, ctx);
    A = sparse ? SUNSparseMatrix(n, n, nnz, CSC_MAT, ctx) : SUNDenseMatrix(n, n, ctx);
    mem = CVodeCreate(CV_BDF, ctx);
    if (!y || !abstol || !A || !mem)
        goto done;
    memcpy(N_VGetArrayPointer(y), y0, sizeof(double) * (size_t)n);
    memcpy(N_VGetArrayPointer(abstol), atol, sizeof(double) * (size_t)n);
    LS = sparse ? SUNLinSol_SuperLUMT(y, A, 1, ctx) : SUNLinSol_Dense(y, A, ctx);
    if (!LS)
        goto done;
    if ((flag = CVodeInit(mem, f_rhs, t0, y)) < 0 || (flag = CVodeSetUserData(mem, &m)) < 0
        || (flag = CVodeSVtolerances(mem, rtol, abstol)) < 0 || (flag = CVodeSetLinearSolver(mem, LS, A)) < 0
        || (flag = CVodeSetJacFn(mem, f_jac)) < 0 || (flag = CVodeSetMaxNumSteps(mem, max_steps)) < 0
        || (flag = CVodeSetStopTime(mem, t_out[n_out - 1])) < 0)
        goto done;
    if (max_step > 0 && (flag = CVodeSetMaxStep(mem, max_step)) < 0)
        goto done;
    if (max_order > 0 && (flag = CVodeSetMaxOrd(mem, max_order)) < 0)
        goto done;
    if (n_roots > 0) {
        dirs = malloc(sizeof(int) * (size_t)n_roots);
        if (!dirs) {
            flag = CV_MEM_FAIL;
            goto done;
        }
        memcpy(dirs, directions, sizeof(int) * (size_t)n_roots);
        if ((flag = CVodeRootInit(mem, n_roots, f_root)) < 0 || (flag = CVodeSetRootDirection(mem, dirs)) < 0)
            goto done;
    }
    for (int k = 0; k < n_out; k++) {
        double t_ret;
        flag = CVode(mem, t_out[k], y, &t_ret, CV_NORMAL);
        if (flag < 0) { /* where CVODE stopped, for the diagnosis */
            *t_root = t_ret;
            memcpy(y_root, N_VGetArrayPointer(y), sizeof(double) * (size_t)n);
            break;
        }
        if (flag == CV_ROOT_RETURN) {
            *t_root = t_ret;
            memcpy(y_root, N_VGetArrayPointer(y), sizeof(double) * (size_t)n);
            CVodeGetRootInfo(mem, roots_found);
            break;
        }
        t_res[k] = t_ret;
        memcpy(y_res + (size_t)k * n, N_VGetArrayPointer(y), sizeof(double) * (size_t)n);
        *n_res = k + 1;
        flag = 0;
    }
    CVodeGetNumRhsEvals(mem, &stats[0]);
    CVodeGetNumSteps(mem, &stats[1]);
    CVodeGetNumJacEvals(mem, &stats[2]);
    CVodeGetNumErrTestFails(mem, &stats[3]);
    CVodeGetNumNonlinSolvConvFails(mem, &stats[4]);
done:
    if (mem)
        CVodeFree(&mem);
    if (LS)
        SUNLinSolFree(LS);
    if (A)
        SUNMatDestroy(A);
    if (y)
        N_VDestroy(y);
    if (abstol)
        N_VDestroy(abstol);
    if (ctx)
        SUNContext_Free(&ctx);
    free(dirs);
    free(m.jbuf);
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
