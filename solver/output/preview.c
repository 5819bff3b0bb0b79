/* SPDX-License-Identifier: MIT */
/* output/preview.c: preview.svg, the one picture a job has to show (velum/preview.h; issue 9).
 *
 * Three kinds (the maps optionally with a curve panel below: a run's load-displacement curve):
 * the membrane state map (cells on the deformed sheet coloured taut / wrinkled /
 * slack with tension segments and area fractions), the peridynamic damage map (one dot per node on
 * a perceptually ordered scale with a colour bar) and the work-precision plot of a study (log-log
 * error against wall time with order-1 and order-2 slope guides).
 *
 * The output is plain SVG 1.1 text with no external resources, written atomically to
 * DIR/preview.svg. It is deterministic (same input, same bytes: no clock, no locale, no hash
 * order), its coordinates are pixels rounded to 0.1 and printed with integer arithmetic, and its
 * size is bounded: beyond PV_MAX_SHAPES cells or nodes (or more than 2-px squares in the drawing)
 * the shapes are merged onto a grid of such squares and the picture says so. Non-finite values are skipped and counted, never printed. */

#include "svg.h"

#include "velum-internal/check.h"
#include "velum/preview.h"
#include "velum/output_extra.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#define PV_MAX_SEGMENTS 10000       /* tension segments; beyond: one per block of cells */
#define PV_SEG_FRACTION 0.9         /* longest segment = this fraction of the typical cell size */
#define PV_LEVELS 64                /* colour levels of the damage scale */

/* ---- membrane state map ---------------------------------------------------------------------- */

static const char *const STATE_NAME[3] = {"taut", "wrinkled", "slack"};
/* Okabe-Ito: sky blue, orange, yellow; an unknown state is drawn grey. */
static const char *const STATE_COLOUR[4] = {"#56B4E9", "#E69F00", "#F0E442", "#999999"};

struct cellgeo {
    double cx, cy, area; /* centroid and (unsigned) area of the deformed polygon, x-y projection */
    int ok;              /* indices in range and corners finite */
};

static int state_slot(int8_t s)
{
    return (s >= 0 && s <= 2) ? s : 3;
}

/* Shoelace area and area centroid of the quadrilateral (vertex mean when it has no area). */
static void quad_geometry(const double *px, const double *py, struct cellgeo *g)
{
    double a2 = 0.0, cx = 0.0, cy = 0.0;
    for (int k = 0; k < 4; k++) {
        int l = (k + 1) % 4;
        double c = px[k] * py[l] - px[l] * py[k];
        a2 += c;
        cx += (px[k] + px[l]) * c;
        cy += (py[k] + py[l]) * c;
    }
    double mx = 0.25 * (px[0] + px[1] + px[2] + px[3]);
    double my = 0.25 * (py[0] + py[1] + py[2] + py[3]);
    double scale = fmax(fabs(px[2] - px[0]) + fabs(py[2] - py[0]),
                        fabs(px[3] - px[1]) + fabs(py[3] - py[1]));
    if (fabs(a2) > 1e-12 * scale * scale && isfinite(a2)) {
        g->cx = cx / (3.0 * a2);
        g->cy = cy / (3.0 * a2);
        /* a self-crossing quad can put its centroid far away: keep the vertex mean then */
        if (fabs(g->cx - mx) > scale || fabs(g->cy - my) > scale) {
            g->cx = mx;
            g->cy = my;
        }
    } else {
        g->cx = mx;
        g->cy = my;
    }
    g->area = isfinite(a2) ? 0.5 * fabs(a2) : 0.0;
}

static void legend_swatch(struct vl_sb *b, double x, double y, const char *colour)
{
    vl_sb_puts(b, "<rect x=\"");
    vl_svg_px(b, x);
    vl_sb_puts(b, "\" y=\"");
    vl_svg_px(b, y - 11.0);
    vl_sb_puts(b, "\" width=\"14\" height=\"14\" fill=\"");
    vl_sb_puts(b, colour);
    vl_sb_puts(b, "\" stroke=\"#333333\" stroke-width=\"0.5\"/>\n");
}

/* The segment of cell m: its unit direction and its relative length T/Tmax, or 0 if none. */
static int cell_segment(const struct vl_preview_membrane *p, const struct cellgeo *g, size_t m,
                        double tmax, double *ux, double *uy, double *rel)
{
    if (!g[m].ok || p->dir == NULL || p->tension == NULL || !(tmax > 0.0))
        return 0;
    if (p->state[m] != 0 && p->state[m] != 1)
        return 0;
    double t = p->tension[m];
    double dx = p->dir[2 * m], dy = p->dir[2 * m + 1];
    if (!isfinite(t) || !(t > 0.0) || !isfinite(dx) || !isfinite(dy))
        return 0;
    double n = hypot(dx, dy);
    if (!(n > 0.0) || !isfinite(n))
        return 0;
    *ux = dx / n;
    *uy = dy / n;
    *rel = t / tmax;
    return 1;
}

static void segment_path(struct vl_sb *b, const char *id, const char *colour, double width)
{
    vl_sb_puts(b, "<path id=\"");
    vl_sb_puts(b, id);
    vl_sb_puts(b, "\" fill=\"none\" stroke=\"");
    vl_sb_puts(b, colour);
    vl_sb_puts(b, "\" stroke-linecap=\"round\" stroke-width=\"");
    vl_svg_px(b, width);
    vl_sb_puts(b, "\" d=\"");
}

static void segment_add(struct vl_sb *b, const struct vl_svg_view *v, double cx, double cy, double ux,
                        double uy, double len)
{
    double hx = 0.5 * len * ux, hy = 0.5 * len * uy;
    vl_sb_puts(b, "M");
    vl_svg_px(b, vl_svg_vx(v, cx - hx));
    vl_sb_puts(b, " ");
    vl_svg_px(b, vl_svg_vy(v, cy - hy));
    vl_sb_puts(b, "L");
    vl_svg_px(b, vl_svg_vx(v, cx + hx));
    vl_sb_puts(b, " ");
    vl_svg_px(b, vl_svg_vy(v, cy + hy));
}

