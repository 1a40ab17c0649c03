/*
 * The .ptd model-file loader, built on the public API only (docs/model-format.md).
 *
 * One logical line = one component.  The text is cut into tokens with their 1-based line and
 * column; a line is then split into items (positional values and key=value pairs, a value being a
 * word, a call `name(...)` or a list `[...]`), the items are bound to the parameter table of the
 * component, and each value is converted and handed to the matching ptd_add_* call.
 * Every failure is reported as "origin:line:col: message"; nothing recurses, every buffer is
 * bounded, and the half-built model is destroyed on any error.
 */
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ptdyn.h"
#include "parser.h"

#define NAME_MAX_LEN 63          /* longest accepted name */
#define NUMBER_MAX_LEN 63        /* longest accepted number token */
#define MAX_ITEMS 64             /* items (arguments) on one line */
#define MAX_NEST 4               /* [ ] nesting on one line */
#define MAX_CALL_NEST (PTD_SIGNAL_MAX_DEPTH + 2) /* ( ) nesting: signal combinations, then table() or a leaf */
#define MAX_LINE_TOKENS 4000000L /* tokens on one logical line */
#define MAX_FILE_BYTES (256L * 1024L * 1024L)
#define MAX_SCRATCH 600          /* arrays allocated for one line (two per table, one per combination) */
#define ERR_SIZE 768

enum { T_WORD, T_EQ, T_LP, T_RP, T_LB, T_RB, T_COMMA, T_COLON, T_END };

typedef struct tok {
    int kind;
    long off;    /* byte offset in the text */
    long len;
    long line;
    long col;
} tok;

enum { NM_BODY = 1, NM_ELEMENT, NM_INPUT };

typedef struct item {
    long key;    /* token index of the key, or -1 for a positional value */
    long v0;     /* value tokens [v0, v1) */
    long v1;
} item;

/* parameter types */
enum { A_NAME, A_BODY, A_BODY_G, A_NUM, A_INT, A_SIGNAL, A_MU, A_LIST, A_MATRIX, A_CMODE, A_OMODE, A_DIR, A_WORD };
#define F_POS 1   /* may be given positionally (in table order) */
#define F_REQ 2   /* required */

typedef struct param {
    const char *key;
    int type;
    int flags;
} param;

typedef struct parser {
    const char *s;
    long n;
    long pos, line, col;       /* cursor */
    const char *origin;
    tok *t;                    /* tokens of the current logical line, terminated by T_END */
    long nt, cap;
    item it[MAX_ITEMS];
    int nit;
    int bound[MAX_ITEMS];      /* item index bound to each parameter, or -1 */
    void *scratch[MAX_SCRATCH];
    int nscratch;
    char err[ERR_SIZE];
    ptd_status status;
    ptd_model_def def;
    ptd_model *m;
    int options_closed;        /* a component has been seen: numerical options no longer allowed */
    unsigned given;            /* numerical options given in the file (PTD_KEEP_* bits) */
    const ptd_model_def *caller_def;
    ptd_load_extra *extra;
    ptd_load_extra local_extra;
} parser;

/* ------------------------------------------------------------------ messages */

/* Copy at most size-1 bytes of a token's text, ending long ones in "...". */
static void tok_text(const parser *p, const tok *t, char *buf, int size)
{
    long i, n = t->len;
    if (t->kind == T_END) {
        strcpy(buf, "end of line");
        return;
    }
    if (n > size - 1) n = size - 4;
    for (i = 0; i < n; i++) {
        unsigned char c = (unsigned char)p->s[t->off + i];
        buf[i] = (c >= 32 && c < 127) ? (char)c : '?';
    }
    if (n < t->len) {
        buf[i++] = '.';
        buf[i++] = '.';
        buf[i++] = '.';
    }
    buf[i] = '\0';
}

/* Bounded formatter: %s (each argument cut to 200 bytes), %d, %ld, %g, %c, %%. */
static void vformat(char *out, int size, const char *fmt, va_list ap)
{
    int j = 0;
    char num[64];
    const char *s;
    while (*fmt && j < size - 1) {
        if (*fmt != '%') {
            out[j++] = *fmt++;
            continue;
        }
        fmt++;
        s = num;
        num[0] = '\0';
        if (*fmt == 's') {
            s = va_arg(ap, const char *);
            if (s == NULL) s = "(null)";
        } else if (*fmt == 'd') {
            sprintf(num, "%d", va_arg(ap, int));
        } else if (*fmt == 'l' && fmt[1] == 'd') {
            fmt++;
            sprintf(num, "%ld", va_arg(ap, long));
        } else if (*fmt == 'g') {
            sprintf(num, "%.6g", va_arg(ap, double));
        } else if (*fmt == 'c') {
            num[0] = (char)va_arg(ap, int);
            num[1] = '\0';
        } else if (*fmt == '%') {
            strcpy(num, "%");
        } else {
            break;
        }
        if (*fmt) fmt++;
        {
            int k = 0;
            while (s[k] && k < 200 && j < size - 1) out[j++] = s[k++];
        }
    }
    out[j] = '\0';
}

static void set_error_at(parser *p, ptd_status status, long line, long col, const char *fmt, ...)
{
    char body[ERR_SIZE];
    char origin[128];
    va_list ap;
    int i;
    if (p->status != PTD_OK) return; /* keep the first error */
    va_start(ap, fmt);
    vformat(body, (int)sizeof body, fmt, ap);
    va_end(ap);
    for (i = 0; p->origin[i] && i < (int)sizeof origin - 1; i++) origin[i] = p->origin[i];
    origin[i] = '\0';
    sprintf(p->err, "%s:%ld:%ld: ", origin, line, col);
    i = (int)strlen(p->err);
    strncpy(p->err + i, body, (size_t)(ERR_SIZE - 1 - i));
    p->err[ERR_SIZE - 1] = '\0';
    p->status = status;
}

#define ERR_TOK(p, k) (p)->t[k].line, (p)->t[k].col

/* A core call failed: prefix its message with the position of the line. */
static int core_fail(parser *p, ptd_status st, long k)
{
    const char *msg = p->m ? ptd_model_last_error(p->m) : NULL;
    if (msg == NULL || msg[0] == '\0') msg = ptd_status_string(st);
    set_error_at(p, st, ERR_TOK(p, k), "%s", msg);
    return -1;
}

/* ------------------------------------------------------------------ tokens */

static int is_word_char(int c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
           c == '-' || c == '+';
}

static int push_tok(parser *p, int kind, long off, long len, long line, long col)
{
    if (kind != T_END && p->nt >= MAX_LINE_TOKENS) {
        set_error_at(p, PTD_ERR_PARSE, line, col, "line too long (more than %ld tokens)", MAX_LINE_TOKENS);
        return -1;
    }
    if (p->nt + 1 >= p->cap) {
        /* room for MAX_LINE_TOKENS tokens and the end token (the doubling used to stop at 2^21) */
        long ncap = p->cap ? p->cap * 2 : 256;
        tok *nt;
        if (ncap > MAX_LINE_TOKENS + 2) ncap = MAX_LINE_TOKENS + 2;
        nt = (tok *)realloc(p->t, (size_t)ncap * sizeof(tok));
        if (nt == NULL) {
            set_error_at(p, PTD_ERR_NOMEM, line, col, "out of memory");
            return -1;
        }
        p->t = nt;
        p->cap = ncap;
    }
    p->t[p->nt].kind = kind;
    p->t[p->nt].off = off;
    p->t[p->nt].len = len;
    p->t[p->nt].line = line;
    p->t[p->nt].col = col;
    p->nt++;
    return 0;
}

/* Read the next logical line into p->t.  Returns 1 if a line was read, 0 at end of text, -1 on error. */
static int read_line(parser *p)
{
    p->nt = 0;
    if (p->pos >= p->n) return 0;
    while (p->pos < p->n) {
        unsigned char c = (unsigned char)p->s[p->pos];
        long start = p->pos, col = p->col;
        if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
            p->pos++;
            p->col++;
        } else if (c == '\n') {
            p->pos++;
            p->line++;
            p->col = 1;
            break;
        } else if (c == '#') {
            while (p->pos < p->n && p->s[p->pos] != '\n') {
                p->pos++;
                p->col++;
            }
        } else if (c == '\\') {
            /* continuation: only blanks and a comment may follow on this physical line */
            long q = p->pos + 1;
            while (q < p->n && (p->s[q] == ' ' || p->s[q] == '\t' || p->s[q] == '\r')) q++;
            if (q < p->n && p->s[q] == '#')
                while (q < p->n && p->s[q] != '\n') q++;
            if (q < p->n && p->s[q] != '\n') {
                set_error_at(p, PTD_ERR_PARSE, p->line, col, "stray '\\' (a line continuation must end the line)");
                return -1;
            }
            p->pos = q < p->n ? q + 1 : q;
            p->line++;
            p->col = 1;
        } else if (is_word_char(c)) {
            while (p->pos < p->n && is_word_char((unsigned char)p->s[p->pos])) {
                p->pos++;
                p->col++;
            }
            if (push_tok(p, T_WORD, start, p->pos - start, p->line, col) != 0) return -1;
        } else {
            int kind;
            switch (c) {
            case '=': kind = T_EQ; break;
            case '(': kind = T_LP; break;
            case ')': kind = T_RP; break;
            case '[': kind = T_LB; break;
            case ']': kind = T_RB; break;
            case ',': kind = T_COMMA; break;
            case ':': kind = T_COLON; break;
            default:
                if (c >= 32 && c < 127) {
                    set_error_at(p, PTD_ERR_PARSE, p->line, col, "unexpected character '%c'", (int)c);
                } else {
                    char hex[8];
                    sprintf(hex, "\\x%02X", (unsigned)c);
                    set_error_at(p, PTD_ERR_PARSE, p->line, col, "unexpected character '%s'", hex);
                }
                return -1;
            }
            p->pos++;
            p->col++;
            if (push_tok(p, kind, start, 1, p->line, col) != 0) return -1;
        }
    }
    /* the end token sits where the line ended (after the last token) */
    {
        long line = p->nt ? p->t[p->nt - 1].line : p->line;
        long col = p->nt ? p->t[p->nt - 1].col + p->t[p->nt - 1].len : 1;
        if (push_tok(p, T_END, p->pos, 0, line, col) != 0) return -1;
    }
    return 1;
}

