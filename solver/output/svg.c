/* SPDX-License-Identifier: MIT */
/* output/svg.c: the SVG document of preview.svg (output/svg.h): numbers and text printed
 * without the locale, the title band, text lines, the curve panel, the view from data to
 * pixels and the merged-square grid. */

#include "svg.h"

#include "velum/common.h"
#include "velum/files.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A pixel coordinate rounded to 0.1, printed as integer tenths ("-0" never appears). */
void vl_svg_px(struct vl_sb *b, double v)
{
    if (!isfinite(v))
        v = 0.0;
    if (v > 1e9)
        v = 1e9;
    if (v < -1e9)
        v = -1e9;
    long t = lround(v * 10.0);
    const char *sign = t < 0 ? "-" : "";
    long a = t < 0 ? -t : t;
    if (a % 10 == 0)
        vl_sb_printf(b, "%s%ld", a == 0 ? "" : sign, a / 10);
    else
        vl_sb_printf(b, "%s%ld.%ld", sign, a / 10, a % 10);
}

/* A physical value with 4 significant digits (%.4g), with '.' as the decimal mark whatever the
 * locale. Non-finite values print as "n/a". */
void vl_svg_g(struct vl_sb *b, double v)
{
    char tmp[48];
    if (!isfinite(v)) {
        vl_sb_puts(b, "n/a");
        return;
    }
    if (v == 0.0)
        v = 0.0; /* -0 -> 0 */
    snprintf(tmp, sizeof tmp, "%.4g", v);
    for (char *c = tmp; *c != '\0'; c++) {
        if (*c == ',')
            *c = '.';
    }
    vl_sb_puts(b, tmp);
}

/* Length of the valid UTF-8 sequence at s (1..4), or 0 if it is not one. */
static size_t utf8_len(const unsigned char *s, size_t left)
{
    unsigned c = s[0];
    size_t n;
    unsigned min;
    if (c < 0x80)
        return 1;
    if (c >= 0xC2 && c <= 0xDF) {
        n = 2;
        min = 0x80;
    } else if (c >= 0xE0 && c <= 0xEF) {
        n = 3;
        min = 0x800;
    } else if (c >= 0xF0 && c <= 0xF4) {
        n = 4;
        min = 0x10000;
    } else {
        return 0;
    }
    if (n > left)
        return 0;
    unsigned cp = c & (0x7F >> n);
    for (size_t i = 1; i < n; i++) {
        if ((s[i] & 0xC0) != 0x80)
            return 0;
        cp = (cp << 6) | (s[i] & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF) || cp == 0xFFFE ||
        cp == 0xFFFF)
        return 0;
    return n;
}

/* Estimated rendered width in pixels of s (its first max bytes) at font size px: characters x
 * em x px. Deliberately generous (the advances above are upper means), so text sized with it is
 * not cut at the right edge by the viewer's font. */
double vl_svg_text_px(const char *s, size_t max, double px, double em)
{
    if (s == NULL)
        return 0.0;
    const unsigned char *u = (const unsigned char *)s;
    size_t len = strlen(s), i = 0, chars = 0;
    while (i < len && i < max) {
        size_t n = utf8_len(u + i, len - i);
        i += n > 0 ? n : 1;
        chars++;
    }
    if (i < len)
        chars += 3; /* the "..." of a cut title */
    return (double)chars * em * px;
}

const char *vl_svg_title_or(const char *title, const char *fallback)
{
    return (title != NULL && title[0] != '\0') ? title : fallback;
}

/* User text as XML character data or attribute value: & < > " ' escaped, control characters
 * (not allowed in XML 1.0) and invalid UTF-8 bytes replaced by '?', at most max bytes of input
 * kept (cut at a character boundary, then "..." appended). NULL prints nothing. */