int vl_preview_membrane_write(const char *dir, const struct vl_preview_membrane *p,
                              struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_sb b = {.max = PV_MAX_BYTES};
    struct cellgeo *g = NULL;
    int32_t *bin_cell = NULL;
    double *bin_d2 = NULL;
    double *bin_area = NULL;

    if (p == NULL)
        FAIL(err, VL_EINTERNAL, "membrane preview: no input");
    if (p->n_cells > 0 && (p->cells == NULL || p->state == NULL))
        FAIL(err, VL_EINTERNAL, "membrane preview: %zu cells but no cells or state array",
             p->n_cells);
    if (p->n_nodes > 0 && p->x == NULL)
        FAIL(err, VL_EINTERNAL, "membrane preview: %zu nodes but no positions", p->n_nodes);
    size_t nc = p->n_cells;
    g = vl_calloc(nc > 0 ? nc : 1, sizeof *g);
    if (g == NULL)
        FAIL(err, VL_ENOMEM, "membrane preview: no memory for %zu cells", nc);

    /* geometry of every cell on the deformed sheet */
    struct vl_svg_bbox bb = {0};
    size_t n_ok = 0, n_bad = 0;
    double area_state[4] = {0}, area_total = 0.0;
    size_t count_state[4] = {0};
    for (size_t m = 0; m < nc; m++) {
        double px[4], py[4];
        int ok = 1;
        for (int k = 0; k < 4 && ok; k++) {
            int32_t i = p->cells[4 * m + k];
            if (i < 0 || (size_t)i >= p->n_nodes) {
                ok = 0;
                break;
            }
            px[k] = p->x[3 * (size_t)i];
            py[k] = p->x[3 * (size_t)i + 1];
            if (!isfinite(px[k]) || !isfinite(py[k]))
                ok = 0;
        }
        if (!ok) {
            n_bad++;
            continue;
        }
        quad_geometry(px, py, &g[m]);
        g[m].ok = 1;
        n_ok++;
        for (int k = 0; k < 4; k++)
            vl_svg_bbox_add(&bb, px[k], py[k]);
        int sl = state_slot(p->state[m]);
        area_state[sl] += g[m].area;
        count_state[sl]++;
        area_total += g[m].area;
    }

    /* typical cell size h: the side of a square of the mean cell area */
    double h = n_ok > 0 ? sqrt(area_total / (double)n_ok) : 0.0;
    if (!(h > 0.0) && bb.any)
        h = hypot(bb.x1 - bb.x0, bb.y1 - bb.y0) / sqrt((double)(n_ok > 0 ? n_ok : 1));
    struct vl_svg_view v;
    vl_svg_view_fit(&v, bb, 0.5 * h);
    double hpx = h * v.s;

    /* the largest tension among the cells that get a segment */
    double tmax = 0.0;
    size_t n_tension_bad = 0;
    if (p->tension != NULL && p->dir != NULL) {
        for (size_t m = 0; m < nc; m++) {
            if (!g[m].ok || (p->state[m] != 0 && p->state[m] != 1))
                continue;
            double t = p->tension[m];
            if (!isfinite(t) || !isfinite(p->dir[2 * m]) || !isfinite(p->dir[2 * m + 1])) {
                n_tension_bad++;
                continue;
            }
            if (t > tmax)
                tmax = t;
        }
    }

    int merged = vl_svg_must_merge(&v, n_ok);
    double legend_lines = 4.0 + (n_bad > 0) + (n_tension_bad > 0) + merged + 1.0;
    double legend_top = v.top + v.dh + 14.0;
    double height = legend_top + 18.0 * legend_lines + PV_MARGIN;
    const double curve_top = height - PV_MARGIN + 10.0;
    if (p->curve != NULL)
        height += PV_CURVE_H;
    vl_svg_view_widen(&v, vl_svg_text_px(vl_svg_title_or(p->title, "Velum membrane state"), PV_TITLE_MAX, PV_TITLE_PX,
                           PV_EM_BOLD));
    double width = vl_svg_view_width(&v);
    vl_svg_open(&b, width, height, p->title, "Velum membrane state");

    /* the cells: one polygon each, grouped by state; or merged squares beyond PV_MAX_SHAPES */
    size_t gx = 0, gy = 0;
    if (!merged) {
        double sw = hpx > 8.0 ? 0.6 : 0.35;
        for (int sl = 0; sl < 4; sl++) {
            if (count_state[sl] == 0)
                continue;
            vl_sb_printf(&b, "<g id=\"cells-%s\" fill=\"%s\" stroke=\"%s\" stroke-width=\"",
                      sl < 3 ? STATE_NAME[sl] : "other", STATE_COLOUR[sl],
                      hpx > 8.0 ? "#ffffff" : STATE_COLOUR[sl]);
            vl_svg_px(&b, sw);
            vl_sb_puts(&b, "\" stroke-linejoin=\"round\">\n");
            for (size_t m = 0; m < nc; m++) {
                if (!g[m].ok || state_slot(p->state[m]) != sl)
                    continue;
                vl_sb_puts(&b, "<polygon points=\"");
                for (int k = 0; k < 4; k++) {
                    size_t i = (size_t)p->cells[4 * m + k];
                    if (k > 0)
                        vl_sb_puts(&b, " ");
                    vl_svg_px(&b, vl_svg_vx(&v, p->x[3 * i]));
                    vl_sb_puts(&b, ",");
                    vl_svg_px(&b, vl_svg_vy(&v, p->x[3 * i + 1]));
                }
                vl_sb_puts(&b, "\"/>\n");
            }
            vl_sb_puts(&b, "</g>\n");
        }
    } else {
        /* squares of PV_MERGE_PX pixels, each the colour of the state with most area in it */
        vl_svg_merge_grid(&v, &gx, &gy);
        bin_area = vl_calloc(gx * gy * 4, sizeof *bin_area);
        if (bin_area == NULL)
            FAIL(err, VL_ENOMEM, "membrane preview: no memory for a %zu x %zu grid", gx, gy);
        for (size_t m = 0; m < nc; m++) {
            if (!g[m].ok)
                continue;
            size_t k = vl_svg_merge_bin(&v, gx, gy, g[m].cx, g[m].cy);
            /* cells of no area still count a little so that they are drawn */
            bin_area[4 * k + (size_t)state_slot(p->state[m])] += g[m].area + 1e-300;
        }
        for (int sl = 0; sl < 4; sl++) {
            vl_sb_printf(&b, "<g id=\"merged-%s\" fill=\"%s\" stroke=\"none\" "
                          "shape-rendering=\"crispEdges\">\n",
                      sl < 3 ? STATE_NAME[sl] : "other", STATE_COLOUR[sl]);
            for (size_t iy = 0; iy < gy; iy++) {
                for (size_t ix = 0; ix < gx; ix++) {
                    const double *a = bin_area + 4 * (iy * gx + ix);
                    int best = 0;
                    for (int k = 1; k < 4; k++) {
                        if (a[k] > a[best])
                            best = k;
                    }
                    if (best != sl || !(a[best] > 0.0))
                        continue;
                    vl_svg_merge_rect(&b, &v, ix, iy);
                }
            }
            vl_sb_puts(&b, "</g>\n");
        }
    }

    /* tension segments: every cell, or the cell nearest the centre of each block of cells */
    size_t n_seg_cells = 0;
    for (size_t m = 0; m < nc; m++) {
        double ux, uy, rel;
        n_seg_cells += (size_t)cell_segment(p, g, m, tmax, &ux, &uy, &rel);
    }
    size_t n_seg_drawn = 0;
    if (n_seg_cells > 0) {
        double block = hpx; /* pixels a segment stands for */
        size_t bx = 0, by = 0;
        if (n_seg_cells > PV_MAX_SEGMENTS) {
            block = fmax(hpx, sqrt(v.dw * v.dh / (double)PV_MAX_SEGMENTS));
            bx = (size_t)ceil(v.dw / block);
            by = (size_t)ceil(v.dh / block);
            if (bx < 1)
                bx = 1;
            if (by < 1)
                by = 1;
            bin_cell = vl_malloc_array(bx * by, sizeof *bin_cell);
            bin_d2 = vl_malloc_array(bx * by, sizeof *bin_d2);
            if (bin_cell == NULL || bin_d2 == NULL)
                FAIL(err, VL_ENOMEM, "membrane preview: no memory for segment blocks");
            for (size_t k = 0; k < bx * by; k++) {
                bin_cell[k] = -1;
                bin_d2[k] = 0.0;
            }
            for (size_t m = 0; m < nc; m++) {
                double ux, uy, rel;
                if (!cell_segment(p, g, m, tmax, &ux, &uy, &rel))
                    continue;
                double fx = (vl_svg_vx(&v, g[m].cx) - v.ox) / block;
                double fy = (vl_svg_vy(&v, g[m].cy) - v.oy) / block;
                size_t ix = fx <= 0.0 ? 0 : (size_t)fx, iy = fy <= 0.0 ? 0 : (size_t)fy;
                if (ix >= bx)
                    ix = bx - 1;
                if (iy >= by)
                    iy = by - 1;
                double ex = fx - ((double)ix + 0.5), ey = fy - ((double)iy + 0.5);
                double d2 = ex * ex + ey * ey;
                size_t k = iy * bx + ix;
                if (bin_cell[k] < 0 || d2 < bin_d2[k]) {
                    bin_cell[k] = (int32_t)m;
                    bin_d2[k] = d2;
                }
            }
        }
        double width_px = fmin(1.6, fmax(0.5, 0.1 * block));
        for (int st = 0; st < 2; st++) {
            segment_path(&b, st == 0 ? "tension-taut" : "tension-wrinkled",
                         st == 0 ? "#000000" : "#5A2D00", width_px);
            for (size_t m = 0; m < nc; m++) {
                double ux, uy, rel;
                if (p->state[m] != st || !cell_segment(p, g, m, tmax, &ux, &uy, &rel))
                    continue;
                if (bin_cell != NULL) {
                    double fx = (vl_svg_vx(&v, g[m].cx) - v.ox) / block;
                    double fy = (vl_svg_vy(&v, g[m].cy) - v.oy) / block;
                    size_t ix = fx <= 0.0 ? 0 : (size_t)fx, iy = fy <= 0.0 ? 0 : (size_t)fy;
                    if (ix >= bx)
                        ix = bx - 1;
                    if (iy >= by)
                        iy = by - 1;
                    if (bin_cell[iy * bx + ix] != (int32_t)m)
                        continue;
                }
                /* length in data units: fraction of the block, scaled by T / Tmax */
                segment_add(&b, &v, g[m].cx, g[m].cy, ux, uy,
                            PV_SEG_FRACTION * (block / v.s) * rel);
                n_seg_drawn++;
            }
            vl_sb_puts(&b, "\"/>\n");
        }
    }

    /* legend: swatches with area fractions, the segment key, notes */
    double lx = PV_MARGIN, ly = legend_top + 12.0;
    int by_count = !(area_total > 0.0);
    double denom = by_count ? (double)n_ok : area_total;
    for (int sl = 0; sl < 3; sl++) {
        double x = lx + 150.0 * sl;
        legend_swatch(&b, x, ly, STATE_COLOUR[sl]);
        vl_svg_text_at(&b, x + 20.0, ly, "fill=\"#000000\"");
        vl_sb_puts(&b, STATE_NAME[sl]);
        vl_sb_puts(&b, " ");
        if (denom > 0.0) {
            double f = 100.0 * (by_count ? (double)count_state[sl] : area_state[sl]) / denom;
            long tenths = lround(f * 10.0);
            vl_sb_printf(&b, "%ld.%ld %%", tenths / 10, tenths % 10);
        } else {
            vl_sb_puts(&b, "&#8211;");
        }
        vl_sb_puts(&b, "</text>\n");
    }
    ly += 20.0;
    vl_svg_text_at(&b, lx, ly, "fill=\"#000000\"");
    if (n_ok == 0) {
        vl_sb_puts(&b, "no cells to draw");
    } else {
        vl_sb_printf(&b, "%zu cells; %s of the deformed area", n_ok,
                  by_count ? "fractions by cell count (no area)" : "fractions");
        if (count_state[3] > 0)
            vl_sb_printf(&b, "; %zu cells of unknown state (grey)", count_state[3]);
    }
    vl_sb_puts(&b, "</text>\n");
    ly += 18.0;
    if (n_seg_drawn > 0) {
        vl_sb_puts(&b, "<path d=\"M");
        vl_svg_px(&b, lx);
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, ly - 4.0);
        vl_sb_puts(&b, "h16\" stroke=\"#000000\" stroke-width=\"1.6\"/>\n");
        vl_svg_text_at(&b, lx + 22.0, ly, "fill=\"#000000\"");
        vl_sb_puts(&b, "major tension T, length &#8733; T / T_max, T_max = ");
        vl_svg_g(&b, tmax);
        vl_sb_puts(&b, " N/m</text>\n");
        ly += 18.0;
        vl_sb_puts(&b, "<path d=\"M");
        vl_svg_px(&b, lx);
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, ly - 4.0);
        vl_sb_puts(&b, "h16\" stroke=\"#5A2D00\" stroke-width=\"1.6\"/>\n");
        vl_svg_text_at(&b, lx + 22.0, ly, "fill=\"#000000\"");
        vl_sb_puts(&b, "in wrinkled cells: the wrinkle (tension-ray) direction</text>\n");
    } else {
        vl_svg_text_at(&b, lx, ly, "fill=\"#000000\"");
        vl_sb_puts(&b, p->tension == NULL || p->dir == NULL ? "no tension data"
                                                          : "no tension: no segments drawn");
        vl_sb_puts(&b, "</text>\n");
        ly += 18.0;
        vl_svg_text_at(&b, lx, ly, "fill=\"#000000\"");
        vl_sb_puts(&b, "</text>\n");
    }
    ly += 18.0;
    vl_svg_text_at(&b, lx, ly, "fill=\"#555555\" font-size=\"11\"");
    if (n_seg_drawn > 0 && n_seg_drawn < n_seg_cells)
        vl_sb_printf(&b, "segments shown for %zu of %zu tensioned cells (one per block)",
                  n_seg_drawn, n_seg_cells);
    else
        vl_sb_puts(&b, "seen from +z, x to the right, y up");
    vl_sb_puts(&b, "</text>\n");
    if (merged) {
        ly += 18.0;
        vl_svg_text_at(&b, lx, ly, "fill=\"#555555\" font-size=\"11\"");
        vl_sb_printf(&b, "%zu cells merged onto %zu x %zu squares (state with most area)", n_ok,
                  gx, gy);
        vl_sb_puts(&b, "</text>\n");
    }
    if (n_bad > 0) {
        ly += 18.0;
        vl_svg_text_at(&b, lx, ly, "fill=\"#555555\" font-size=\"11\"");
        vl_sb_printf(&b, "%zu cells skipped (node index out of range or position not finite)",
                  n_bad);
        vl_sb_puts(&b, "</text>\n");
    }
    if (n_tension_bad > 0) {
        ly += 18.0;
        vl_svg_text_at(&b, lx, ly, "fill=\"#555555\" font-size=\"11\"");
        vl_sb_printf(&b, "%zu cells without a segment (tension or direction not finite)",
                  n_tension_bad);
        vl_sb_puts(&b, "</text>\n");
    }
    if (p->curve != NULL)
        vl_svg_curve_panel(&b, p->curve, curve_top, width);
    CHECK(vl_svg_finish(&b, dir, "membrane", err));