static int tok_is(const parser *p, long k, const char *word)
{
    size_t n = strlen(word);
    return p->t[k].kind == T_WORD && (size_t)p->t[k].len == n && memcmp(p->s + p->t[k].off, word, n) == 0;
}

static const char *kind_name(int kind)
{
    switch (kind) {
    case T_EQ: return "'='";
    case T_LP: return "'('";
    case T_RP: return "')'";
    case T_LB: return "'['";
    case T_RB: return "']'";
    case T_COMMA: return "','";
    case T_COLON: return "':'";
    case T_END: return "end of line";
    default: return "word";
    }
}

/* Error "expected X, found Y" at token k. */
static int expected(parser *p, long k, const char *what)
{
    char buf[80];
    if (p->t[k].kind == T_WORD) {
        tok_text(p, &p->t[k], buf, 40);
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "expected %s, found '%s'", what, buf);
    } else {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "expected %s, found %s", what, kind_name(p->t[k].kind));
    }
    return -1;
}

/* ------------------------------------------------------------------ items */

/* Index of the token closing the bracket at k (same line), or -1 with an error. No recursion. */
static long match_bracket(parser *p, long k)
{
    int stack[MAX_NEST + MAX_CALL_NEST];
    long where[MAX_NEST + MAX_CALL_NEST];
    int depth = 0, lists = 0, calls = 0;
    long i;
    for (i = k; p->t[i].kind != T_END; i++) {
        int kind = p->t[i].kind;
        if (kind == T_LP || kind == T_LB) {
            if (kind == T_LB ? lists == MAX_NEST : calls == MAX_CALL_NEST) {
                if (kind == T_LB)
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "brackets nested too deeply (more than %d levels)",
                                 MAX_NEST);
                else
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i),
                                 "parentheses nested too deeply (more than %d levels: signal combinations nest at most %d deep)",
                                 MAX_CALL_NEST, (int)PTD_SIGNAL_MAX_DEPTH);
                return -1;
            }
            if (kind == T_LB) lists++;
            else calls++;
            stack[depth] = kind == T_LP ? T_RP : T_RB;
            where[depth] = i;
            depth++;
        } else if (kind == T_RP || kind == T_RB) {
            if (depth == 0) return expected(p, i, "a value");
            if (stack[depth - 1] != kind) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "%s does not match %s at column %ld",
                             kind_name(kind), kind_name(stack[depth - 1] == T_RP ? T_LP : T_LB),
                             p->t[where[depth - 1]].col);
                return -1;
            }
            depth--;
            if (kind == T_RB) lists--;
            else calls--;
            if (depth == 0) return i;
        }
    }
    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, where[depth - 1]),
                 "unterminated %s: missing %s before the end of the line (continue long lines with '\\')",
                 kind_name(stack[depth - 1] == T_RP ? T_LP : T_LB), kind_name(stack[depth - 1]));
    return -1;
}

/* Split tokens 1.. of the line into items. */
static int split_items(parser *p)
{
    long i = 1;
    p->nit = 0;
    while (p->t[i].kind != T_END) {
        long key = -1, v0, v1;
        if (p->t[i].kind == T_WORD && p->t[i + 1].kind == T_EQ) {
            key = i;
            i += 2;
            if (p->t[i].kind == T_END) {
                char buf[48];
                tok_text(p, &p->t[key], buf, 40);
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "missing value after '%s='", buf);
                return -1;
            }
        }
        v0 = i;
        if (p->t[i].kind == T_WORD) {
            if (p->t[i + 1].kind == T_LP) {
                long close = match_bracket(p, i + 1);
                if (close < 0) return -1;
                v1 = close + 1;
            } else {
                v1 = i + 1;
            }
        } else if (p->t[i].kind == T_LB) {
            long close = match_bracket(p, i);
            if (close < 0) return -1;
            v1 = close + 1;
        } else {
            return expected(p, i, key >= 0 ? "a value" : "an argument");
        }
        if (p->nit == MAX_ITEMS) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, key >= 0 ? key : v0), "too many arguments (more than %d)",
                         MAX_ITEMS);
            return -1;
        }
        p->it[p->nit].key = key;
        p->it[p->nit].v0 = v0;
        p->it[p->nit].v1 = v1;
        p->nit++;
        i = v1;
    }
    return 0;
}

/* First token of item j (its key if any). */
static long item_tok(const parser *p, int j)
{
    return p->it[j].key >= 0 ? p->it[j].key : p->it[j].v0;
}

/* Bind items to a parameter table; fills p->bound[0..np). */
static int bind(parser *p, const char *comp, const param *ps, int np)
{
    int j, k, next_pos = 0;
    char buf[64];
    for (k = 0; k < np; k++) p->bound[k] = -1;
    for (j = 0; j < p->nit; j++) {
        if (p->it[j].key < 0) {
            while (next_pos < np && (!(ps[next_pos].flags & F_POS) || p->bound[next_pos] >= 0)) next_pos++;
            if (next_pos >= np) {
                long v = p->it[j].v0;
                if (p->t[v].kind == T_WORD && p->it[j].v1 == v + 1) {
                    tok_text(p, &p->t[v], buf, 40);
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, v),
                                 "unexpected argument '%s' for %s (expected key=value)", buf, comp);
                } else {
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, v), "unexpected argument for %s (expected key=value)",
                                 comp);
                }
                return -1;
            }
            p->bound[next_pos++] = j;
        } else {
            long kt = p->it[j].key;
            for (k = 0; k < np; k++)
                if (tok_is(p, kt, ps[k].key)) break;
            tok_text(p, &p->t[kt], buf, 40);
            if (k == np) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kt), "unknown key '%s' for %s", buf, comp);
                return -1;
            }
            if (p->bound[k] >= 0) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kt), "'%s' given twice", buf);
                return -1;
            }
            p->bound[k] = j;
        }
    }
    for (k = 0; k < np; k++) {
        if ((ps[k].flags & F_REQ) && p->bound[k] < 0) {
            if (ps[k].type == A_NAME) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0), "%s: missing name", comp);
            } else if (ps[k].flags & F_POS) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0), "%s: missing %s", comp, ps[k].key);
            } else {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0), "%s: missing required key '%s'", comp,
                             ps[k].key);
            }
            return -1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------ values */

static void *scratch_bytes(parser *p, size_t bytes, long k)
{
    void *ptr;
    if (p->nscratch == MAX_SCRATCH) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "too many tables on one line");
        return NULL;
    }
    ptr = malloc(bytes > 0 ? bytes : 1);
    if (ptr == NULL) {
        set_error_at(p, PTD_ERR_NOMEM, ERR_TOK(p, k), "out of memory");
        return NULL;
    }
    p->scratch[p->nscratch++] = ptr;
    return ptr;
}

static void *scratch_alloc(parser *p, long count, long k)
{
    return scratch_bytes(p, (size_t)(count > 0 ? count : 1) * sizeof(double), k);
}

static void scratch_free(parser *p)
{
    int i;
    for (i = 0; i < p->nscratch; i++) free(p->scratch[i]);
    p->nscratch = 0;
}

static int lower_eq(const char *a, const char *b)
{
    while (*a && *b) {
        char x = *a >= 'A' && *a <= 'Z' ? (char)(*a - 'A' + 'a') : *a;
        if (x != *b) return 0;
        a++;
        b++;
    }
    return *a == *b;
}

/* Convert the word token k to a number: decimal notation or [+-]inf / infinity. */
static int tok_number(parser *p, long k, double *out)
{
    char buf[NUMBER_MAX_LEN + 1];
    char shown[48];
    const tok *t = &p->t[k];
    const char *q;
    int digits = 0;
    char *end;
    double x;
    if (t->kind != T_WORD) return expected(p, k, "a number");
    if (t->len > NUMBER_MAX_LEN) {
        tok_text(p, t, shown, 40);
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "malformed number '%s'", shown);
        return -1;
    }
    memcpy(buf, p->s + t->off, (size_t)t->len);
    buf[t->len] = '\0';
    q = buf;
    if (*q == '+' || *q == '-') q++;
    if (lower_eq(q, "inf") || lower_eq(q, "infinity")) {
        *out = buf[0] == '-' ? -HUGE_VAL : HUGE_VAL;
        return 0;
    }
    if (lower_eq(q, "nan")) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "malformed number '%s' (NaN is not allowed)", buf);
        return -1;
    }
    while (*q >= '0' && *q <= '9') {
        q++;
        digits++;
    }
    if (*q == '.') {
        q++;
        while (*q >= '0' && *q <= '9') {
            q++;
            digits++;
        }
    }
    if (digits > 0 && (*q == 'e' || *q == 'E')) {
        int ed = 0;
        q++;
        if (*q == '+' || *q == '-') q++;
        while (*q >= '0' && *q <= '9') {
            q++;
            ed++;
        }
        if (ed == 0) digits = 0;
    }
    if (digits == 0 || *q != '\0') {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "malformed number '%s'", buf);
        return -1;
    }
    errno = 0;
    x = strtod(buf, &end);
    if (*end != '\0' || x != x) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "malformed number '%s'", buf);
        return -1;
    }
    if (errno == ERANGE && (x > DBL_MAX || x < -DBL_MAX)) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "number '%s' out of range (write inf for infinity)", buf);
        return -1;
    }
    *out = x;
    return 0;
}

/* Item j must be one word. */
static int item_word(parser *p, int j, const char *what)
{
    const item *it = &p->it[j];
    if (p->t[it->v0].kind != T_WORD || it->v1 != it->v0 + 1) return expected(p, it->v0, what);
    return 0;
}

