/* Scene text to a cJSON tree: polmc_scene_read_file() and
 * polmc_scene_parse(), strict JSON, and a malformed text's error at its
 * line and column with the reason. */
#include "scene/scene_json.h"
#include "scene/schema.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- reading a file ------------------------------------------------------------ */

/* The whole stream, NUL-terminated; NULL (errno set) on a read error. */
static char *slurp(FILE *f, size_t *len)
{
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        n += fread(buf + n, 1, cap - 1 - n, f);
        if (ferror(f)) break;
        if (feof(f)) {
            buf[n] = '\0';
            *len = n;
            return buf;
        }
        if (n == cap - 1) {
            char *bigger = cap < ((size_t)-1) / 2 ? realloc(buf, cap * 2) : NULL;
            if (!bigger) errno = ENOMEM;
            if (!bigger) break;
            buf = bigger;
            cap *= 2;
        }
    }
    int saved = errno;
    free(buf);
    errno = saved ? saved : EIO;
    return NULL;
}

/* Where is a text that cJSON rejected wrong?  cJSON's own error offset is
 * sometimes one byte late (a bad object key) and says nothing of the cause,
 * so the text is scanned again by this strict RFC 8259 recogniser, which
 * stops at the first byte that cannot continue a JSON text.  It returns the
 * offset and a short reason, or len and NULL when it finds nothing wrong
 * (then cJSON's offset stands). */
#define JSON_MAX_DEPTH CJSON_NESTING_LIMIT

static size_t scan_string(const char *t, size_t n, size_t i, const char **why)
{
    for (i++; i < n; i++) {
        unsigned char c = (unsigned char)t[i];
        if (c == '"') return i + 1;
        if (c < 0x20) {
            *why = "control character in a string";
            return i;
        }
        if (c == '\\') {
            if (++i >= n) break;
            if (t[i] == 'u') {
                for (int k = 0; k < 4; k++)
                    if (++i >= n || !isxdigit((unsigned char)t[i])) {
                        *why = "bad \\u escape";
                        return i < n ? i : n;
                    }
            } else if (!strchr("\"\\/bfnrt", t[i]) || t[i] == '\0') {
                *why = "bad escape in a string";
                return i;
            }
        }
    }
    *why = "unterminated string";
    return n;
}

static size_t scan_number(const char *t, size_t n, size_t i, const char **why)
{
    if (t[i] == '-') i++;
    if (i < n && t[i] == '0') i++;
    else if (i < n && isdigit((unsigned char)t[i])) while (i < n && isdigit((unsigned char)t[i])) i++;
    else goto bad;
    if (i < n && t[i] == '.') {
        if (++i >= n || !isdigit((unsigned char)t[i])) goto bad;
        while (i < n && isdigit((unsigned char)t[i])) i++;
    }
    if (i < n && (t[i] == 'e' || t[i] == 'E')) {
        if (++i < n && (t[i] == '+' || t[i] == '-')) i++;
        if (i >= n || !isdigit((unsigned char)t[i])) goto bad;
        while (i < n && isdigit((unsigned char)t[i])) i++;
    }
    return i;
bad:
    *why = "bad number";
    return i;
}