cleanup:
    free(bin_area);
    free(bin_d2);
    free(bin_cell);
    free(g);
    free(b.p);
    return rc;
}

/* ---- damage map ------------------------------------------------------------------------------ */

/* viridis (matplotlib) at 0, 0.1, ..., 1: perceptually ordered, colour-blind safe */
static const unsigned char VIRIDIS[11][3] = {
    {0x44, 0x01, 0x54}, {0x48, 0x24, 0x75}, {0x41, 0x44, 0x87}, {0x35, 0x5f, 0x8d},
    {0x2a, 0x78, 0x8e}, {0x21, 0x91, 0x8c}, {0x22, 0xa8, 0x84}, {0x44, 0xbf, 0x70},
    {0x7a, 0xd1, 0x51}, {0xbd, 0xdf, 0x26}, {0xfd, 0xe7, 0x25}};

static void viridis_hex(double t, char out[8])
{
    if (!(t > 0.0))
        t = 0.0;
    if (t > 1.0)
        t = 1.0;
    double f = t * 10.0;
    int k = (int)floor(f);
    if (k > 9)
        k = 9;
    double w = f - k;
    int c[3];
    for (int j = 0; j < 3; j++)
        c[j] = (int)lround((1.0 - w) * VIRIDIS[k][j] + w * VIRIDIS[k + 1][j]);
    snprintf(out, 8, "#%02X%02X%02X", c[0] & 0xFF, c[1] & 0xFF, c[2] & 0xFF);
}