static int get_number(parser *p, int j, double *out)
{
    if (item_word(p, j, "a number") != 0) return -1;
    return tok_number(p, p->it[j].v0, out);
}

static int get_int_tok(parser *p, long k, int *out)
{
    double x;
    if (tok_number(p, k, &x) != 0) return -1;
    if (x != floor(x) || x > INT_MAX || x < -INT_MAX) {
        char buf[48];
        tok_text(p, &p->t[k], buf, 40);
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "expected an integer, found '%s'", buf);
        return -1;
    }
    *out = (int)x;
    return 0;
}

static int get_int(parser *p, int j, int *out)
{
    if (item_word(p, j, "an integer") != 0) return -1;
    return get_int_tok(p, p->it[j].v0, out);
}

static int valid_name(const char *s, long n)
{
    long i;
    if (n < 1 || !((s[0] >= 'a' && s[0] <= 'z') || (s[0] >= 'A' && s[0] <= 'Z') || s[0] == '_')) return 0;
    for (i = 1; i < n; i++)
        if (!is_word_char((unsigned char)s[i]) || s[i] == '+') return 0;
    return 1;
}

/* Name token k copied into buf (NAME_MAX_LEN + 1 bytes). */
static int tok_name(parser *p, long k, char *buf)
{
    const tok *t = &p->t[k];
    if (t->kind != T_WORD) return expected(p, k, "a name");
    if (t->len > NAME_MAX_LEN) {
        char shown[48];
        tok_text(p, t, shown, 40);
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "name '%s' too long (at most %d characters)", shown,
                     NAME_MAX_LEN);
        return -1;
    }
    if (!valid_name(p->s + t->off, t->len)) {
        char shown[48];
        tok_text(p, t, shown, 40);
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k),
                     "invalid name '%s' (a name starts with a letter or '_', then letters, digits, '_', '.', '-')",
                     shown);
        return -1;
    }
    memcpy(buf, p->s + t->off, (size_t)t->len);
    buf[t->len] = '\0';
    return 0;
}

static int get_word_name(parser *p, int j, char *buf)
{
    if (item_word(p, j, "a name") != 0) return -1;
    return tok_name(p, p->it[j].v0, buf);
}

/* ------------------------------------------------------------------ names
 * Names are looked up in the model being built: ptd_model_find_* are hash lookups (a file of
 * 40000 bodies must not cost n^2 compares) and report "not found" by status alone, so the probes
 * of a file that loads fine leave no stale ptd_model_last_error() text. */

/* Id of the defined name of the given kind, or 0 (the ground is not a defined body). */
static ptd_id name_id(const parser *p, const char *name, int kind)
{
    ptd_id id = 0;
    ptd_status st;
    if (p->m == NULL) return 0;
    if (kind == NM_BODY) {
        st = ptd_model_find_body(p->m, name, &id);
    } else if (kind == NM_ELEMENT) {
        st = ptd_model_find_element(p->m, name, &id);
    } else {
        st = ptd_model_find_input(p->m, name, &id);
    }
    return st == PTD_OK && id > 0 ? id : 0;
}

/* End of a component line: report a failure of its ptd_add_* call. */
static int added(parser *p, ptd_status st)
{
    if (st < 0) return core_fail(p, st, 0);
    return 0;
}

/* The new name of a component: valid, not "ground", not used by a body, element or input. */
static int get_new_name(parser *p, int j, char *buf)
{
    const char *what = NULL;
    if (get_word_name(p, j, buf) != 0) return -1;
    if (strcmp(buf, "ground") == 0) {
        what = "reserved for the ground";
    } else if (name_id(p, buf, NM_BODY) > 0) {
        what = "already a body";
    } else if (name_id(p, buf, NM_ELEMENT) > 0) {
        what = "already an element";
    } else if (name_id(p, buf, NM_INPUT) > 0) {
        what = "already an input";
    }
    if (what) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[j].v0), "duplicate name '%s' (%s)", buf, what);
        return -1;
    }
    return 0;
}

static int get_body(parser *p, int j, int allow_ground, ptd_id *out)
{
    char buf[NAME_MAX_LEN + 1];
    ptd_id id = 0;
    if (get_word_name(p, j, buf) != 0) return -1;
    if (strcmp(buf, "ground") == 0) {
        if (!allow_ground) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[j].v0), "'ground' is not allowed here");
            return -1;
        }
        *out = PTD_GROUND;
        return 0;
    }
    id = name_id(p, buf, NM_BODY);
    if (id <= 0) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[j].v0),
                     "unknown body '%s' (bodies must be defined before use)", buf);
        return -1;
    }
    *out = id;
    return 0;
}

/* Arguments of a call name(...): positional values then key=value.  Fills vals[] (token index of the
   value word, -1 if absent) for up to nk keys.  Tokens [k0+2, close). */
static int call_args(parser *p, long k0, long close, const char *fname, const char *const *keys, int nk, long *vals)
{
    long i = k0 + 2;
    int next = 0, k;
    char buf[48];
    for (k = 0; k < nk; k++) vals[k] = -1;
    if (i == close) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "%s(): missing arguments", fname);
        return -1;
    }
    for (;;) {
        if (p->t[i].kind == T_WORD && p->t[i + 1].kind == T_EQ) {
            for (k = 0; k < nk; k++)
                if (tok_is(p, i, keys[k])) break;
            tok_text(p, &p->t[i], buf, 40);
            if (k == nk) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "unknown argument '%s' of %s()", buf, fname);
                return -1;
            }
            if (vals[k] >= 0) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "argument '%s' of %s() given twice", buf, fname);
                return -1;
            }
            i += 2;
        } else {
            while (next < nk && vals[next] >= 0) next++;
            if (next == nk) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "too many arguments for %s()", fname);
                return -1;
            }
            k = next;
        }
        if (p->t[i].kind != T_WORD) return expected(p, i, "a value");
        vals[k] = i;
        i++;
        if (i == close) break;
        if (p->t[i].kind != T_COMMA) return expected(p, i, "',' or ')'");
        i++;
    }
    return 0;
}

/* table(x:y, x:y, ...) starting at token k0 (the word "table"), ending at close.  Strictly increasing x. */
static int get_table(parser *p, long k0, long close, const char *xname, int *n_out, double **xs, double **ys)
{
    long i, n = 0, cap;
    double *x, *y;
    /* at most one point per 4 tokens, plus one */
    cap = (close - k0) / 4 + 1;
    x = (double *)scratch_alloc(p, cap, k0);
    if (x == NULL) return -1;
    y = (double *)scratch_alloc(p, cap, k0);
    if (y == NULL) return -1;
    i = k0 + 2;
    if (i == close) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "table(): needs at least one point %s:value", xname);
        return -1;
    }
    for (;;) {
        if (p->t[i].kind != T_WORD) return expected(p, i, "a table point x:y");
        if (n >= cap || n >= INT_MAX) return expected(p, i, "end of table");
        if (tok_number(p, i, &x[n]) != 0) return -1;
        if (p->t[i + 1].kind != T_COLON) return expected(p, i + 1, "':' in a table point x:y");
        if (tok_number(p, i + 2, &y[n]) != 0) return -1;
        if (n > 0 && !(x[n] > x[n - 1])) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "table: %s must increase strictly (%g after %g)", xname,
                         x[n], x[n - 1]);
            return -1;
        }
        if (x[n] > DBL_MAX || x[n] < -DBL_MAX) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "table: %s must be finite", xname);
            return -1;
        }
        n++;
        i += 3;
        if (i == close) break;
        if (p->t[i].kind != T_COMMA) return expected(p, i, "',' or ')'");
        i++;
    }
    *n_out = (int)n;
    *xs = x;
    *ys = y;
    return 0;
}

/* Arguments of a combination name(...) whose values are signals or numbers: the token range
 * [v0[k], v1[k]) of each slot.  keys (nk > 0): named slots, positional in order or key=value;
 * keys NULL: up to max positional slots, *n_out of them given.  Tokens [k0+2, close). */
static int combo_args(parser *p, long k0, long close, const char *fname, const char *const *keys, int nk, int max,
                      long *v0, long *v1, int *n_out)
{
    long i = k0 + 2;
    int next = 0, k, n = 0, slots = nk > 0 ? nk : max;
    char buf[48];
    for (k = 0; k < slots; k++) v0[k] = v1[k] = -1;
    if (i == close) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "%s(): missing arguments", fname);
        return -1;
    }
    for (;;) {
        long e;
        int depth = 0;
        if (p->t[i].kind == T_WORD && p->t[i + 1].kind == T_EQ) {
            tok_text(p, &p->t[i], buf, 40);
            if (nk == 0) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "%s() takes signals only, not '%s=' (write %s(a, b, ...))",
                             fname, buf, fname);
                return -1;
            }
            for (k = 0; k < nk; k++)
                if (tok_is(p, i, keys[k])) break;
            if (k == nk) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "unknown argument '%s' of %s()", buf, fname);
                return -1;
            }
            if (v0[k] >= 0) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "argument '%s' of %s() given twice", buf, fname);
                return -1;
            }
            i += 2;
        } else {
            while (next < slots && v0[next] >= 0) next++;
            if (next == slots) {
                if (nk > 0)
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "too many arguments for %s()", fname);
                else
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "%s(): more than %d parts", fname, max);
                return -1;
            }
            k = next;
        }
        if (i == close || p->t[i].kind == T_COMMA) return expected(p, i, "a value");
        for (e = i; e < close; e++) {
            int kind = p->t[e].kind;
            if (kind == T_LP || kind == T_LB) depth++;
            else if (kind == T_RP || kind == T_RB) depth--;
            else if (kind == T_COMMA && depth == 0) break;
        }
        v0[k] = i;
        v1[k] = e;
        if (k + 1 > n) n = k + 1;
        if (e == close) break;
        i = e + 1;
        if (i == close) return expected(p, i, "a value");
    }
    *n_out = n;
    return 0;
}

