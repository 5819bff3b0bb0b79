/* SPDX-License-Identifier: MIT */
/* peri/bending_pair4.h: four bond pairs at once, for bending.c, which includes it once per
 * instruction set with PAIR4 naming the function, PAIR4_ATTR its target attribute and VSQRT4
 * the lane-wise square root. The operations and their order are those of pair_geometry, grad_a
 * and grad_b (bending.c), so each lane is the scalar result bit for bit: no fused multiply-add,
 * and square root and division are correctly rounded in every instruction set. Lane q is the
 * pair with ends pj[q], pk[q] around the centre at yi; it writes F_i to s1[q][0..2], -F_j to
 * s1[q][3..5] and -F_k to s2[q][3..5] (centre_pairs); with PAIR4_D2 defined also |d|^2 to
 * s2[q][0] (a slot that no gather reads: the energy's sweep), summed as vl_peri_bend_energy
 * sums it. */
PAIR4_ATTR static void PAIR4(const double *const pj[4], const double *yi,
                             const double *const pk[4], const double kp[4], const double kq[4],
                             double *const s1[4], double *const s2[4])
{
    v4d a[3], bv[3], au[3], bu[3], d[3];
    for (int c = 0; c < 3; c++) {
        const v4d yj = {pj[0][c], pj[1][c], pj[2][c], pj[3][c]};
        const v4d yk = {pk[0][c], pk[1][c], pk[2][c], pk[3][c]};
        a[c] = yj - yi[c];
        bv[c] = yi[c] - yk;
    }
    const v4d one = {1.0, 1.0, 1.0, 1.0};
    const v4d ia = one / VSQRT4(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const v4d ib = one / VSQRT4(bv[0] * bv[0] + bv[1] * bv[1] + bv[2] * bv[2]);
    for (int c = 0; c < 3; c++) {
        au[c] = a[c] * ia;
        bu[c] = bv[c] * ib;
        d[c] = au[c] - bu[c];
    }
#ifdef PAIR4_D2
    const v4d dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    for (int q = 0; q < 4; q++)
        s2[q][0] = dd[q];
#endif
    const v4d da = d[0] * au[0] + d[1] * au[1] + d[2] * au[2];
    const v4d db = d[0] * bu[0] + d[1] * bu[1] + d[2] * bu[2];
    const v4d vp = {kp[0], kp[1], kp[2], kp[3]};
    const v4d vq = {kq[0], kq[1], kq[2], kq[3]};
    for (int c = 0; c < 3; c++) {
        const v4d ga = (d[c] - da * au[c]) * ia;
        const v4d gb = (d[c] - db * bu[c]) * ib;
        const v4d fi = vp * (ga + gb), fj = vp * ga, fk = vq * gb;
        for (int q = 0; q < 4; q++) {
            s1[q][c] = fi[q];
            s1[q][3 + c] = fj[q];
            s2[q][3 + c] = fk[q];
        }
    }
}