static size_t json_error_at(const char *t, size_t n, const char **why)
{
    enum { VALUE, VALUE_OR_END, KEY, KEY_OR_END, COLON, AFTER } st = VALUE;
    char stack[JSON_MAX_DEPTH + 1];
    int depth = 0;
    size_t i = 0;
    *why = NULL;
    if (n >= 3 && memcmp(t, "\xEF\xBB\xBF", 3) == 0) i = 3;  /* cJSON skips a BOM too */
    for (;;) {
        while (i < n && strchr(" \t\r\n", t[i]) && t[i]) i++;
        if (i >= n) {
            if (st == AFTER && depth == 0) return n;
            *why = "unexpected end of file";
            return n;
        }
        char c = t[i];
        size_t j;
        switch (st) {
        case VALUE:
        case VALUE_OR_END:
            if (st == VALUE_OR_END && c == ']') {
                depth--, i++, st = AFTER;
                break;
            }
            if (c == '{' || c == '[') {
                if (depth == JSON_MAX_DEPTH) {
                    *why = "nested too deeply";
                    return i;
                }
                stack[depth++] = c;
                i++;
                st = c == '{' ? KEY_OR_END : VALUE_OR_END;
                break;
            }
            if (c == '"') j = scan_string(t, n, i, why);
            else if (c == '-' || isdigit((unsigned char)c)) j = scan_number(t, n, i, why);
            else {
                static const char *const lit[] = { "true", "false", "null" };
                j = i;
                for (int k = 0; k < 3; k++) {
                    size_t l = strlen(lit[k]);
                    if (n - i >= l && memcmp(t + i, lit[k], l) == 0) j = i + l;
                }
                if (j == i) *why = "expected a value";
            }
            if (*why) return j;
            i = j;
            st = AFTER;
            break;
        case KEY:
        case KEY_OR_END:
            if (st == KEY_OR_END && c == '}') {
                depth--, i++, st = AFTER;
                break;
            }
            if (c != '"') {
                *why = "expected a key in double quotes";
                return i;
            }
            j = scan_string(t, n, i, why);
            if (*why) return j;
            i = j;
            st = COLON;
            break;
        case COLON:
            if (c != ':') {
                *why = "expected ':'";
                return i;
            }
            i++;
            st = VALUE;
            break;
        case AFTER:
            if (depth == 0) {
                *why = "text after the end of the JSON value";
                return i;
            }
            if (c == ',') st = stack[depth - 1] == '{' ? KEY : VALUE;
            else if (c == (stack[depth - 1] == '{' ? '}' : ']')) depth--;
            else {
                *why = stack[depth - 1] == '{' ? "expected ',' or '}'" : "expected ',' or ']'";
                return i;
            }
            i++;
            break;
        }
    }
}

/* "path:line:col: malformed JSON: why near '...'" for a text cJSON rejected
 * at offset off (a NUL byte inside the text is reported as such). */
static void malformed(errbuf *e, const char *path, const char *text, size_t len, size_t off,
                      int nul)
{
    const char *why = "NUL byte in the text";
    if (!nul) {
        size_t at = json_error_at(text, len, &why);
        if (why) off = at;
        else why = "rejected by the parser";
    }
    long line = 1, col = 1;
    for (size_t i = 0; i < off && i < len; i++) {
        col++;
        if (text[i] == '\n') line++, col = 1;
    }
    char near[24];
    size_t k = 0;
    for (size_t i = off; i < len && k < sizeof near - 1 && isprint((unsigned char)text[i]); i++)
        near[k++] = text[i];
    near[k] = '\0';
    if (k) fail(e, NULL, "%s:%ld:%ld: malformed JSON: %s near '%s'", path, line, col, why, near);
    else fail(e, NULL, "%s:%ld:%ld: malformed JSON: %s", path, line, col, why);
}

cJSON *polmc_scene_parse(const char *text, size_t len, const char *name, char *err,
                         size_t errlen)
{
    errbuf e = { err, errlen };
    if (err && errlen) err[0] = '\0';
    if (!name) name = "scene";
    /* cJSON wants a NUL-terminated copy (its length-limited parser cannot
     * also insist on the end of the text); a NUL inside is an error. */
    const char *nul = memchr(text, '\0', len);
    if (nul) {
        malformed(&e, name, text, len, (size_t)(nul - text), 1);
        return NULL;
    }
    char *copy = malloc(len + 1);
    if (!copy) {
        fail(&e, name, "out of memory");
        return NULL;
    }
    memcpy(copy, text, len);
    copy[len] = '\0';
    /* Strict JSON: cJSON alone lets through raw control characters in
     * strings, bad \u escapes and numbers like "1.". */
    const char *why, *end = NULL;
    size_t bad = json_error_at(copy, len, &why);
    cJSON *root = why ? NULL : cJSON_ParseWithOpts(copy, &end, 1);
    if (why) malformed(&e, name, copy, len, bad, 0);
    else if (!root) malformed(&e, name, copy, len, end ? (size_t)(end - copy) : 0, 0);
    free(copy);
    return root;
}

cJSON *polmc_scene_read_file(const char *path, char *err, size_t errlen)
{
    errbuf e = { err, errlen };
    if (err && errlen) err[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f) {
        fail(&e, path, "cannot read: %s", strerror(errno));
        return NULL;
    }
    size_t len = 0;
    char *text = slurp(f, &len);
    int saved = errno;
    fclose(f);
    if (!text) {
        fail(&e, path, "cannot read: %s", strerror(saved));
        return NULL;
    }
    cJSON *root = polmc_scene_parse(text, len, path, err, errlen);
    free(text);
    return root;
}