int vl_preview_damage_write(const char *dir, const struct vl_preview_damage *p,
                            struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_sb b = {.max = PV_MAX_BYTES};
    double *val = NULL;
    int *level = NULL;
    size_t *order = NULL;
    double *bin = NULL;

    if (p == NULL)
        FAIL(err, VL_EINTERNAL, "damage preview: no input");
    size_t n = p->n_nodes;
    if (n > 0 && (p->x == NULL || (p->damage == NULL && p->u == NULL)))
        FAIL(err, VL_EINTERNAL, "damage preview: %zu nodes but no positions or values", n);
    int by_u = p->damage == NULL;
    val = vl_malloc_array(n > 0 ? n : 1, sizeof *val);
    level = vl_malloc_array(n > 0 ? n : 1, sizeof *level);
    order = vl_malloc_array(n > 0 ? n : 1, sizeof *order);
    if (val == NULL || level == NULL || order == NULL)
        FAIL(err, VL_ENOMEM, "damage preview: no memory for %zu nodes", n);

    /* the value of every drawable node; level -1 marks a skipped node */
    struct vl_svg_bbox bb = {0};
    size_t n_ok = 0, n_bad = 0;
    double vmax = 0.0, dmax = 0.0;
    for (size_t i = 0; i < n; i++) {
        double x = p->x[3 * i], y = p->x[3 * i + 1];
        double vv;
        if (by_u)
            vv = sqrt(p->u[3 * i] * p->u[3 * i] + p->u[3 * i + 1] * p->u[3 * i + 1] +
                      p->u[3 * i + 2] * p->u[3 * i + 2]);
        else
            vv = p->damage[i];
        level[i] = -1;
        if (!isfinite(x) || !isfinite(y) || !isfinite(vv)) {
            n_bad++;
            continue;
        }
        if (!by_u)
            vv = fmin(1.0, fmax(0.0, vv));
        val[i] = vv;
        level[i] = 0;
        vmax = fmax(vmax, vv);
        n_ok++;
        vl_svg_bbox_add(&bb, x, y);
    }
    double scale_max = by_u ? vmax : 1.0;
    for (size_t i = 0; i < n; i++) {
        if (level[i] < 0)
            continue;
        double t = scale_max > 0.0 ? val[i] / scale_max : 0.0;
        int l = (int)floor(t * (PV_LEVELS - 1) + 0.5);
        level[i] = l < 0 ? 0 : (l >= PV_LEVELS ? PV_LEVELS - 1 : l);
        dmax = fmax(dmax, val[i]);
    }

    double sp = p->spacing;
    if (!(sp > 0.0) || !isfinite(sp)) {
        sp = 0.0;
        if (bb.any && n_ok > 1) {
            double a = (bb.x1 - bb.x0) * (bb.y1 - bb.y0);
            sp = a > 0.0 ? sqrt(a / (double)n_ok)
                         : hypot(bb.x1 - bb.x0, bb.y1 - bb.y0) / (double)(n_ok - 1);
        }
    }
    struct vl_svg_view v;
    vl_svg_view_fit(&v, bb, sp);
    double rpx = fmax(0.6, 0.5 * sp * v.s);
    if (bb.any && !(bb.x1 > bb.x0) && !(bb.y1 > bb.y0))
        rpx = fmax(rpx, 4.0); /* every node at one point */

    int merged = vl_svg_must_merge(&v, n_ok);
    double bar_top = v.top + v.dh + 18.0;
    double height = bar_top + 58.0 + 18.0 * (1.0 + merged + (n_bad > 0)) + PV_MARGIN;
    const double curve_top = height - PV_MARGIN + 10.0;
    if (p->curve != NULL)
        height += PV_CURVE_H;
    /* room for the title and for the colour bar's name right of the bar */
    const char *bar_name = by_u ? "|displacement| (m)" : "damage (0 intact, 1 all bonds broken)";
    double bar_x = PV_MARGIN + 10.0, bar_w = 300.0, bar_h = 14.0;
    vl_svg_view_widen(&v, vl_svg_text_px(vl_svg_title_or(p->title, "Velum damage"), PV_TITLE_MAX, PV_TITLE_PX,
                           PV_EM_BOLD));
    vl_svg_view_widen(&v, bar_x - PV_MARGIN + bar_w + 14.0 + vl_svg_text_px(bar_name, 64, 12.0, PV_EM));
    vl_svg_open(&b, vl_svg_view_width(&v), height, p->title, "Velum damage");

    /* counting sort by level (stable): low values first, so damaged nodes are drawn on top */
    size_t count[PV_LEVELS + 1] = {0};
    for (size_t i = 0; i < n; i++) {
        if (level[i] >= 0)
            count[level[i] + 1]++;
    }
    for (int l = 0; l < PV_LEVELS; l++)
        count[l + 1] += count[l];
    size_t start[PV_LEVELS + 1];
    memcpy(start, count, sizeof start);
    for (size_t i = 0; i < n; i++) {
        if (level[i] >= 0)
            order[start[level[i]]++] = i;
    }

    size_t gx = 0, gy = 0;
    if (!merged) {
        for (int l = 0; l < PV_LEVELS; l++) {
            if (count[l + 1] == count[l])
                continue;
            char hex[8];
            viridis_hex((double)l / (PV_LEVELS - 1), hex);
            vl_sb_printf(&b, "<g fill=\"%s\">\n", hex);
            for (size_t k = count[l]; k < count[l + 1]; k++) {
                size_t i = order[k];
                vl_sb_puts(&b, "<circle cx=\"");
                vl_svg_px(&b, vl_svg_vx(&v, p->x[3 * i]));
                vl_sb_puts(&b, "\" cy=\"");
                vl_svg_px(&b, vl_svg_vy(&v, p->x[3 * i + 1]));
                vl_sb_puts(&b, "\" r=\"");
                vl_svg_px(&b, rpx);
                vl_sb_puts(&b, "\"/>\n");
            }
            vl_sb_puts(&b, "</g>\n");
        }
    } else {
        /* squares of PV_MERGE_PX pixels showing the largest value in them (a crack stays seen) */
        vl_svg_merge_grid(&v, &gx, &gy);
        bin = vl_malloc_array(gx * gy, sizeof *bin);
        if (bin == NULL)
            FAIL(err, VL_ENOMEM, "damage preview: no memory for a %zu x %zu grid", gx, gy);
        for (size_t k = 0; k < gx * gy; k++)
            bin[k] = -1.0;
        for (size_t i = 0; i < n; i++) {
            if (level[i] < 0)
                continue;
            size_t k = vl_svg_merge_bin(&v, gx, gy, p->x[3 * i], p->x[3 * i + 1]);
            bin[k] = fmax(bin[k], (double)level[i]);
        }
        /* crisp edges: anti-aliased squares that meet at fractional pixels leave light seams */
        vl_sb_puts(&b, "<g shape-rendering=\"crispEdges\">\n");
        for (int l = 0; l < PV_LEVELS; l++) {
            int opened = 0;
            for (size_t k = 0; k < gx * gy; k++) {
                if ((int)bin[k] != l || bin[k] < 0.0)
                    continue;
                if (!opened) {
                    char hex[8];
                    viridis_hex((double)l / (PV_LEVELS - 1), hex);
                    vl_sb_printf(&b, "<g fill=\"%s\">\n", hex);
                    opened = 1;
                }
                vl_svg_merge_rect(&b, &v, k % gx, k / gx);
            }
            if (opened)
                vl_sb_puts(&b, "</g>\n");
        }
        vl_sb_puts(&b, "</g>\n");
    }

    /* colour bar: 64 steps (the levels the dots use), ticks, name */
    vl_sb_puts(&b, "<g id=\"colour-bar\" stroke=\"none\">\n");
    for (int l = 0; l < PV_LEVELS; l++) {
        char hex[8];
        viridis_hex((double)l / (PV_LEVELS - 1), hex);
        vl_sb_puts(&b, "<rect x=\"");
        vl_svg_px(&b, bar_x + bar_w * l / PV_LEVELS);
        vl_sb_puts(&b, "\" y=\"");
        vl_svg_px(&b, bar_top);
        vl_sb_puts(&b, "\" width=\"");
        vl_svg_px(&b, bar_w / PV_LEVELS + 0.3);
        vl_sb_puts(&b, "\" height=\"");
        vl_svg_px(&b, bar_h);
        vl_sb_printf(&b, "\" fill=\"%s\"/>\n", hex);
    }
    vl_sb_puts(&b, "</g>\n<rect x=\"");
    vl_svg_px(&b, bar_x);
    vl_sb_puts(&b, "\" y=\"");
    vl_svg_px(&b, bar_top);
    vl_sb_puts(&b, "\" width=\"");
    vl_svg_px(&b, bar_w);
    vl_sb_puts(&b, "\" height=\"");
    vl_svg_px(&b, bar_h);
    vl_sb_puts(&b, "\" fill=\"none\" stroke=\"#333333\" stroke-width=\"0.6\"/>\n");
    int nt = by_u ? 3 : 5;
    for (int k = 0; k < nt; k++) {
        double f = (double)k / (nt - 1);
        double x = bar_x + bar_w * f;
        vl_sb_puts(&b, "<path d=\"M");
        vl_svg_px(&b, x);
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, bar_top + bar_h);
        vl_sb_puts(&b, "v4\" stroke=\"#333333\" stroke-width=\"0.8\"/>\n");
        vl_svg_text_at(&b, x, bar_top + bar_h + 16.0, "text-anchor=\"middle\" fill=\"#000000\"");
        vl_svg_g(&b, f * (by_u ? vmax : 1.0));
        vl_sb_puts(&b, "</text>\n");
    }
    vl_svg_text_at(&b, bar_x + bar_w + 14.0, bar_top + 11.0, "fill=\"#000000\"");
    vl_sb_puts(&b, bar_name);
    vl_sb_puts(&b, "</text>\n");
    double ly = bar_top + bar_h + 38.0;
    vl_svg_text_at(&b, PV_MARGIN, ly, "fill=\"#000000\"");
    if (n_ok == 0) {
        vl_sb_puts(&b, "no nodes to draw");
    } else {
        vl_sb_printf(&b, "%zu nodes at their current positions; largest %s ", n_ok,
                  by_u ? "|u|" : "damage");
        vl_svg_g(&b, dmax);
    }
    vl_sb_puts(&b, "</text>\n");
    if (merged) {
        ly += 18.0;
        vl_svg_text_at(&b, PV_MARGIN, ly, "fill=\"#555555\" font-size=\"11\"");
        vl_sb_printf(&b, "%zu nodes merged onto %zu x %zu squares (largest value in each)", n_ok,
                  gx, gy);
        vl_sb_puts(&b, "</text>\n");
    }
    if (n_bad > 0) {
        ly += 18.0;
        vl_svg_text_at(&b, PV_MARGIN, ly, "fill=\"#555555\" font-size=\"11\"");
        vl_sb_printf(&b, "%zu nodes skipped (position or value not finite)", n_bad);
        vl_sb_puts(&b, "</text>\n");
    }
    if (p->curve != NULL)
        vl_svg_curve_panel(&b, p->curve, curve_top, vl_svg_view_width(&v));
    CHECK(vl_svg_finish(&b, dir, "damage", err));