/* A number given as the one token of [k0, k1). */
static int range_number(parser *p, long k0, long k1, double *out)
{
    if (p->t[k0].kind != T_WORD || k1 != k0 + 1) return expected(p, k0, "a number");
    return tok_number(p, k0, out);
}

static const char *const signal_forms = "a number or a signal (table, step, ramp, sine, pulse, input, add, mul, scale, clamp)";

/* The signal written in tokens [k0, k1): a number or a call name(...).  Combinations recurse, at
 * most PTD_SIGNAL_MAX_DEPTH levels; their parts live in the line's scratch until the ptd_add_* call. */
static int parse_signal(parser *p, long k0, long k1, int depth, ptd_signal *out)
{
    static const char *const step_keys[] = { "t0", "before", "after" };
    static const char *const ramp_keys[] = { "t0", "t1", "from", "to" };
    static const char *const sine_keys[] = { "offset", "amplitude", "frequency", "phase" };
    static const char *const pulse_keys[] = { "amplitude", "period", "width", "start", "offset", "count" };
    static const char *const input_keys[] = { "name" };
    static const char *const scale_keys[] = { "k", "signal" };
    static const char *const clamp_keys[] = { "signal", "lo", "hi" };
    long v[PTD_SIGNAL_MAX_PARTS], w[PTD_SIGNAL_MAX_PARTS];
    double a[6];
    long close, e;
    int i, nest = 0;
    char buf[NAME_MAX_LEN + 1];
    if (p->t[k0].kind == T_WORD && k1 == k0 + 1) {
        double x;
        if (tok_number(p, k0, &x) != 0) return -1;
        *out = ptd_signal_constant(x);
        return 0;
    }
    if (p->t[k0].kind != T_WORD) return expected(p, k0, signal_forms);
    if (p->t[k0 + 1].kind != T_LP) {
        if (k0 + 1 < k1) return expected(p, k0 + 1, "'(' or ','");
        return expected(p, k0, signal_forms);
    }
    /* the call must be the whole value: its ')' ends the range */
    for (e = k0 + 1; e < k1; e++) {
        if (p->t[e].kind == T_LP || p->t[e].kind == T_LB) nest++;
        else if ((p->t[e].kind == T_RP || p->t[e].kind == T_RB) && --nest == 0) break;
    }
    if (e + 1 < k1) return expected(p, e + 1, "',' or ')'");
    close = e;
    if (tok_is(p, k0, "table")) {
        int n = 0;
        double *xs = NULL, *ys = NULL;
        if (get_table(p, k0, close, "times", &n, &xs, &ys) != 0) return -1;
        *out = ptd_signal_table(n, xs, ys);
        return 0;
    }
    if (tok_is(p, k0, "input")) {
        ptd_id id = 0;
        if (call_args(p, k0, close, "input", input_keys, 1, v) != 0 || tok_name(p, v[0], buf) != 0) return -1;
        id = name_id(p, buf, NM_INPUT);
        if (id <= 0) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, v[0]),
                         "unknown input '%s' (declare it first with an 'input' line)", buf);
            return -1;
        }
        *out = ptd_signal_external(id);
        return 0;
    }
    if (tok_is(p, k0, "step") || tok_is(p, k0, "ramp") || tok_is(p, k0, "sine") || tok_is(p, k0, "pulse")) {
        const char *fname = tok_is(p, k0, "step") ? "step" : tok_is(p, k0, "ramp") ? "ramp" : tok_is(p, k0, "sine") ? "sine" : "pulse";
        const char *const *keys = fname[0] == 's' ? (fname[1] == 't' ? step_keys : sine_keys) : fname[0] == 'r' ? ramp_keys : pulse_keys;
        int nk = keys == step_keys ? 3 : keys == pulse_keys ? 6 : 4;
        int count = 0;
        if (call_args(p, k0, close, fname, keys, nk, v) != 0) return -1;
        for (i = 0; i < nk; i++) {
            a[i] = 0.0;
            if (v[i] < 0) {
                /* sine: offset and phase default to 0; pulse: start and offset */
                if (keys == sine_keys && (i == 0 || i == 3)) continue;
                if (keys == pulse_keys && (i == 3 || i == 4)) continue;
                if (keys == pulse_keys && i == 5)
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, close),
                                 "missing argument 'count' of pulse() (the number of pulses: every edge is a time event, listed at finalize)");
                else
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, close), "missing argument '%s' of %s()", keys[i], fname);
                return -1;
            }
            if (keys == pulse_keys && i == 5) {
                if (get_int_tok(p, v[i], &count) != 0) return -1;
            } else if (tok_number(p, v[i], &a[i]) != 0) {
                return -1;
            }
        }
        if (keys == step_keys) *out = ptd_signal_step(a[0], a[1], a[2]);
        else if (keys == ramp_keys) *out = ptd_signal_ramp(a[0], a[1], a[2], a[3]);
        else if (keys == sine_keys) *out = ptd_signal_sine(a[0], a[1], a[2], a[3]);
        else *out = ptd_signal_pulse(a[0], a[1], a[2], a[3], a[4], count);
        return 0;
    }
    if (tok_is(p, k0, "add") || tok_is(p, k0, "mul") || tok_is(p, k0, "scale") || tok_is(p, k0, "clamp")) {
        const char *fname = tok_is(p, k0, "add") ? "add" : tok_is(p, k0, "mul") ? "mul" : tok_is(p, k0, "scale") ? "scale" : "clamp";
        int n = 0, list = fname[0] == 'a' || fname[0] == 'm';
        ptd_signal *parts;
        if (depth >= PTD_SIGNAL_MAX_DEPTH) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k0), "signal combinations nested too deeply (more than %d levels)",
                         (int)PTD_SIGNAL_MAX_DEPTH);
            return -1;
        }
        if (list) {
            if (combo_args(p, k0, close, fname, NULL, 0, PTD_SIGNAL_MAX_PARTS, v, w, &n) != 0) return -1;
        } else if (fname[0] == 's') {
            if (combo_args(p, k0, close, fname, scale_keys, 2, 2, v, w, &n) != 0) return -1;
        } else {
            if (combo_args(p, k0, close, fname, clamp_keys, 3, 3, v, w, &n) != 0) return -1;
        }
        if (!list) {
            const char *const *keys = fname[0] == 's' ? scale_keys : clamp_keys;
            for (i = 0; i < (fname[0] == 's' ? 2 : 3); i++)
                if (v[i] < 0) {
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, close), "missing argument '%s' of %s()", keys[i], fname);
                    return -1;
                }
        }
        parts = (ptd_signal *)scratch_bytes(p, (size_t)(list ? n : 1) * sizeof(ptd_signal), k0);
        if (parts == NULL) return -1;
        if (list) {
            for (i = 0; i < n; i++)
                if (parse_signal(p, v[i], w[i], depth + 1, &parts[i]) != 0) return -1;
            *out = fname[0] == 'a' ? ptd_signal_add(n, parts) : ptd_signal_mul(n, parts);
        } else if (fname[0] == 's') {
            if (range_number(p, v[0], w[0], &a[0]) != 0 || parse_signal(p, v[1], w[1], depth + 1, &parts[0]) != 0) return -1;
            *out = ptd_signal_scale(a[0], parts);
        } else {
            if (parse_signal(p, v[0], w[0], depth + 1, &parts[0]) != 0 || range_number(p, v[1], w[1], &a[0]) != 0 ||
                range_number(p, v[2], w[2], &a[1]) != 0)
                return -1;
            if (!(a[0] <= a[1])) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, v[1]), "clamp(): lo = %g must not exceed hi = %g", a[0], a[1]);
                return -1;
            }
            *out = ptd_signal_clamp(parts, a[0], a[1]);
        }
        return 0;
    }
    tok_text(p, &p->t[k0], buf, 40);
    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k0),
                 "unknown signal '%s' (expected a number, table, step, ramp, sine, pulse, input, add, mul, scale or clamp)", buf);
    return -1;
}

static int get_signal(parser *p, int j, ptd_signal *out)
{
    return parse_signal(p, p->it[j].v0, p->it[j].v1, 0, out);
}

/* A list [x, x, ...] of numbers between tokens lb (the '[') and rb (its ']'). */
static int list_at(parser *p, long lb, long rb, double **out, int *n_out)
{
    long i = lb + 1, n = 0, cap = (rb - lb) / 2 + 1;
    double *x;
    if (p->t[lb].kind != T_LB) return expected(p, lb, "a list [x, x, ...]");
    if (i == rb) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, lb), "empty list");
        return -1;
    }
    x = (double *)scratch_alloc(p, cap, lb);
    if (x == NULL) return -1;
    for (;;) {
        if (p->t[i].kind != T_WORD) return expected(p, i, "a number");
        if (n >= cap || n >= INT_MAX) return expected(p, i, "']'");
        if (tok_number(p, i, &x[n]) != 0) return -1;
        n++;
        i++;
        if (i == rb) break;
        if (p->t[i].kind != T_COMMA) return expected(p, i, "',' or ']'");
        i++;
    }
    *out = x;
    *n_out = (int)n;
    return 0;
}

static int get_list(parser *p, int j, double **out, int *n)
{
    const item *it = &p->it[j];
    return list_at(p, it->v0, it->v1 - 1, out, n);
}

