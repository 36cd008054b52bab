/*
 * The fmi2CallbackLogger every FMU the orchestrator instantiates is given
 * (cosim::fmu::callbacks). It is variadic, which stable Rust cannot define, so it is C:
 * it formats the message and hands it to the Rust side (`cosim_fmu_log`), which escapes
 * it and forwards it to the `log` crate.
 *
 * The format comes from a foreign FMU, so it is never given to printf whole: it is walked
 * here directive by directive, each argument taken with va_arg of the C type the directive
 * names, and each piece formatted by snprintf with a format of one conversion built here
 * from what was read. So `%n` is consumed and writes nothing, `%s` with NULL prints
 * "(null)", an unknown directive stops the formatting with a note (its argument types are
 * unknown, so nothing after it can be read), and the message is cut at MAX_MESSAGE bytes:
 * formatting stops there, so neither a 1 MB format nor a 1 MB `%s` argument is copied
 * beyond the cut. What this cannot check is a pointer that is not NULL but points nowhere,
 * or a directive whose argument the FMU did not pass: that is the FMU's undefined
 * behaviour, and its crash.
 */
#define _POSIX_C_SOURCE 200809L /* strnlen */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <wchar.h>

/* Longest message shown, in bytes (cosim::fmu::callbacks::MAX_MESSAGE). */
#define MAX_MESSAGE (8 * 1024)
/* The text kept: one byte more than is shown, so that the Rust side sees the cut. */
#define LIMIT (MAX_MESSAGE + 1)
/* Longest directive quoted in the note about an unknown one. */
#define MAX_QUOTED 32

/* cosim::fmu::callbacks::cosim_fmu_log: `message` is NULL (the FMU passed a NULL format)
 * or `len` bytes followed by a NUL; `len` > MAX_MESSAGE means it was cut. */
void cosim_fmu_log(const char *instance, unsigned int status, const char *category,
                   const char *message, size_t len);

typedef struct {
    char text[LIMIT + 1]; /* + the NUL snprintf writes */
    size_t len;
} Message;

static int full(const Message *m) { return m->len >= LIMIT; }

static void put(Message *m, const char *s, size_t n) {
    size_t room = LIMIT - m->len;
    if (n > room) n = room;
    memcpy(m->text + m->len, s, n);
    m->len += n;
}

static void pad(Message *m, size_t n) {
    while (n-- > 0 && !full(m)) m->text[m->len++] = ' ';
}

/* One conversion, formatted by snprintf straight into the message (cut at the limit). */
static void put_formatted(Message *m, const char *spec, ...) {
    size_t room = LIMIT - m->len;
    va_list ap;
    va_start(ap, spec);
    int n = vsnprintf(m->text + m->len, room + 1, spec, ap);
    va_end(ap);
    if (n > 0) m->len += (size_t)n < room ? (size_t)n : room;
}

enum Length { NONE, HH, H, L, LL, J, Z, T, BIG_L };

/* A directive as far as it was read. Width and precision are at most MAX_MESSAGE: a
 * larger one gives the same text up to the cut. */
typedef struct {
    char flags[8];
    int left;
    long width;     /* -1: none */
    long precision; /* -1: none */
    enum Length length;
} Directive;

static long bounded(long v) { return v > MAX_MESSAGE ? MAX_MESSAGE : v; }

/* Reads the digits at *f (at most MAX_MESSAGE in value). */
static long digits(const char **f) {
    long v = 0;
    while (**f >= '0' && **f <= '9') {
        v = bounded(v * 10 + (**f - '0'));
        (*f)++;
    }
    return v;
}

/* The snprintf format of directive `d` with length modifier `length` and conversion
 * `conv`; `precision` says whether to keep the precision. */
static void spec_of(char *out, size_t size, const Directive *d, const char *length, char conv,
                    int precision) {
    char width[24] = "", prec[24] = "";
    if (d->width >= 0) snprintf(width, sizeof width, "%ld", d->width);
    if (precision && d->precision >= 0) snprintf(prec, sizeof prec, ".%ld", d->precision);
    snprintf(out, size, "%%%s%s%s%s%s%c", d->flags, d->left ? "-" : "", width, prec, length,
             conv);
}

