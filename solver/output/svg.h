/* SPDX-License-Identifier: MIT */
/* output/svg.h: the SVG document of preview.svg (output/svg.c), shared by its three pictures:
 * the document and its title, text lines and numbers, the view that maps data to pixels, the
 * merged-square grid of a dense drawing, legend lines and the curve panel. Internal to the
 * output module. Every number is printed without the locale (pixels in tenths, physical values
 * with 4 significant digits), so the same input gives the same bytes. */
#ifndef VELUM_OUTPUT_SVG_H
#define VELUM_OUTPUT_SVG_H

#include <stddef.h>

#include "velum-internal/sbuf.h"
#include "velum/common.h"
#include "velum/preview.h"

#define PV_FILE "preview.svg"
#define PV_MAX_SHAPES 200000        /* polygons or dots drawn one by one; beyond: merged grid */
#define PV_MAX_BYTES (48u << 20)    /* hard cap on the SVG text (never reached with the caps) */
#define PV_MERGE_PX 2.0             /* size of a merged square, pixels */
#define PV_DRAW_PX 560.0            /* widest drawing area, pixels */
#define PV_DRAW_H 400.0             /* tallest drawing area, pixels (the whole fits 800 x 600) */
#define PV_EMPTY_H 60.0             /* height of the drawing area when there is nothing to draw */
#define PV_MIN_WIDTH 460.0          /* narrowest drawing column (the legend needs it), pixels */
#define PV_MAX_WIDTH 800.0          /* widest picture when a title or label asks for more room */
#define PV_TITLE_PX 16.0            /* title font size, pixels */
#define PV_TITLE_MIN_PX 11.0        /* smallest title font before the title is squeezed */
#define PV_EM_BOLD 0.64             /* mean advance of a bold sans-serif character, in em (DejaVu
                                     * Sans Bold measures 0.58-0.62 on lowercase text) */
#define PV_EM 0.60                  /* the same for the regular weight (DejaVu Sans: 0.55) */
#define PV_MARGIN 20.0              /* blank border around everything, pixels */
#define PV_TITLE_H 36.0             /* title band, pixels */
#define PV_TITLE_MAX 160            /* bytes of a title or label kept (cut at a UTF-8 boundary) */
#define PV_LABEL_MAX 40

/* Numbers and text. */
void vl_svg_px(struct vl_sb *b, double v);  /* a pixel coordinate, rounded to 0.1 */
void vl_svg_g(struct vl_sb *b, double v);   /* a physical value, 4 significant digits */
/* Estimated rendered width (pixels) of the first max bytes of s at font size px. */
double vl_svg_text_px(const char *s, size_t max, double px, double em);
const char *vl_svg_title_or(const char *title, const char *fallback);
void vl_svg_text(struct vl_sb *b, const char *s, size_t max); /* user text, escaped, cut */
void vl_svg_label(struct vl_sb *b, const char *s);           /* a run label (a number or text) */

/* The document: opened w x h with its title band, text lines, closed and written to
 * DIR/preview.svg atomically (VL_ENOMEM when the text could not be built). */
void vl_svg_open(struct vl_sb *b, double w, double h, const char *title, const char *fallback);
void vl_svg_text_at(struct vl_sb *b, double x, double y, const char *attrs);
int vl_svg_finish(struct vl_sb *b, const char *dir, const char *what, struct vl_error *err);
/* A legend note: one grey line of 11-px text at (x, y), formatted like printf (integers and
 * strings only: doubles go through vl_svg_g). */
void vl_svg_note(struct vl_sb *b, double x, double y, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* A rectangle x, y, w, h (pixels) with the attributes attrs (may be ""). */
void vl_svg_rect(struct vl_sb *b, double x, double y, double w, double h, const char *attrs);

/* The curve panel of c in the band [top, top + PV_CURVE_H) of a picture w pixels wide. */
#define PV_CURVE_H 230.0 /* height of the curve panel, pixels */
void vl_svg_curve_panel(struct vl_sb *b, const struct vl_preview_curve *c, double top, double w);

/* ---- the view: data (x, y) to pixels, y up, aspect kept ---- */

struct vl_svg_view {
    double xmin, ymax; /* data corner drawn at (ox, oy) */
    double s;          /* pixels per data unit */
    double ox, oy;     /* pixel position of (xmin, ymax) */
    double dw, dh;     /* drawing area in pixels */
    double cw;         /* column width (>= dw, >= PV_MIN_WIDTH); the drawing is centred in it */
    double top;        /* first pixel row of the drawing area */
};

struct vl_svg_bbox {
    double x0, x1, y0, y1;
    int any;
};

void vl_svg_bbox_add(struct vl_svg_bbox *bb, double x, double y);
/* Fits bb, grown by pad on every side, into the drawing area under the title band. */
void vl_svg_view_fit(struct vl_svg_view *v, struct vl_svg_bbox bb, double pad);
/* Widens the column to hold need pixels of text, up to the widest picture. */
void vl_svg_view_widen(struct vl_svg_view *v, double need);
double vl_svg_view_width(const struct vl_svg_view *v);

static inline double vl_svg_vx(const struct vl_svg_view *v, double x)
{
    return v->ox + (x - v->xmin) * v->s;
}

static inline double vl_svg_vy(const struct vl_svg_view *v, double y)
{
    return v->oy + (v->ymax - y) * v->s; /* y up */
}

/* Merged squares of PV_MERGE_PX pixels for a drawing of n shapes too dense to draw one by one. */
int vl_svg_must_merge(const struct vl_svg_view *v, size_t n);
void vl_svg_merge_grid(const struct vl_svg_view *v, size_t *gx, size_t *gy);
size_t vl_svg_merge_bin(const struct vl_svg_view *v, size_t gx, size_t gy, double x, double y);
void vl_svg_merge_rect(struct vl_sb *b, const struct vl_svg_view *v, size_t ix, size_t iy);

#endif