void vl_svg_text(struct vl_sb *b, const char *s, size_t max)
{
    if (s == NULL)
        return;
    const unsigned char *u = (const unsigned char *)s;
    size_t len = strlen(s);
    size_t i = 0;
    while (i < len) {
        if (i >= max) {
            vl_sb_puts(b, "...");
            return;
        }
        unsigned c = u[i];
        size_t n = utf8_len(u + i, len - i);
        if (n == 0) {
            vl_sb_puts(b, "?");
            i++;
            continue;
        }
        if (n > 1) {
            if (i + n > max) {
                vl_sb_puts(b, "...");
                return;
            }
            vl_sb_put(b, s + i, n);
            i += n;
            continue;
        }
        if (c == '&')
            vl_sb_puts(b, "&amp;");
        else if (c == '<')
            vl_sb_puts(b, "&lt;");
        else if (c == '>')
            vl_sb_puts(b, "&gt;");
        else if (c == '"')
            vl_sb_puts(b, "&quot;");
        else if (c == '\'')
            vl_sb_puts(b, "&apos;");
        else if (c < 0x20 || c == 0x7F)
            vl_sb_puts(b, c == '\t' || c == '\n' || c == '\r' ? " " : "?");
        else
            vl_sb_put(b, s + i, 1);
        i++;
    }
}

/* A run label: a label that is one number (a study value printed by a JSON encoder, such as
 * 0.0007071100000000005) is shown with 4 significant digits like every physical value; any
 * other label is shown as text. */
void vl_svg_label(struct vl_sb *b, const char *s)
{
    size_t n = s != NULL ? strlen(s) : 0;
    if (n > 0 && n == strspn(s, "0123456789+-.eE")) {
        char *end = NULL;
        double v = strtod(s, &end);
        if (end == s + n && isfinite(v)) {
            vl_svg_g(b, v);
            return;
        }
    }
    vl_svg_text(b, s, PV_LABEL_MAX);
}

/* ---- the document ---------------------------------------------------------------------------- */

/* Opens the document w x h pixels with its title. A title wider than the picture (estimated by
 * vl_svg_text_px) is set in a smaller font, down to PV_TITLE_MIN_PX, and beyond that squeezed to the
 * width with textLength, so it is never cut at the right edge. */