/* A matrix [[..], [..]] with rows of equal length; row-major. */
static int get_matrix(parser *p, int j, double **out, int *rows, int *cols)
{
    const item *it = &p->it[j];
    long lb = it->v0, rb = it->v1 - 1, i, cap;
    int r = 0, c = 0;
    double *m;
    if (p->t[lb].kind != T_LB) return expected(p, lb, "a matrix [[...], [...]]");
    if (lb + 1 == rb) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, lb), "empty matrix");
        return -1;
    }
    cap = (rb - lb) / 2 + 1;
    m = (double *)scratch_alloc(p, cap, lb);
    if (m == NULL) return -1;
    i = lb + 1;
    for (;;) {
        long close, k;
        int nrow = 0;
        if (p->t[i].kind != T_LB) return expected(p, i, "a row [x, x, ...]");
        close = match_bracket(p, i);
        if (close < 0) return -1;
        if (close == i + 1) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, i), "empty row");
            return -1;
        }
        for (k = i + 1; k < close; k += 2) {
            long at = (long)r * (long)c + nrow;
            if (p->t[k].kind != T_WORD) return expected(p, k, "a number");
            if (at >= cap) return expected(p, k, "']'");
            if (tok_number(p, k, &m[at]) != 0) return -1;
            nrow++;
            if (r > 0 && nrow > c) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "row %d has more than %d values (rows must have equal length)",
                             r + 1, c);
                return -1;
            }
            if (k + 1 < close && (p->t[k + 1].kind != T_COMMA || k + 2 == close))
                return k + 2 == close ? expected(p, k + 2, "a number") : expected(p, k + 1, "',' or ']'");
        }
        if (r == 0) {
            c = nrow;
        } else if (nrow != c) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, close), "row %d has %d values, expected %d (rows must have equal length)",
                         r + 1, nrow, c);
            return -1;
        }
        r++;
        i = close + 1;
        if (i == rb) break;
        if (p->t[i].kind != T_COMMA) return expected(p, i, "',' or ']'");
        i++;
    }
    *out = m;
    *rows = r;
    *cols = c;
    return 0;
}

static int get_mode(parser *p, int j, int one_way, ptd_mode *out)
{
    const item *it = &p->it[j];
    long k = it->v0;
    char buf[48];
    if (item_word(p, j, "a mode") != 0) return -1;
    if (tok_is(p, k, "auto")) {
        *out = PTD_MODE_AUTO;
    } else if (!one_way && tok_is(p, k, "stuck")) {
        *out = PTD_MODE_STUCK;
    } else if (!one_way && tok_is(p, k, "slip+")) {
        *out = PTD_MODE_SLIP_POSITIVE;
    } else if (!one_way && tok_is(p, k, "slip-")) {
        *out = PTD_MODE_SLIP_NEGATIVE;
    } else if (!one_way && tok_is(p, k, "open")) {
        *out = PTD_MODE_OPEN;
    } else if (one_way && tok_is(p, k, "locked")) {
        *out = (ptd_mode)PTD_MODE_LOCKED;
    } else if (one_way && tok_is(p, k, "free")) {
        *out = (ptd_mode)PTD_MODE_FREE;
    } else {
        tok_text(p, &p->t[k], buf, 40);
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, k), "unknown mode '%s' (expected %s)", buf,
                     one_way ? "locked, free or auto" : "stuck, slip+, slip-, open or auto");
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ components */

#define B(k) (p->bound[k])
#define HAS(k) (p->bound[k] >= 0)

static int do_body(parser *p)
{
    static const param ps[] = {
        { "name", A_NAME, F_POS | F_REQ }, { "inertia", A_NUM, F_REQ }, { "speed", A_NUM, 0 }, { "angle", A_NUM, 0 }
    };
    char name[NAME_MAX_LEN + 1];
    ptd_body_def d = ptd_default_body_def();
    ptd_id id;
    ptd_status st;
    if (bind(p, "body", ps, 4) || get_new_name(p, B(0), name) || get_number(p, B(1), &d.inertia)) return -1;
    if (HAS(2) && p->it[B(2)].v1 == p->it[B(2)].v0 + 1 && tok_is(p, p->it[B(2)].v0, "auto"))
        d.speed_auto = 1; /* computed from the given speeds and the initial modes */
    else if (HAS(2) && get_number(p, B(2), &d.speed))
        return -1;
    if (HAS(3) && get_number(p, B(3), &d.angle)) return -1;
    d.name = name;
    st = ptd_add_body(p->m, &d, &id);
    return added(p, st);
}

/* joint, spring, damper: NAME A B [value] */
static int do_pair(parser *p, const char *comp)
{
    static const param pj[] = { { "name", A_NAME, F_POS | F_REQ }, { "a", A_BODY, F_POS | F_REQ },
                                { "b", A_BODY_G, F_POS | F_REQ } };
    static const param pk[] = { { "name", A_NAME, F_POS | F_REQ }, { "a", A_BODY, F_POS | F_REQ },
                                { "b", A_BODY_G, F_POS | F_REQ }, { "stiffness", A_NUM, F_REQ },
                                { "free_angle", A_NUM, 0 } };
    static const param pc[] = { { "name", A_NAME, F_POS | F_REQ }, { "a", A_BODY, F_POS | F_REQ },
                                { "b", A_BODY_G, F_POS | F_REQ }, { "damping", A_NUM, F_REQ } };
    char name[NAME_MAX_LEN + 1];
    ptd_id a, b, id;
    ptd_status st;
    int kind = comp[0] == 'j' ? 0 : comp[0] == 's' ? 1 : 2;
    if (bind(p, comp, kind == 0 ? pj : kind == 1 ? pk : pc, kind == 0 ? 3 : kind == 1 ? 5 : 4)) return -1;
    if (get_new_name(p, B(0), name) || get_body(p, B(1), 0, &a) || get_body(p, B(2), 1, &b)) return -1;
    if (kind == 0) {
        ptd_joint_def d = ptd_default_joint_def();
        d.name = name;
        d.a = a;
        d.b = b;
        st = ptd_add_joint(p->m, &d, &id);
    } else if (kind == 1) {
        ptd_spring_def d = ptd_default_spring_def();
        d.name = name;
        d.a = a;
        d.b = b;
        if (get_number(p, B(3), &d.stiffness) || (HAS(4) && get_number(p, B(4), &d.free_angle))) return -1;
        st = ptd_add_spring(p->m, &d, &id);
    } else {
        ptd_damper_def d = ptd_default_damper_def();
        d.name = name;
        d.a = a;
        d.b = b;
        if (get_number(p, B(3), &d.damping)) return -1;
        st = ptd_add_damper(p->m, &d, &id);
    }
    return added(p, st);
}

/* The table(x:y, ...) of item k (nothing else): its points; expect names the form in the message */
static int key_table(parser *p, long k, const char *xname, const char *expect, int *n, const double **xs_out, const double **ys_out)
{
    const item *it = &p->it[k];
    double *xs = NULL, *ys = NULL;
    if (!(tok_is(p, it->v0, "table") && p->t[it->v0 + 1].kind == T_LP)) return expected(p, it->v0, expect);
    if (get_table(p, it->v0, it->v1 - 1, xname, n, &xs, &ys)) return -1;
    *xs_out = xs;
    *ys_out = ys;
    return 0;
}

/* A number or table(speed:value, ...) of item k: the number into *value, or the table's points */
static int number_or_table(parser *p, long k, const char *what, double *value, int *n, const double **xs_out, const double **ys_out)
{
    const item *it = &p->it[k];
    if (p->t[it->v0].kind == T_WORD && it->v1 == it->v0 + 1) return get_number(p, k, value);
    return key_table(p, k, what, "a number or table(speed:efficiency, ...)", n, xs_out, ys_out);
}

static int do_gear(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "input", A_BODY, F_POS | F_REQ },
                                { "output", A_BODY, F_POS | F_REQ }, { "ratio", A_NUM, 0 },
                                { "teeth_input", A_INT, 0 }, { "teeth_output", A_INT, 0 }, { "internal", A_INT, 0 },
                                { "efficiency", A_MU, 0 }, { "efficiency_backward", A_MU, 0 } };
    char name[NAME_MAX_LEN + 1];
    ptd_gear_def d = ptd_default_gear_def();
    ptd_id id;
    ptd_status st;
    if (bind(p, "gear", ps, 9) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.input) ||
        get_body(p, B(2), 0, &d.output) ||
        (HAS(7) && number_or_table(p, B(7), "speeds", &d.efficiency, &d.n_efficiency_points, &d.efficiency_speeds,
                                   &d.efficiency_values)) ||
        (HAS(8) && number_or_table(p, B(8), "speeds", &d.efficiency_backward, &d.n_efficiency_backward_points,
                                   &d.efficiency_backward_speeds, &d.efficiency_backward_values))) {
        return -1;
    }
    if (HAS(3) && (HAS(4) || HAS(5))) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, item_tok(p, HAS(4) ? B(4) : B(5))),
                     "gear: give either ratio or teeth_input and teeth_output, not both");
        return -1;
    }
    if (!HAS(3) && !(HAS(4) && HAS(5))) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0),
                     "gear: missing required key '%s' (or give teeth_input and teeth_output)",
                     HAS(4) ? "teeth_output" : HAS(5) ? "teeth_input" : "ratio");
        return -1;
    }
    if ((HAS(3) && get_number(p, B(3), &d.ratio)) || (HAS(4) && get_int(p, B(4), &d.teeth_input)) ||
        (HAS(5) && get_int(p, B(5), &d.teeth_output)) || (HAS(6) && get_int(p, B(6), &d.internal))) {
        return -1;
    }
    if (HAS(3) && d.ratio == 0.0) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(3)].v0), "gear: ratio must be nonzero");
        return -1;
    }
    d.name = name;
    st = ptd_add_gear(p->m, &d, &id);
    return added(p, st);
}

static int do_planetary(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "sun", A_BODY, F_POS | F_REQ },
                                { "ring", A_BODY, F_POS | F_REQ }, { "carrier", A_BODY, F_POS | F_REQ },
                                { "teeth_sun", A_INT, F_REQ }, { "teeth_ring", A_INT, F_REQ },
                                { "planet", A_BODY, 0 }, { "efficiency", A_MU, 0 } };
    char name[NAME_MAX_LEN + 1];
    ptd_planetary_def d = ptd_default_planetary_def();
    ptd_id id;
    ptd_status st;
    if (bind(p, "planetary", ps, 8) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.sun) ||
        get_body(p, B(2), 0, &d.ring) || get_body(p, B(3), 0, &d.carrier) || get_int(p, B(4), &d.teeth_sun) ||
        get_int(p, B(5), &d.teeth_ring) || (HAS(6) && get_body(p, B(6), 0, &d.planet)) ||
        (HAS(7) && number_or_table(p, B(7), "speeds", &d.efficiency, &d.n_efficiency_points, &d.efficiency_speeds,
                                   &d.efficiency_values))) {
        return -1;
    }
    d.name = name;
    st = ptd_add_planetary(p->m, &d, &id);
    return added(p, st);
}