cleanup:
    free(bin);
    free(order);
    free(level);
    free(val);
    free(b.p);
    return rc;
}

/* ---- work-precision plot --------------------------------------------------------------------- */

#define ST_W 720.0
#define ST_H 540.0
#define ST_X0 90.0  /* plot box, pixels */
#define ST_X1 520.0
#define ST_Y0 60.0
#define ST_Y1 420.0

struct logaxis {
    int lo, hi; /* decades of the axis ends */
};

static struct logaxis log_axis(double vmin, double vmax, int any)
{
    struct logaxis a;
    if (!any) {
        a.lo = -2;
        a.hi = 0;
        return a;
    }
    /* a tenth of a decade of room before a decade line, so points do not sit on the frame */
    a.lo = (int)floor(log10(vmin) - 0.1);
    a.hi = (int)ceil(log10(vmax) + 0.1);
    if (a.hi <= a.lo)
        a.hi = a.lo + 1;
    return a;
}

static double st_px(const struct logaxis *a, double lv)
{
    return ST_X0 + (lv - a->lo) / (double)(a->hi - a->lo) * (ST_X1 - ST_X0);
}

static double st_py(const struct logaxis *a, double lv)
{
    return ST_Y1 - (lv - a->lo) / (double)(a->hi - a->lo) * (ST_Y1 - ST_Y0);
}