void vl_svg_open(struct vl_sb *b, double w, double h, const char *title, const char *fallback)
{
    const char *t = vl_svg_title_or(title, fallback);
    double avail = w - 2.0 * PV_MARGIN;
    double fs = PV_TITLE_PX;
    double tw = vl_svg_text_px(t, PV_TITLE_MAX, fs, PV_EM_BOLD);
    if (tw > avail)
        fs = fmax(PV_TITLE_MIN_PX, floor(fs * avail / tw));
    int squeeze = vl_svg_text_px(t, PV_TITLE_MAX, fs, PV_EM_BOLD) > avail;
    vl_sb_puts(b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
               "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"");
    vl_svg_px(b, w);
    vl_sb_puts(b, "\" height=\"");
    vl_svg_px(b, h);
    vl_sb_puts(b, "\" viewBox=\"0 0 ");
    vl_svg_px(b, w);
    vl_sb_puts(b, " ");
    vl_svg_px(b, h);
    vl_sb_puts(b, "\" font-family=\"DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif\" "
               "font-size=\"12\">\n<title>");
    vl_svg_text(b, t, PV_TITLE_MAX);
    vl_sb_puts(b, "</title>\n<rect x=\"0\" y=\"0\" width=\"");
    vl_svg_px(b, w);
    vl_sb_puts(b, "\" height=\"");
    vl_svg_px(b, h);
    vl_sb_puts(b, "\" fill=\"#ffffff\"/>\n<text x=\"");
    vl_svg_px(b, PV_MARGIN);
    vl_sb_puts(b, "\" y=\"");
    vl_svg_px(b, PV_MARGIN + 16.0);
    vl_sb_puts(b, "\" font-size=\"");
    vl_svg_px(b, fs);
    vl_sb_puts(b, "\"");
    if (squeeze) {
        vl_sb_puts(b, " textLength=\"");
        vl_svg_px(b, avail);
        vl_sb_puts(b, "\" lengthAdjust=\"spacingAndGlyphs\"");
    }
    vl_sb_puts(b, " font-weight=\"bold\" fill=\"#000000\">");
    vl_svg_text(b, t, PV_TITLE_MAX);
    vl_sb_puts(b, "</text>\n");
}

/* Opens <text x y ...> for a text line; the caller writes the content and "</text>\n". */
void vl_svg_text_at(struct vl_sb *b, double x, double y, const char *attrs)
{
    vl_sb_puts(b, "<text x=\"");
    vl_svg_px(b, x);
    vl_sb_puts(b, "\" y=\"");
    vl_svg_px(b, y);
    vl_sb_puts(b, "\"");
    if (attrs != NULL && attrs[0] != '\0') {
        vl_sb_puts(b, " ");
        vl_sb_puts(b, attrs);
    }
    vl_sb_puts(b, ">");
}

int vl_svg_finish(struct vl_sb *b, const char *dir, const char *what, struct vl_error *err)
{
    vl_sb_puts(b, "</svg>\n");
    if (b->failed)
        return VL_FAIL(err, VL_ENOMEM, "%s preview: out of memory or over %u bytes", what,
                       (unsigned)PV_MAX_BYTES);
    return vl_file_write_atomic(dir, PV_FILE, b->p, b->len, err);
}

/* ---- the curve panel ------------------------------------------------------------------------- */

#define PV_CURVE_LEFT 70.0    /* room for the y labels */
#define PV_CURVE_PLOT_H 150.0 /* height of its plot box */

/* Range of v[i] over the points i whose v[i] and w[i] are both finite into lo, hi (widened when
 * empty or flat); returns how many there are. */
static size_t curve_range(const double *v, const double *w, size_t n, double *lo, double *hi)
{
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(v[i]) || !isfinite(w[i]))
            continue;
        *lo = k ? fmin(*lo, v[i]) : v[i];
        *hi = k ? fmax(*hi, v[i]) : v[i];
        k++;
    }
    if (k == 0) {
        *lo = 0.0;
        *hi = 1.0;
    } else if (!(*hi > *lo)) {
        double d = fabs(*lo) > 0.0 ? 0.5 * fabs(*lo) : 0.5;
        *lo -= d;
        *hi += d;
    }
    return k;
}

/* An axis end's number at (x, y) with the given anchor. */
static void curve_tick(struct vl_sb *b, double x, double y, const char *anchor, double v)
{
    char attrs[64];
    snprintf(attrs, sizeof attrs, "text-anchor=\"%s\" fill=\"#000000\" font-size=\"11\"", anchor);
    vl_svg_text_at(b, x, y, attrs);
    vl_svg_g(b, v);
    vl_sb_puts(b, "</text>\n");
}