static intmax_t signed_arg(va_list *ap, enum Length length) {
    switch (length) {
    case HH: return (signed char)va_arg(*ap, int);
    case H: return (short)va_arg(*ap, int);
    case L: return va_arg(*ap, long);
    case LL: case BIG_L: return va_arg(*ap, long long);
    case J: return va_arg(*ap, intmax_t);
    case Z: return (intmax_t)(ptrdiff_t)va_arg(*ap, size_t);
    case T: return va_arg(*ap, ptrdiff_t);
    default: return va_arg(*ap, int);
    }
}

static uintmax_t unsigned_arg(va_list *ap, enum Length length) {
    switch (length) {
    case HH: return (unsigned char)va_arg(*ap, unsigned int);
    case H: return (unsigned short)va_arg(*ap, unsigned int);
    case L: return va_arg(*ap, unsigned long);
    case LL: case BIG_L: return va_arg(*ap, unsigned long long);
    case J: return va_arg(*ap, uintmax_t);
    case Z: return va_arg(*ap, size_t);
    case T: return (uintmax_t)va_arg(*ap, ptrdiff_t);
    default: return va_arg(*ap, unsigned int);
    }
}

/* A text of `n` bytes, padded to the directive's width. */
static void put_padded(Message *m, const Directive *d, const char *s, size_t n) {
    size_t fill = d->width > 0 && (size_t)d->width > n ? (size_t)d->width - n : 0;
    if (!d->left) pad(m, fill);
    put(m, s, n);
    if (d->left) pad(m, fill);
}

/* UTF-8 of a wide character (UTF-32 on the platforms FMI 2.0 names linux64); U+FFFD for
 * what is not a Unicode scalar value. Returns the byte count. */
static size_t utf8(uint32_t c, char out[4]) {
    if (c >= 0xD800 && (c <= 0xDFFF || c > 0x10FFFF)) c = 0xFFFD;
    if (c < 0x80) {
        out[0] = (char)c;
        return 1;
    }
    if (c < 0x800) {
        out[0] = (char)(0xC0 | c >> 6);
        out[1] = (char)(0x80 | (c & 0x3F));
        return 2;
    }
    if (c < 0x10000) {
        out[0] = (char)(0xE0 | c >> 12);
        out[1] = (char)(0x80 | (c >> 6 & 0x3F));
        out[2] = (char)(0x80 | (c & 0x3F));
        return 3;
    }
    out[0] = (char)(0xF0 | c >> 18);
    out[1] = (char)(0x80 | (c >> 12 & 0x3F));
    out[2] = (char)(0x80 | (c >> 6 & 0x3F));
    out[3] = (char)(0x80 | (c & 0x3F));
    return 4;
}

/* `%ls`: the wide string as UTF-8, at most `precision` bytes of whole characters (as
 * printf counts them), padded to the width; read no further than the message can hold. */
static void put_wide(Message *m, const Directive *d, const wchar_t *s) {
    if (!s) {
        put_padded(m, d, "(null)", 6);
        return;
    }
    size_t max = d->precision >= 0 ? (size_t)d->precision : LIMIT;
    if (max > LIMIT) max = LIMIT;
    size_t bytes = 0, chars = 0;
    char u[4];
    for (; s[chars] != 0; chars++) {
        size_t n = utf8((uint32_t)s[chars], u);
        if (bytes + n > max) break;
        bytes += n;
    }
    size_t fill = d->width > 0 && (size_t)d->width > bytes ? (size_t)d->width - bytes : 0;
    if (!d->left) pad(m, fill);
    for (size_t i = 0; i < chars && !full(m); i++) put(m, u, utf8((uint32_t)s[i], u));
    if (d->left) pad(m, fill);
}