/* "10" with a superscript exponent, U+2212 for the minus sign. */
static void decade_label(struct vl_sb *b, int e)
{
    vl_sb_puts(b, "10<tspan dy=\"-6\" font-size=\"9\">");
    if (e < 0)
        vl_sb_printf(b, "&#8722;%d", -e);
    else
        vl_sb_printf(b, "%d", e);
    vl_sb_puts(b, "</tspan>");
}

/* Clips the log-log line ly = y0 + k (lx - x0) to the plot box; returns 0 if it misses it. */
static int clip_guide(const struct logaxis *ax, const struct logaxis *ay, double x0, double y0,
                      double k, double out[4])
{
    double xa = ax->lo, xb = ax->hi;
    double ya = y0 + k * (xa - x0), yb = y0 + k * (xb - x0);
    /* k < 0: y falls with x; clip at the top (ylo side when x is small) and the bottom */
    if (ya > ay->hi) {
        xa = x0 + (ay->hi - y0) / k;
        ya = ay->hi;
    }
    if (yb < ay->lo) {
        xb = x0 + (ay->lo - y0) / k;
        yb = ay->lo;
    }
    if (!(xb > xa) || ya < ay->lo || yb > ay->hi)
        return 0;
    out[0] = xa;
    out[1] = ya;
    out[2] = xb;
    out[3] = yb;
    return 1;
}