/* The panel of curve c in the band [top, top + PV_CURVE_H) of a picture w pixels wide. */
void vl_svg_curve_panel(struct vl_sb *b, const struct vl_preview_curve *c, double top, double w)
{
    const double x0 = PV_MARGIN + PV_CURVE_LEFT, x1 = w - PV_MARGIN - 10.0;
    const double y0 = top + 30.0, y1 = y0 + PV_CURVE_PLOT_H;
    double xl = 0, xh = 0, yl = 0, yh = 0;
    curve_range(c->x, c->y, c->n, &xl, &xh);
    curve_range(c->y, c->x, c->n, &yl, &yh);
    vl_svg_text_at(b, PV_MARGIN, top + 14.0, "font-weight=\"bold\" fill=\"#000000\"");
    vl_svg_text(b, c->title != NULL ? c->title : "", PV_TITLE_MAX);
    vl_sb_puts(b, "</text>\n<rect x=\"");
    vl_svg_px(b, x0);
    vl_sb_puts(b, "\" y=\"");
    vl_svg_px(b, y0);
    vl_sb_puts(b, "\" width=\"");
    vl_svg_px(b, x1 - x0);
    vl_sb_puts(b, "\" height=\"");
    vl_svg_px(b, y1 - y0);
    vl_sb_puts(b, "\" fill=\"none\" stroke=\"#333333\" stroke-width=\"0.8\"/>\n");
    size_t drawn = 0;
    for (size_t i = 0; i < c->n; i++) {
        if (!isfinite(c->x[i]) || !isfinite(c->y[i]))
            continue;
        vl_sb_puts(b, drawn == 0 ? "<path class=\"curve\" d=\"M" : " L");
        vl_svg_px(b, x0 + (c->x[i] - xl) / (xh - xl) * (x1 - x0));
        vl_sb_puts(b, " ");
        vl_svg_px(b, y1 - (c->y[i] - yl) / (yh - yl) * (y1 - y0));
        drawn++;
    }
    if (drawn > 0)
        vl_sb_puts(b, "\" fill=\"none\" stroke=\"#0072B2\" stroke-width=\"1.5\"/>\n");
    curve_tick(b, x0, y1 + 14.0, "start", xl);
    curve_tick(b, x1, y1 + 14.0, "end", xh);
    curve_tick(b, x0 - 4.0, y1, "end", yl);
    curve_tick(b, x0 - 4.0, y0 + 10.0, "end", yh);
    vl_svg_text_at(b, 0.5 * (x0 + x1), y1 + 30.0, "text-anchor=\"middle\" fill=\"#000000\"");
    vl_svg_text(b, c->xlabel != NULL ? c->xlabel : "", PV_LABEL_MAX + 40);
    vl_sb_puts(b, "</text>\n");
    vl_svg_text_at(b, PV_MARGIN, y0 - 6.0, "fill=\"#000000\" font-size=\"11\"");
    vl_svg_text(b, c->ylabel != NULL ? c->ylabel : "", PV_LABEL_MAX + 40);
    vl_sb_puts(b, "</text>\n");
}

/* ---- the view: data (x, y) to pixels, y up, aspect kept ------------------------------------ */

void vl_svg_bbox_add(struct vl_svg_bbox *bb, double x, double y)
{
    if (!bb->any) {
        bb->x0 = bb->x1 = x;
        bb->y0 = bb->y1 = y;
        bb->any = 1;
        return;
    }
    bb->x0 = fmin(bb->x0, x);
    bb->x1 = fmax(bb->x1, x);
    bb->y0 = fmin(bb->y0, y);
    bb->y1 = fmax(bb->y1, y);
}

/* Fits bb, grown by pad on every side, into a drawing area at most PV_DRAW_PX wide and PV_DRAW_H
 * high (same scale on both axes), under the title band and centred in a column at least PV_MIN_WIDTH wide. */
void vl_svg_view_fit(struct vl_svg_view *v, struct vl_svg_bbox bb, double pad)
{
    v->top = PV_MARGIN + PV_TITLE_H;
    if (!bb.any) {
        /* nothing to draw: a low strip that holds the message */
        v->s = 1.0;
        v->dw = PV_DRAW_PX;
        v->dh = PV_EMPTY_H;
        v->xmin = 0.0;
        v->ymax = PV_EMPTY_H;
        v->ox = PV_MARGIN;
        v->oy = v->top;
        v->cw = PV_DRAW_PX;
        return;
    }
    if (!(pad > 0.0) || !isfinite(pad))
        pad = 0.0;
    double wx = bb.x1 - bb.x0, wy = bb.y1 - bb.y0;
    double span = fmax(wx, wy);
    if (!(span > 0.0) || !isfinite(span))
        span = 1.0;
    /* a sheet seen edge-on (one span zero) still gets a visible strip */
    pad = fmax(pad, 0.02 * span);
    bb.x0 -= pad;
    bb.x1 += pad;
    bb.y0 -= pad;
    bb.y1 += pad;
    wx = bb.x1 - bb.x0;
    wy = bb.y1 - bb.y0;
    v->s = fmin(PV_DRAW_PX / wx, PV_DRAW_H / wy);
    v->dw = wx * v->s;
    v->dh = wy * v->s;
    v->xmin = bb.x0;
    v->ymax = bb.y1;
    v->cw = fmax(v->dw, PV_MIN_WIDTH);
    v->ox = PV_MARGIN + 0.5 * (v->cw - v->dw);
    v->oy = v->top;
}