static int do_clutch(parser *p, int brake)
{
    static const param pc[] = { { "name", A_NAME, F_POS | F_REQ }, { "a", A_BODY, F_POS | F_REQ },
                                { "b", A_BODY_G, F_POS | F_REQ }, { "faces", A_INT, F_REQ },
                                { "r_eff", A_NUM, F_REQ }, { "mu_k", A_MU, F_REQ }, { "mu_s", A_NUM, F_REQ },
                                { "force", A_SIGNAL, 0 }, { "mode", A_CMODE, 0 }, { "pressure", A_SIGNAL, 0 },
                                { "piston_area", A_NUM, 0 }, { "return_spring", A_NUM, 0 }, { "pressure_lag", A_NUM, 0 },
                                { "heat_capacity", A_NUM, 0 }, { "heat_transfer", A_NUM, 0 }, { "temp_initial", A_NUM, 0 },
                                { "temp_ambient", A_NUM, 0 }, { "mu_temp", A_MU, 0 } };
    static const param pb[] = { { "name", A_NAME, F_POS | F_REQ }, { "body", A_BODY, F_POS | F_REQ },
                                { "", A_BODY_G, 0 }, { "faces", A_INT, F_REQ },
                                { "r_eff", A_NUM, F_REQ }, { "mu_k", A_MU, F_REQ }, { "mu_s", A_NUM, F_REQ },
                                { "force", A_SIGNAL, 0 }, { "mode", A_CMODE, 0 }, { "pressure", A_SIGNAL, 0 },
                                { "piston_area", A_NUM, 0 }, { "return_spring", A_NUM, 0 }, { "pressure_lag", A_NUM, 0 },
                                { "heat_capacity", A_NUM, 0 }, { "heat_transfer", A_NUM, 0 }, { "temp_initial", A_NUM, 0 },
                                { "temp_ambient", A_NUM, 0 }, { "mu_temp", A_MU, 0 } };
    char name[NAME_MAX_LEN + 1];
    ptd_clutch_def d = brake ? ptd_default_brake_def() : ptd_default_clutch_def();
    ptd_id id;
    ptd_status st;
    const item *mu;
    const char *comp = brake ? "brake" : "clutch";
    if (bind(p, comp, brake ? pb : pc, 18) || get_new_name(p, B(0), name) ||
        get_body(p, B(1), 0, &d.a) || (!brake && get_body(p, B(2), 1, &d.b)) || get_int(p, B(3), &d.faces) ||
        get_number(p, B(4), &d.r_eff) || get_number(p, B(6), &d.mu_static) ||
        (HAS(7) && get_signal(p, B(7), &d.force)) || (HAS(8) && get_mode(p, B(8), 0, &d.initial_mode)) ||
        (HAS(9) && get_signal(p, B(9), &d.pressure)) || (HAS(10) && get_number(p, B(10), &d.piston_area)) ||
        (HAS(11) && get_number(p, B(11), &d.return_spring)) || (HAS(12) && get_number(p, B(12), &d.pressure_lag)) ||
        (HAS(13) && get_number(p, B(13), &d.heat_capacity)) || (HAS(14) && get_number(p, B(14), &d.heat_transfer)) ||
        (HAS(15) && get_number(p, B(15), &d.temp_initial)) || (HAS(16) && get_number(p, B(16), &d.temp_ambient))) {
        return -1;
    }
    /* temperature: the friction factor over temperature, table(T:factor, ...) */
    if (HAS(17) && key_table(p, B(17), "temperatures", "table(temperature:factor, ...)", &d.n_mu_temp_points, &d.mu_temp_temps,
                             &d.mu_temp_factors))
        return -1;
    if ((HAS(14) || HAS(15) || HAS(16) || HAS(17)) && !HAS(13)) {
        int k = HAS(14) ? 14 : HAS(15) ? 15 : HAS(16) ? 16 : 17;
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(k)].key), "%s %s: %s= needs heat_capacity= (the thermal mass)",
                     comp, name, (brake ? pb : pc)[k].key);
        return -1;
    }
    /* hydraulic actuation: pressure= with piston_area= (> 0), instead of force= */
    if (HAS(9) || HAS(10) || HAS(11) || HAS(12)) {
        int k = HAS(9) ? 9 : HAS(10) ? 10 : HAS(11) ? 11 : 12;
        if (HAS(7)) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(7)].key), "%s %s: force= and %s= exclude each other (force mode or hydraulic mode)",
                         comp, name, (brake ? pb : pc)[k].key);
            return -1;
        }
        if (!HAS(9) || !HAS(10)) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(k)].key), "%s %s: hydraulic actuation needs both pressure= and piston_area=",
                         comp, name);
            return -1;
        }
        if (!(d.piston_area > 0.0)) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(10)].v0), "%s %s: piston_area = %g m^2 must be > 0", comp, name, d.piston_area);
            return -1;
        }
    }
    if (brake) d.b = PTD_GROUND;
    if (!HAS(7)) d.force = ptd_signal_constant(0.0);
    mu = &p->it[B(5)];
    if (p->t[mu->v0].kind == T_WORD && mu->v1 == mu->v0 + 1) {
        if (get_number(p, B(5), &d.mu_kinetic)) return -1;
        d.n_mu_points = 0;
    } else if (tok_is(p, mu->v0, "table") && p->t[mu->v0 + 1].kind == T_LP) {
        double *xs = NULL, *ys = NULL;
        if (get_table(p, mu->v0, mu->v1 - 1, "slip speeds", &d.n_mu_points, &xs, &ys)) return -1;
        d.mu_slip_speeds = xs;
        d.mu_values = ys;
        d.mu_kinetic = ys[0];
    } else {
        return expected(p, mu->v0, "a number or table(slip:mu, ...)");
    }
    d.name = name;
    st = brake ? ptd_add_brake(p->m, &d, &id) : ptd_add_clutch(p->m, &d, &id);
    return added(p, st);
}

static int do_one_way(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "a", A_BODY, F_POS | F_REQ },
                                { "b", A_BODY_G, F_POS | F_REQ }, { "free", A_DIR, 0 }, { "mode", A_OMODE, 0 } };
    char name[NAME_MAX_LEN + 1];
    ptd_one_way_clutch_def d = ptd_default_one_way_clutch_def();
    ptd_id id;
    ptd_status st;
    if (bind(p, "one_way_clutch", ps, 5) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.a) ||
        get_body(p, B(2), 1, &d.b) || (HAS(3) && get_int(p, B(3), &d.free_direction)) ||
        (HAS(4) && get_mode(p, B(4), 1, &d.initial_mode))) {
        return -1;
    }
    if (HAS(3) && d.free_direction != 1 && d.free_direction != -1) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(3)].v0), "one_way_clutch: free must be +1 or -1");
        return -1;
    }
    d.name = name;
    st = ptd_add_one_way_clutch(p->m, &d, &id);
    return added(p, st);
}

static int do_source(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "body", A_BODY, F_POS | F_REQ },
                                { "torque", A_SIGNAL, F_REQ } };
    char name[NAME_MAX_LEN + 1];
    ptd_torque_source_def d = ptd_default_torque_source_def();
    ptd_id id;
    ptd_status st;
    if (bind(p, "source", ps, 3) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.body) ||
        get_signal(p, B(2), &d.torque)) {
        return -1;
    }
    d.name = name;
    st = ptd_add_torque_source(p->m, &d, &id);
    return added(p, st);
}

static int do_engine(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "body", A_BODY, F_POS | F_REQ },
                                { "speeds_rpm", A_LIST, F_REQ }, { "throttles", A_LIST, F_REQ },
                                { "torque", A_MATRIX, F_REQ }, { "throttle", A_SIGNAL, F_REQ } };
    char name[NAME_MAX_LEN + 1];
    ptd_engine_def d = ptd_default_engine_def();
    double *speeds = NULL, *thr = NULL, *tq = NULL;
    int rows = 0, cols = 0;
    ptd_id id;
    ptd_status st;
    if (bind(p, "engine", ps, 6) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.body) ||
        get_list(p, B(2), &speeds, &d.n_speeds) || get_list(p, B(3), &thr, &d.n_throttles) ||
        get_matrix(p, B(4), &tq, &rows, &cols) || get_signal(p, B(5), &d.throttle)) {
        return -1;
    }
    if (rows != d.n_throttles) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(4)].v0),
                     "engine: torque has %d rows, expected %d (one row per throttle)", rows, d.n_throttles);
        return -1;
    }
    if (cols != d.n_speeds) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[B(4)].v0),
                     "engine: torque rows have %d values, expected %d (one per speed)", cols, d.n_speeds);
        return -1;
    }
    d.name = name;
    d.speeds_rpm = speeds;
    d.throttles = thr;
    d.torque = tq;
    st = ptd_add_engine(p->m, &d, &id);
    return added(p, st);
}

