/* Shared definitions for every sweepls kernel.  The host builds each
 * program per precision: -DSLS_DOUBLE=1 (double, needs cl_khr_fp64), none
 * (float), or -DSLS_IO_DOUBLE=1 (float arithmetic on double coordinate
 * arrays: the float projector on a device that shares host memory, which
 * then shifts and rounds on the device instead of in a host pass).
 * real_t is the working type, in_t the type of the coordinate arrays. */
#if defined(SLS_DOUBLE) || defined(SLS_IO_DOUBLE)
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double in_t;
#else
typedef float in_t;
#endif
#ifdef SLS_DOUBLE
typedef double real_t;
#else
typedef float real_t;
#endif
