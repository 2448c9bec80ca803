/* Shared definitions for every sweepls kernel.  The host builds one program
 * per precision with -DSLS_DOUBLE=1 (double, needs cl_khr_fp64) or without
 * (float); real_t is the working type. */
#ifdef SLS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real_t;
#else
typedef float real_t;
#endif