static int do_converter(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "pump", A_BODY, F_POS | F_REQ },
                                { "turbine", A_BODY, F_POS | F_REQ }, { "sr", A_LIST, F_REQ },
                                { "k", A_LIST, F_REQ }, { "tr", A_LIST, F_REQ } };
    char name[NAME_MAX_LEN + 1];
    ptd_torque_converter_def d = ptd_default_torque_converter_def();
    double *sr = NULL, *k = NULL, *tr = NULL;
    int nk = 0, ntr = 0;
    ptd_id id;
    ptd_status st;
    if (bind(p, "torque_converter", ps, 6) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.pump) ||
        get_body(p, B(2), 0, &d.turbine) || get_list(p, B(3), &sr, &d.n_points) || get_list(p, B(4), &k, &nk) ||
        get_list(p, B(5), &tr, &ntr)) {
        return -1;
    }
    if (nk != d.n_points || ntr != d.n_points) {
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, p->it[nk != d.n_points ? B(4) : B(5)].v0),
                     "torque_converter: %s has %d values, expected %d (one per sr value)",
                     nk != d.n_points ? "k" : "tr", nk != d.n_points ? nk : ntr, d.n_points);
        return -1;
    }
    d.name = name;
    d.speed_ratio = sr;
    d.capacity = k;
    d.torque_ratio = tr;
    st = ptd_add_torque_converter(p->m, &d, &id);
    return added(p, st);
}

static int do_vehicle(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "wheel", A_BODY, F_POS | F_REQ },
                                { "mass", A_NUM, F_REQ }, { "radius", A_NUM, F_REQ },
                                { "rolling_resistance", A_NUM, 0 }, { "air_density", A_NUM, 0 },
                                { "drag_area", A_NUM, 0 }, { "gravity", A_NUM, 0 }, { "grade", A_SIGNAL, 0 } };
    char name[NAME_MAX_LEN + 1];
    ptd_vehicle_def d = ptd_default_vehicle_def();
    ptd_id id;
    ptd_status st;
    if (bind(p, "vehicle", ps, 9) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.wheel) ||
        get_number(p, B(2), &d.mass) || get_number(p, B(3), &d.radius) ||
        (HAS(4) && get_number(p, B(4), &d.rolling_resistance)) || (HAS(5) && get_number(p, B(5), &d.air_density)) ||
        (HAS(6) && get_number(p, B(6), &d.drag_area)) || (HAS(7) && get_number(p, B(7), &d.gravity)) ||
        (HAS(8) && get_signal(p, B(8), &d.grade))) {
        return -1;
    }
    d.name = name;
    st = ptd_add_vehicle(p->m, &d, &id);
    return added(p, st);
}

static int do_load(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "body", A_BODY, F_POS | F_REQ },
                                { "c0", A_NUM, 0 }, { "c1", A_NUM, 0 }, { "c2", A_NUM, 0 }, { "drag", A_MU, 0 } };
    char name[NAME_MAX_LEN + 1];
    ptd_load_def d = ptd_default_load_def();
    ptd_id id;
    ptd_status st;
    if (bind(p, "load", ps, 6) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.body) ||
        (HAS(2) && get_number(p, B(2), &d.c0)) || (HAS(3) && get_number(p, B(3), &d.c1)) ||
        (HAS(4) && get_number(p, B(4), &d.c2))) {
        return -1;
    }
    /* the drag over speed: table(|w|:torque, ...) */
    if (HAS(5) && key_table(p, B(5), "speeds", "table(speed:torque, ...)", &d.n_drag_points, &d.drag_speeds, &d.drag_torques))
        return -1;
    d.name = name;
    st = ptd_add_load(p->m, &d, &id);
    return added(p, st);
}

static int do_speed_torque(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "body", A_BODY, F_POS | F_REQ },
                                { "law", A_WORD, F_REQ }, { "tau_nominal", A_NUM, F_REQ },
                                { "w_nominal", A_NUM, F_REQ }, { "torque_direction", A_INT, 0 } };
    char name[NAME_MAX_LEN + 1];
    ptd_speed_torque_def d = ptd_default_speed_torque_def();
    ptd_id id;
    ptd_status st;
    long kl;
    if (bind(p, "speed_torque", ps, 6) || get_new_name(p, B(0), name) || get_body(p, B(1), 0, &d.body) ||
        item_word(p, B(2), "linear or quadratic") || get_number(p, B(3), &d.tau_nominal) ||
        get_number(p, B(4), &d.w_nominal) || (HAS(5) && get_int(p, B(5), &d.torque_direction))) {
        return -1;
    }
    kl = p->it[B(2)].v0;
    if (tok_is(p, kl, "quadratic")) {
        d.quadratic = 1;
    } else if (!tok_is(p, kl, "linear")) {
        return expected(p, kl, "law linear or quadratic");
    }
    d.name = name;
    st = ptd_add_speed_torque(p->m, &d, &id);
    return added(p, st);
}

static int do_input(parser *p)
{
    static const param ps[] = { { "name", A_NAME, F_POS | F_REQ }, { "value", A_NUM, F_POS } };
    char name[NAME_MAX_LEN + 1];
    double v = 0.0;
    ptd_id id;
    ptd_status st;
    if (bind(p, "input", ps, 2) || get_new_name(p, B(0), name) || (HAS(1) && get_number(p, B(1), &v))) return -1;
    st = ptd_model_add_input(p->m, name, v, &id);
    return added(p, st);
}

/* ------------------------------------------------------------------ options */

typedef struct option_desc {
    const char *name;
    int is_int;
    unsigned bit;
} option_desc;

static const option_desc core_options[] = {
    { "max_step", 0, PTD_KEEP_MAX_STEP },
    { "event_tolerance", 0, PTD_KEEP_EVENT_TOLERANCE },
    { "max_events_per_step", 1, PTD_KEEP_MAX_EVENTS_PER_STEP },
    { "max_mode_iterations", 1, PTD_KEEP_MAX_MODE_ITERATIONS },
    { "cache_capacity", 1, PTD_KEEP_CACHE_CAPACITY },
    { "event_log_capacity", 1, PTD_KEEP_EVENT_LOG_CAPACITY },
    { "start_time", 0, PTD_KEEP_START_TIME },
    { "rtol", 0, PTD_KEEP_RTOL },
    { "atol", 0, PTD_KEEP_ATOL },
    { "h_min", 0, PTD_KEEP_H_MIN },
    { "h_max", 0, PTD_KEEP_H_MAX }
};
#define N_CORE_OPTIONS ((int)(sizeof core_options / sizeof core_options[0]))

static const char *const host_options[] = { "output_body", "output_torque" };
#define N_HOST_OPTIONS ((int)(sizeof host_options / sizeof host_options[0]))

static void def_set(ptd_model_def *d, int i, double x, int n)
{
    switch (i) {
    case 0: d->max_step = x; break;
    case 1: d->event_tolerance = x; break;
    case 2: d->max_events_per_step = n; break;
    case 3: d->max_mode_iterations = n; break;
    case 4: d->cache_capacity = n; break;
    case 5: d->event_log_capacity = n; break;
    case 6: d->start_time = x; break;
    case 7: d->rtol = x; break;
    case 8: d->atol = x; break;
    case 9: d->h_min = x; break;
    default: d->h_max = x; break;
    }
}

static int do_option(parser *p)
{
    static const param ps[] = { { "name", A_WORD, F_POS | F_REQ }, { "value", A_WORD, F_POS | F_REQ } };
    long kn, kv;
    int i;
    char buf[48];
    if (bind(p, "option", ps, 2) || item_word(p, B(0), "an option name") || item_word(p, B(1), "a value")) return -1;
    kn = p->it[B(0)].v0;
    kv = p->it[B(1)].v0;
    tok_text(p, &p->t[kn], buf, 40);
    for (i = 0; i < N_CORE_OPTIONS; i++) {
        if (tok_is(p, kn, core_options[i].name)) {
            double x = 0.0;
            int n = 0;
            ptd_model_def trial;
            ptd_status st;
            if (p->options_closed) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0),
                             "option '%s' must come before the first component", buf);
                return -1;
            }
            if (p->given & core_options[i].bit) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kn), "option '%s' given twice", buf);
                return -1;
            }
            if (core_options[i].is_int ? get_int_tok(p, kv, &n) : tok_number(p, kv, &x)) return -1;
            if (core_options[i].is_int) x = n;
            p->given |= core_options[i].bit;
            /* let the core judge the value now, so that an error points at this line */
            trial = p->def;
            def_set(&trial, i, x, n);
            {
                char why[256];
                st = ptd_model_def_check(&trial, why, (int)sizeof why);
                if (st < 0) {
                    set_error_at(p, st, ERR_TOK(p, kv), "option %s: %s", buf, why);
                    return -1;
                }
            }
            if (!(p->extra->keep & core_options[i].bit)) p->def = trial;
            return 0;
        }
    }
    if (tok_is(p, kn, "method")) {
        /* a word option: the integration method (ptd_model_def.method) */
        if (p->options_closed) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0), "option 'method' must come before the first component");
            return -1;
        }
        if (p->extra->keep & PTD_KEEP_METHOD) return 0;
        if (tok_is(p, kv, "rk4")) p->def.method = PTD_METHOD_RK4;
        else if (tok_is(p, kv, "dp54")) p->def.method = PTD_METHOD_DP54;
        else {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kv), "option method: the value must be 'rk4' or 'dp54'");
            return -1;
        }
        return 0;
    }
    if (tok_is(p, kn, "prefactor")) {
        /* a word option: "all" factors every active set at finalize (ptd_model_def.prefactor) */
        if (p->options_closed) {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0), "option 'prefactor' must come before the first component");
            return -1;
        }
        if (tok_is(p, kv, "all")) p->def.prefactor = PTD_PREFACTOR_ALL;
        else if (tok_is(p, kv, "none")) p->def.prefactor = PTD_PREFACTOR_NONE;
        else {
            set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kv), "option prefactor: the value must be 'all' or 'none'");
            return -1;
        }
        return 0;
    }
    for (i = 0; i < N_HOST_OPTIONS; i++) {
        if (tok_is(p, kn, host_options[i])) {
            ptd_host_option *h;
            int k;
            for (k = 0; k < p->extra->n_host_options; k++) {
                if (strcmp(p->extra->host_options[k].key, host_options[i]) == 0) {
                    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kn), "option '%s' given twice", buf);
                    return -1;
                }
            }
            if (p->extra->n_host_options >= PTD_HOST_OPTIONS_MAX || p->t[kv].len >= PTD_HOST_VALUE_MAX) {
                set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kv), "option '%s': value too long", buf);
                return -1;
            }
            h = &p->extra->host_options[p->extra->n_host_options++];
            strcpy(h->key, host_options[i]);
            memcpy(h->value, p->s + p->t[kv].off, (size_t)p->t[kv].len);
            h->value[p->t[kv].len] = '\0';
            h->line = p->t[kv].line;
            h->col = p->t[kv].col;
            return 0;
        }
    }
    set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, kn), "unknown option '%s'", buf);
    return -1;
}