/* Widens the column to hold need pixels of text (a title, a legend line), up to the widest
 * picture, and centres the drawing in it again. */
void vl_svg_view_widen(struct vl_svg_view *v, double need)
{
    double cw = fmin(fmax(v->cw, need), PV_MAX_WIDTH - 2.0 * PV_MARGIN);
    if (cw > v->cw) {
        v->ox += 0.5 * (cw - v->cw);
        v->cw = cw;
    }
}

double vl_svg_view_width(const struct vl_svg_view *v)
{
    return 2.0 * PV_MARGIN + v->cw;
}

/* Shapes are merged onto PV_MERGE_PX squares when there are more than PV_MAX_SHAPES of them, or
 * more than there are such squares in the drawing: then most are under 2 px, drawing them one by
 * one only costs bytes, and whichever is drawn last would win every pixel it shares. */
int vl_svg_must_merge(const struct vl_svg_view *v, size_t n)
{
    return n > PV_MAX_SHAPES || (double)n > v->dw * v->dh / (PV_MERGE_PX * PV_MERGE_PX);
}

/* The merged-square grid over the drawing area: gx x gy squares of PV_MERGE_PX pixels. */
void vl_svg_merge_grid(const struct vl_svg_view *v, size_t *gx, size_t *gy)
{
    *gx = (size_t)ceil(v->dw / PV_MERGE_PX);
    *gy = (size_t)ceil(v->dh / PV_MERGE_PX);
    if (*gx < 1)
        *gx = 1;
    if (*gy < 1)
        *gy = 1;
}

/* Index of the merged square that holds the model point (x, y), clamped to the grid. */
size_t vl_svg_merge_bin(const struct vl_svg_view *v, size_t gx, size_t gy, double x, double y)
{
    double fx = (vl_svg_vx(v, x) - v->ox) / PV_MERGE_PX;
    double fy = (vl_svg_vy(v, y) - v->oy) / PV_MERGE_PX;
    size_t ix = fx <= 0.0 ? 0 : (size_t)fx, iy = fy <= 0.0 ? 0 : (size_t)fy;
    if (ix >= gx)
        ix = gx - 1;
    if (iy >= gy)
        iy = gy - 1;
    return iy * gx + ix;
}

/* One merged square, at column ix and row iy. */
void vl_svg_merge_rect(struct vl_sb *b, const struct vl_svg_view *v, size_t ix, size_t iy)
{
    vl_sb_puts(b, "<rect x=\"");
    vl_svg_px(b, v->ox + (double)ix * PV_MERGE_PX);
    vl_sb_puts(b, "\" y=\"");
    vl_svg_px(b, v->oy + (double)iy * PV_MERGE_PX);
    vl_sb_puts(b, "\" width=\"");
    vl_svg_px(b, PV_MERGE_PX);
    vl_sb_puts(b, "\" height=\"");
    vl_svg_px(b, PV_MERGE_PX);
    vl_sb_puts(b, "\"/>\n");
}

/* ---- legend lines ---------------------------------------------------------------------------- */

void vl_svg_note(struct vl_sb *b, double x, double y, const char *fmt, ...)
{
    va_list ap;
    vl_svg_text_at(b, x, y, "fill=\"#555555\" font-size=\"11\"");
    va_start(ap, fmt);
    vl_sb_vprintf(b, fmt, ap);
    va_end(ap);
    vl_sb_puts(b, "</text>\n");
}

void vl_svg_rect(struct vl_sb *b, double x, double y, double w, double h, const char *attrs)
{
    vl_sb_puts(b, "<rect x=\"");
    vl_svg_px(b, x);
    vl_sb_puts(b, "\" y=\"");
    vl_svg_px(b, y);
    vl_sb_puts(b, "\" width=\"");
    vl_svg_px(b, w);
    vl_sb_puts(b, "\" height=\"");
    vl_svg_px(b, h);
    vl_sb_puts(b, "\"");
    if (attrs[0] != '\0') {
        vl_sb_puts(b, " ");
        vl_sb_puts(b, attrs);
    }
    vl_sb_puts(b, "/>\n");
}
