/* Gauss–Legendre quadrature nodes and weights. */
#ifndef POLMC_GAUSS_H
#define POLMC_GAUSS_H

/* The n-point rule on [-1, 1]: nodes x[i] (decreasing) and weights w[i], by
 * Newton's iteration on P_n from Tricomi's estimate.  Built by each caller
 * into its own arrays (microseconds): a table shared between threads would
 * need a lock, and two runs may set up at once. */
void polmc_gauss_legendre(int n, double *x, double *w);

#endif