/* After the whole file: host options must name existing bodies / elements. */
static int check_host_options(parser *p)
{
    int k;
    for (k = 0; k < p->extra->n_host_options; k++) {
        const ptd_host_option *h = &p->extra->host_options[k];
        ptd_id id = 0;
        if (strcmp(h->key, "output_body") == 0) {
            id = name_id(p, h->value, NM_BODY);
            if (id <= 0) {
                set_error_at(p, PTD_ERR_PARSE, h->line, h->col, "option output_body: unknown body '%s'", h->value);
                return -1;
            }
        } else {
            /* element names joined by '+' */
            const char *s = h->value;
            long col = h->col;
            while (*s) {
                char name[NAME_MAX_LEN + 1];
                size_t n = strcspn(s, "+");
                if (n == 0 || n > NAME_MAX_LEN) {
                    set_error_at(p, PTD_ERR_PARSE, h->line, col,
                                 "option output_torque: expected element names joined by '+'");
                    return -1;
                }
                memcpy(name, s, n);
                name[n] = '\0';
                id = name_id(p, name, NM_ELEMENT);
                if (id <= 0) {
                    set_error_at(p, PTD_ERR_PARSE, h->line, col, "option output_torque: unknown element '%s'", name);
                    return -1;
                }
                s += n;
                col += (long)n;
                if (*s == '+') {
                    s++;
                    col++;
                    if (*s == '\0') {
                        set_error_at(p, PTD_ERR_PARSE, h->line, col,
                                     "option output_torque: expected an element name after '+'");
                        return -1;
                    }
                }
            }
        }
    }
    return 0;
}

/* ------------------------------------------------------------------ driver */

static int ensure_model(parser *p)
{
    ptd_status st;
    if (p->m != NULL) return 0;
    p->options_closed = 1;
    st = ptd_model_create(&p->def, &p->m);
    if (st < 0 || p->m == NULL) {
        char why[256];
        ptd_model_destroy(p->m);
        p->m = NULL;
        /* the settings from the caller and the file's options together: say which one is wrong */
        if (ptd_model_def_check(&p->def, why, (int)sizeof why) == PTD_OK) strcpy(why, ptd_status_string(st < 0 ? st : PTD_ERR_NOMEM));
        set_error_at(p, st < 0 ? st : PTD_ERR_NOMEM, ERR_TOK(p, 0), "cannot create the model: %s", why);
        return -1;
    }
    return 0;
}

static int do_line(parser *p)
{
    char buf[48];
    int r;
    if (p->t[0].kind != T_WORD) return expected(p, 0, "a component keyword");
    if (split_items(p) != 0) return -1;
    if (tok_is(p, 0, "option")) return do_option(p);
    if (ensure_model(p) != 0) return -1;
    if (tok_is(p, 0, "body")) {
        r = do_body(p);
    } else if (tok_is(p, 0, "joint") || tok_is(p, 0, "spring") || tok_is(p, 0, "damper")) {
        r = do_pair(p, tok_is(p, 0, "joint") ? "joint" : tok_is(p, 0, "spring") ? "spring" : "damper");
    } else if (tok_is(p, 0, "gear")) {
        r = do_gear(p);
    } else if (tok_is(p, 0, "planetary")) {
        r = do_planetary(p);
    } else if (tok_is(p, 0, "clutch")) {
        r = do_clutch(p, 0);
    } else if (tok_is(p, 0, "brake")) {
        r = do_clutch(p, 1);
    } else if (tok_is(p, 0, "one_way_clutch")) {
        r = do_one_way(p);
    } else if (tok_is(p, 0, "source")) {
        r = do_source(p);
    } else if (tok_is(p, 0, "engine")) {
        r = do_engine(p);
    } else if (tok_is(p, 0, "torque_converter")) {
        r = do_converter(p);
    } else if (tok_is(p, 0, "vehicle")) {
        r = do_vehicle(p);
    } else if (tok_is(p, 0, "load")) {
        r = do_load(p);
    } else if (tok_is(p, 0, "speed_torque")) {
        r = do_speed_torque(p);
    } else if (tok_is(p, 0, "input")) {
        r = do_input(p);
    } else {
        tok_text(p, &p->t[0], buf, 40);
        set_error_at(p, PTD_ERR_PARSE, ERR_TOK(p, 0), "unknown component '%s'", buf);
        r = -1;
    }
    return r;
}

static void copy_message(char *message, int message_size, const char *text)
{
    int i;
    if (message == NULL || message_size <= 0) return;
    for (i = 0; text[i] && i < message_size - 1; i++) message[i] = text[i];
    message[i] = '\0';
}

ptd_status ptd_load_text_ex(const char *text, long length, const char *origin, const ptd_model_def *def,
                            ptd_load_extra *extra, ptd_model **out, char *message, int message_size)
{
    parser *p;
    ptd_status st;
    if (message != NULL && message_size > 0) message[0] = '\0';
    if (out == NULL) {
        copy_message(message, message_size, "ptd_model_load: out is NULL");
        return PTD_ERR_ARGUMENT;
    }
    *out = NULL;
    if (text == NULL || length < 0) {
        copy_message(message, message_size, "ptd_model_load: text is NULL");
        return PTD_ERR_ARGUMENT;
    }
    p = (parser *)calloc(1, sizeof(parser));
    if (p == NULL) {
        copy_message(message, message_size, "ptd_model_load: out of memory");
        return PTD_ERR_NOMEM;
    }
    p->s = text;
    p->n = length;
    p->line = 1;
    p->col = 1;
    p->origin = origin ? origin : "<string>";
    p->status = PTD_OK;
    p->def = def ? *def : ptd_default_model_def();
    p->extra = extra ? extra : &p->local_extra;
    p->extra->n_host_options = 0;
    for (;;) {
        int r = read_line(p);
        if (r <= 0) break;
        r = p->nt > 1 ? do_line(p) : 0;
        scratch_free(p);
        if (r != 0) break;
    }
    if (p->status == PTD_OK) {
        p->nt = 0;
        if (push_tok(p, T_END, p->n, 0, p->line, 1) == 0 && ensure_model(p) == 0) check_host_options(p);
    }
    scratch_free(p);
    st = p->status;
    if (st != PTD_OK) {
        copy_message(message, message_size, p->err);
        ptd_model_destroy(p->m);
        p->m = NULL;
        p->extra->n_host_options = 0;
    } else {
        *out = p->m;
    }
    free(p->t);
    free(p);
    return st;
}

ptd_status ptd_load_file_ex(const char *path, const ptd_model_def *def, ptd_load_extra *extra, ptd_model **out,
                            char *message, int message_size)
{
    FILE *f;
    char *buf = NULL;
    long len = 0, cap = 0;
    ptd_status st;
    char msg[ERR_SIZE];
    char shown[200];
    if (out != NULL) *out = NULL;
    if (path == NULL || out == NULL) {
        copy_message(message, message_size, "ptd_model_load_file: path or out is NULL");
        return PTD_ERR_ARGUMENT;
    }
    strncpy(shown, path, sizeof shown - 1);
    shown[sizeof shown - 1] = '\0';
    f = fopen(path, "rb");
    if (f == NULL) {
        sprintf(msg, "%s: cannot open: %.200s", shown, strerror(errno));
        copy_message(message, message_size, msg);
        return PTD_ERR_IO;
    }
    for (;;) {
        size_t got;
        if (len == cap) {
            char *nb;
            if (cap >= MAX_FILE_BYTES) {
                sprintf(msg, "%s: file too large (more than %ld bytes)", shown, MAX_FILE_BYTES);
                copy_message(message, message_size, msg);
                free(buf);
                fclose(f);
                return PTD_ERR_IO;
            }
            cap = cap ? cap * 2 : 65536;
            nb = (char *)realloc(buf, (size_t)cap + 1);
            if (nb == NULL) {
                free(buf);
                fclose(f);
                copy_message(message, message_size, "ptd_model_load_file: out of memory");
                return PTD_ERR_NOMEM;
            }
            buf = nb;
        }
        got = fread(buf + len, 1, (size_t)(cap - len), f);
        len += (long)got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        sprintf(msg, "%s: read error", shown);
        copy_message(message, message_size, msg);
        free(buf);
        fclose(f);
        return PTD_ERR_IO;
    }
    fclose(f);
    st = ptd_load_text_ex(buf, len, path, def, extra, out, message, message_size);
    free(buf);
    return st;
}

const char *ptd_load_host_option(const ptd_load_extra *extra, const char *key)
{
    int k;
    if (extra == NULL || key == NULL) return NULL;
    for (k = 0; k < extra->n_host_options && k < PTD_HOST_OPTIONS_MAX; k++)
        if (strcmp(extra->host_options[k].key, key) == 0) return extra->host_options[k].value;
    return NULL;
}

ptd_status ptd_model_load_file(const char *path, const ptd_model_def *def, ptd_model **out, char *message,
                               int message_size)
{
    return ptd_load_file_ex(path, def, NULL, out, message, message_size);
}

ptd_status ptd_model_load_string(const char *text, const char *origin, const ptd_model_def *def, ptd_model **out,
                                 char *message, int message_size)
{
    if (text == NULL) {
        if (out != NULL) *out = NULL;
        copy_message(message, message_size, "ptd_model_load_string: text is NULL");
        return PTD_ERR_ARGUMENT;
    }
    return ptd_load_text_ex(text, (long)strlen(text), origin, def, NULL, out, message, message_size);
}