/* Formats `f` into `m`, taking the arguments from `ap`. */
static void format_message(Message *m, const char *f, va_list *ap) {
    while (*f && !full(m)) {
        if (*f != '%') {
            m->text[m->len++] = *f++;
            continue;
        }
        const char *start = f++;
        Directive d = {"", 0, -1, -1, NONE};
        size_t nflags = 0;
        for (;; f++) {
            if (*f == '-') {
                d.left = 1;
            } else if (*f && strchr("+ #0'", *f)) {
                if (!memchr(d.flags, *f, nflags) && nflags + 1 < sizeof d.flags)
                    d.flags[nflags++] = *f;
            } else {
                break;
            }
        }
        if (*f == '*') {
            f++;
            long w = va_arg(*ap, int);
            if (w < 0) {
                d.left = 1;
                w = -w;
            }
            d.width = bounded(w);
        } else if (*f >= '0' && *f <= '9') {
            d.width = digits(&f);
        }
        if (*f == '.') {
            f++;
            if (*f == '*') {
                f++;
                long p = va_arg(*ap, int);
                d.precision = p < 0 ? -1 : bounded(p); /* negative: as if omitted */
            } else {
                d.precision = digits(&f);
            }
        }
        if ((f[0] == 'h' || f[0] == 'l') && f[1] == f[0]) {
            d.length = f[0] == 'h' ? HH : LL;
            f += 2;
        } else {
            const char *mods = "hlqjztL";
            const enum Length lengths[] = {H, L, LL, J, Z, T, BIG_L};
            const char *at = *f ? strchr(mods, *f) : NULL;
            if (at) {
                d.length = lengths[at - mods];
                f++;
            }
        }
        char spec[96];
        char conv = *f;
        if (conv) f++;
        switch (conv) {
        case '%':
            put(m, "%", 1);
            break;
        case 'd': case 'i':
            spec_of(spec, sizeof spec, &d, "j", 'd', 1);
            put_formatted(m, spec, signed_arg(ap, d.length));
            break;
        case 'u': case 'o': case 'x': case 'X':
            spec_of(spec, sizeof spec, &d, "j", conv, 1);
            put_formatted(m, spec, unsigned_arg(ap, d.length));
            break;
        case 'c': case 'C':
            if (d.length == L || conv == 'C') {
                char u[4];
                put_padded(m, &d, u, utf8((uint32_t)va_arg(*ap, wint_t), u));
            } else {
                spec_of(spec, sizeof spec, &d, "", 'c', 0);
                put_formatted(m, spec, va_arg(*ap, int));
            }
            break;
        case 's': case 'S':
            if (d.length == L || conv == 'S') {
                put_wide(m, &d, va_arg(*ap, const wchar_t *));
            } else {
                const char *s = va_arg(*ap, const char *);
                if (!s) s = "(null)";
                size_t max = d.precision >= 0 ? (size_t)d.precision : LIMIT;
                put_padded(m, &d, s, strnlen(s, max < LIMIT ? max : LIMIT));
            }
            break;
        case 'p':
            spec_of(spec, sizeof spec, &d, "", 'p', 0);
            put_formatted(m, spec, va_arg(*ap, void *));
            break;
        case 'n':
            (void)va_arg(*ap, void *); /* where printf would write the count: never written */
            break;
        case 'f': case 'F': case 'e': case 'E': case 'g': case 'G': case 'a': case 'A':
            if (d.length == BIG_L) {
                spec_of(spec, sizeof spec, &d, "L", conv, 1);
                put_formatted(m, spec, va_arg(*ap, long double));
            } else {
                spec_of(spec, sizeof spec, &d, "", conv, 1);
                put_formatted(m, spec, va_arg(*ap, double));
            }
            break;
        default: {
            /* not a conversion of C99 (positional arguments "%1$d" included): the types of
             * the arguments after it are unknown, so nothing more can be read */
            size_t n = (size_t)(f - start);
            char note[MAX_QUOTED + 96];
            snprintf(note, sizeof note,
                     " [the rest is not shown: \"%.*s\" is not a printf directive]",
                     (int)(n < MAX_QUOTED ? n : MAX_QUOTED), start);
            put(m, note, strlen(note));
            return;
        }
        }
    }
}

void cosim_fmi2_logger(void *environment, const char *instance, unsigned int status,
                       const char *category, const char *format, ...) {
    (void)environment; /* NULL: the orchestrator gives every FMU a NULL environment */
    if (!format) {
        cosim_fmu_log(instance, status, category, NULL, 0);
        return;
    }
    Message m;
    m.len = 0;
    va_list ap;
    va_start(ap, format);
    format_message(&m, format, &ap);
    va_end(ap);
    m.text[m.len] = '\0';
    cosim_fmu_log(instance, status, category, m.text, m.len);
}
