/* A compile-time check that C11 and OpenCL C both take: _Static_assert in
 * C, and in OpenCL C (whose 1.2 dialect has none) a typedef of a char array
 * whose size is negative when the condition fails.  NAME names the check in
 * the compiler's message (an identifier). */
#ifndef POLMC_STATIC_CHECK_H
#define POLMC_STATIC_CHECK_H

#ifdef __OPENCL_VERSION__
#define POLMC_STATIC_CHECK(COND, NAME) typedef char polmc_check_##NAME[(COND) ? 1 : -1]
#else
#define POLMC_STATIC_CHECK(COND, NAME) _Static_assert(COND, #NAME)
#endif

#endif