int vl_preview_study_write(const char *dir, const struct vl_preview_study *p,
                           struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_sb b = {.max = PV_MAX_BYTES};

    if (p == NULL)
        FAIL(err, VL_EINTERNAL, "study preview: no input");
    if (p->n > 0 && (p->wall == NULL || p->error == NULL))
        FAIL(err, VL_EINTERNAL, "study preview: %zu rows but no wall or error array", p->n);

    size_t n_ok = 0;
    double wmin = 0, wmax = 0, emin = 0, emax = 0;
    size_t anchor = 0;
    for (size_t i = 0; i < p->n; i++) {
        double w = p->wall[i], e = p->error[i];
        if (!(w > 0.0) || !(e > 0.0) || !isfinite(w) || !isfinite(e))
            continue;
        if (n_ok == 0 || w < wmin) {
            anchor = i; /* the quickest (coarsest) run anchors the slope guides */
        }
        wmin = n_ok ? fmin(wmin, w) : w;
        wmax = n_ok ? fmax(wmax, w) : w;
        emin = n_ok ? fmin(emin, e) : e;
        emax = n_ok ? fmax(emax, e) : e;
        n_ok++;
    }
    struct logaxis ax = log_axis(wmin, wmax, n_ok > 0);
    struct logaxis ay = log_axis(emin, emax, n_ok > 0);
    if (n_ok == 0)
        ax.lo = -1, ax.hi = 2;

    vl_svg_open(&b, ST_W, ST_H, p->title, "Velum study: work-precision");

    /* grid, frame, ticks and labels */
    int ndx = ax.hi - ax.lo, ndy = ay.hi - ay.lo;
    int stepx = (ndx + 7) / 8, stepy = (ndy + 7) / 8; /* at most about 8 labels */
    vl_sb_puts(&b, "<g id=\"grid\" stroke=\"#dddddd\" stroke-width=\"0.6\" fill=\"none\">\n");
    for (int e = ax.lo; e <= ax.hi; e++) {
        double x = st_px(&ax, e);
        vl_sb_puts(&b, "<path d=\"M");
        vl_svg_px(&b, x);
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, ST_Y0);
        vl_sb_puts(&b, "V");
        vl_svg_px(&b, ST_Y1);
        vl_sb_puts(&b, "\"/>\n");
    }
    for (int e = ay.lo; e <= ay.hi; e++) {
        double y = st_py(&ay, e);
        vl_sb_puts(&b, "<path d=\"M");
        vl_svg_px(&b, ST_X0);
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, y);
        vl_sb_puts(&b, "H");
        vl_svg_px(&b, ST_X1);
        vl_sb_puts(&b, "\"/>\n");
    }
    vl_sb_puts(&b, "</g>\n<g id=\"ticks\" stroke=\"#000000\" stroke-width=\"0.8\" fill=\"none\">\n");
    for (int e = ax.lo; e <= ax.hi; e++) {
        for (int m = 1; m <= 9; m++) {
            if (e == ax.hi && m > 1)
                break;
            if (m > 1 && ndx > 6)
                break;
            double x = st_px(&ax, e + log10((double)m));
            vl_sb_puts(&b, "<path d=\"M");
            vl_svg_px(&b, x);
            vl_sb_puts(&b, " ");
            vl_svg_px(&b, ST_Y1);
            vl_sb_printf(&b, "v%d\"/>\n", m == 1 ? 6 : 3);
        }
    }
    for (int e = ay.lo; e <= ay.hi; e++) {
        for (int m = 1; m <= 9; m++) {
            if (e == ay.hi && m > 1)
                break;
            if (m > 1 && ndy > 6)
                break;
            double y = st_py(&ay, e + log10((double)m));
            vl_sb_puts(&b, "<path d=\"M");
            vl_svg_px(&b, ST_X0);
            vl_sb_puts(&b, " ");
            vl_svg_px(&b, y);
            vl_sb_printf(&b, "h%d\"/>\n", m == 1 ? -6 : -3);
        }
    }
    vl_sb_puts(&b, "</g>\n<rect x=\"");
    vl_svg_px(&b, ST_X0);
    vl_sb_puts(&b, "\" y=\"");
    vl_svg_px(&b, ST_Y0);
    vl_sb_puts(&b, "\" width=\"");
    vl_svg_px(&b, ST_X1 - ST_X0);
    vl_sb_puts(&b, "\" height=\"");
    vl_svg_px(&b, ST_Y1 - ST_Y0);
    vl_sb_puts(&b, "\" fill=\"none\" stroke=\"#000000\" stroke-width=\"1\"/>\n");
    for (int e = ax.lo; e <= ax.hi; e++) {
        if ((e - ax.lo) % stepx != 0)
            continue;
        vl_svg_text_at(&b, st_px(&ax, e), ST_Y1 + 22.0, "text-anchor=\"middle\" fill=\"#000000\"");
        decade_label(&b, e);
        vl_sb_puts(&b, "</text>\n");
    }
    for (int e = ay.lo; e <= ay.hi; e++) {
        if ((e - ay.lo) % stepy != 0)
            continue;
        vl_svg_text_at(&b, ST_X0 - 10.0, st_py(&ay, e) + 4.0, "text-anchor=\"end\" fill=\"#000000\"");
        decade_label(&b, e);
        vl_sb_puts(&b, "</text>\n");
    }
    vl_svg_text_at(&b, 0.5 * (ST_X0 + ST_X1), ST_Y1 + 46.0,
            "text-anchor=\"middle\" font-size=\"13\" fill=\"#000000\"");
    vl_sb_puts(&b, "wall time (s)</text>\n");
    vl_sb_puts(&b, "<text x=\"0\" y=\"0\" transform=\"translate(");
    vl_svg_px(&b, ST_X0 - 58.0);
    vl_sb_puts(&b, " ");
    vl_svg_px(&b, 0.5 * (ST_Y0 + ST_Y1));
    vl_sb_puts(&b, ") rotate(-90)\" text-anchor=\"middle\" font-size=\"13\" fill=\"#000000\">"
                "relative error</text>\n");

    /* slope guides through the quickest run: error ~ w^(-1/2) (order 1), w^(-1) (order 2) */
    static const char *const GUIDE_COLOUR[2] = {"#D55E00", "#009E73"};
    static const char *const GUIDE_DASH[2] = {"7 4", "2 3"};
    vl_sb_puts(&b, "<g id=\"slope-guides\" fill=\"none\" stroke-width=\"1.4\">\n");
    for (int o = 0; o < 2 && n_ok > 0; o++) {
        double seg[4];
        double k = -0.5 * (o + 1);
        if (!clip_guide(&ax, &ay, log10(p->wall[anchor]), log10(p->error[anchor]), k, seg))
            continue;
        vl_sb_printf(&b, "<path stroke=\"%s\" stroke-dasharray=\"%s\" d=\"M", GUIDE_COLOUR[o],
                  GUIDE_DASH[o]);
        vl_svg_px(&b, st_px(&ax, seg[0]));
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, st_py(&ay, seg[1]));
        vl_sb_puts(&b, "L");
        vl_svg_px(&b, st_px(&ax, seg[2]));
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, st_py(&ay, seg[3]));
        vl_sb_puts(&b, "\"/>\n");
    }
    vl_sb_puts(&b, "</g>\n");

    /* the rows: polyline in the given order, points, labels */
    if (n_ok > 1) {
        vl_sb_puts(&b, "<polyline fill=\"none\" stroke=\"#0072B2\" stroke-width=\"1.6\" points=\"");
        int first = 1;
        for (size_t i = 0; i < p->n; i++) {
            double w = p->wall[i], e = p->error[i];
            if (!(w > 0.0) || !(e > 0.0) || !isfinite(w) || !isfinite(e))
                continue;
            if (!first)
                vl_sb_puts(&b, " ");
            first = 0;
            vl_svg_px(&b, st_px(&ax, log10(w)));
            vl_sb_puts(&b, ",");
            vl_svg_px(&b, st_py(&ay, log10(e)));
        }
        vl_sb_puts(&b, "\"/>\n");
    }
    vl_sb_puts(&b, "<g id=\"rows\" fill=\"#0072B2\" stroke=\"#ffffff\" stroke-width=\"1\">\n");
    for (size_t i = 0; i < p->n; i++) {
        double w = p->wall[i], e = p->error[i];
        if (!(w > 0.0) || !(e > 0.0) || !isfinite(w) || !isfinite(e))
            continue;
        vl_sb_puts(&b, "<circle cx=\"");
        vl_svg_px(&b, st_px(&ax, log10(w)));
        vl_sb_puts(&b, "\" cy=\"");
        vl_svg_px(&b, st_py(&ay, log10(e)));
        vl_sb_puts(&b, "\" r=\"4.5\"/>\n");
    }
    vl_sb_puts(&b, "</g>\n<g id=\"labels\" font-size=\"10\" fill=\"#333333\">\n");
    for (size_t i = 0; i < p->n && p->labels != NULL; i++) {
        double w = p->wall[i], e = p->error[i];
        if (!(w > 0.0) || !(e > 0.0) || !isfinite(w) || !isfinite(e) || p->labels[i] == NULL)
            continue;
        vl_svg_text_at(&b, st_px(&ax, log10(w)) + 7.0, st_py(&ay, log10(e)) - 7.0, NULL);
        vl_svg_label(&b, p->labels[i]);
        vl_sb_puts(&b, "</text>\n");
    }
    vl_sb_puts(&b, "</g>\n");

    /* legend at the right of the box */
    double lx = ST_X1 + 16.0, ly = ST_Y0 + 14.0;
    vl_sb_puts(&b, "<path d=\"M");
    vl_svg_px(&b, lx);
    vl_sb_puts(&b, " ");
    vl_svg_px(&b, ly - 4.0);
    vl_sb_puts(&b, "h24\" stroke=\"#0072B2\" stroke-width=\"1.6\"/>\n<circle cx=\"");
    vl_svg_px(&b, lx + 12.0);
    vl_sb_puts(&b, "\" cy=\"");
    vl_svg_px(&b, ly - 4.0);
    vl_sb_puts(&b, "\" r=\"4.5\" fill=\"#0072B2\" stroke=\"#ffffff\" stroke-width=\"1\"/>\n");
    vl_svg_text_at(&b, lx + 30.0, ly, "fill=\"#000000\"");
    vl_sb_puts(&b, "runs");
    if (p->parameter != NULL && p->parameter[0] != '\0') {
        vl_sb_puts(&b, " (");
        vl_svg_text(&b, p->parameter, PV_LABEL_MAX);
        vl_sb_puts(&b, ")");
    }
    vl_sb_puts(&b, "</text>\n");
    for (int o = 0; o < 2; o++) {
        ly += 20.0;
        vl_sb_printf(&b, "<path d=\"M");
        vl_svg_px(&b, lx);
        vl_sb_puts(&b, " ");
        vl_svg_px(&b, ly - 4.0);
        vl_sb_printf(&b, "h24\" fill=\"none\" stroke=\"%s\" stroke-dasharray=\"%s\" "
                      "stroke-width=\"1.4\"/>\n",
                  GUIDE_COLOUR[o], GUIDE_DASH[o]);
        vl_svg_text_at(&b, lx + 30.0, ly, "fill=\"#000000\"");
        vl_sb_puts(&b, o == 0 ? "order 1: slope &#8722;1/2" : "order 2: slope &#8722;1");
        vl_sb_puts(&b, "</text>\n");
    }
    if (n_ok < p->n) {
        ly += 20.0;
        vl_svg_text_at(&b, lx, ly, "fill=\"#555555\" font-size=\"11\"");
        vl_sb_printf(&b, "%zu of %zu rows not drawn", p->n - n_ok, p->n);
        vl_sb_puts(&b, "</text>\n");
        vl_svg_text_at(&b, lx, ly + 14.0, "fill=\"#555555\" font-size=\"11\"");
        vl_sb_puts(&b, "(error or time not &gt; 0)</text>\n");
    }
    if (n_ok == 0) {
        vl_svg_text_at(&b, 0.5 * (ST_X0 + ST_X1), 0.5 * (ST_Y0 + ST_Y1),
                "text-anchor=\"middle\" fill=\"#555555\"");
        vl_sb_puts(&b, "no rows with positive error and wall time</text>\n");
    }

    /* caption: what the guides mean */
    vl_svg_text_at(&b, PV_MARGIN, ST_H - 34.0, "font-size=\"11\" fill=\"#333333\"");
    vl_sb_puts(&b, "Slope guides through the quickest run: error &#8733; w<tspan dy=\"-5\" "
                "font-size=\"8\">&#8722;1/2</tspan><tspan dy=\"5\"> (order 1) and </tspan>w"
                "<tspan dy=\"-5\" font-size=\"8\">&#8722;1</tspan><tspan dy=\"5\"> (order 2) "
                "in wall time w.</tspan></text>\n");
    vl_svg_text_at(&b, PV_MARGIN, ST_H - 18.0, "font-size=\"11\" fill=\"#333333\"");
    vl_sb_puts(&b, "For a 2-D problem whose cost grows linearly with the number of unknowns N "
                "&#8733; h<tspan dy=\"-5\" font-size=\"8\">&#8722;2</tspan><tspan dy=\"5\">, "
                "error &#8733; h</tspan><tspan dy=\"-5\" font-size=\"8\">p</tspan><tspan "
                "dy=\"5\"> &#8733; w</tspan><tspan dy=\"-5\" font-size=\"8\">&#8722;p/2"
                "</tspan><tspan dy=\"5\">.</tspan></text>\n");
    CHECK(vl_svg_finish(&b, dir, "study", err));
cleanup:
    free(b.p);
    return rc;
}
