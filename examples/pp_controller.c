/* Pure pursuit (the paper's Eq. 39, delta = atan(2 l e / ld^2)) as a separate program: a
 * controller for parksuite's line protocol, version 1 (docs/protocol.md), in one C file with
 * no library beyond libc and libm.
 *
 *   make -C examples            (builds examples/pp_controller with the system compiler)
 *   parksuite track --scenario paper --sim mujoco --controller exec:examples/pp_controller
 *
 * Each line on stdin is one JSON object; each answer is one line on stdout. The fields read
 * here are few and flat, so a small scanner (find the key, strtod the number) serves; a
 * controller in a language with a JSON library would use that instead.
 *
 * The law is parksuite.control.pure_pursuit's: the preview point lies |ld| ahead of the nearest
 * reference sample along the path (past the end, on the final tangent), e is its lateral
 * offset in the car frame, and the speed is the reference profile's (speed_ref_mps). The
 * preview distance is the option "ld" (m; default 0.5, the paper's |ld|). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROTOCOL 1

static double *path_s, *path_x, *path_y;
static long path_n;
static double wheelbase_m, max_steer_rad, ld_m = 0.5;

/* The text just after "key": in line (a key's first occurrence), or NULL. */
static const char *after_key(const char *line, const char *key) {
    char pattern[64];
    snprintf(pattern, sizeof pattern, "\"%s\"", key);
    const char *p = strstr(line, pattern);
    if (!p) return NULL;
    p += strlen(pattern);
    while (*p == ' ') p++;
    if (*p != ':') return NULL;
    p++;
    while (*p == ' ') p++;
    return p;
}

static int number(const char *line, const char *key, double *out) {
    const char *p = after_key(line, key);
    char *end;
    if (!p) return 0;
    *out = strtod(p, &end);
    return end != p;
}

/* The array of numbers under key, into a fresh buffer; its length, or -1. */
static long array(const char *line, const char *key, double **out) {
    const char *p = after_key(line, key);
    long n = 0, cap = 256;
    if (!p || *p != '[') return -1;
    p++;
    double *v = malloc(cap * sizeof *v);
    while (*p && *p != ']') {
        char *end;
        double x = strtod(p, &end);
        if (end == p) break;
        if (n == cap) v = realloc(v, (cap *= 2) * sizeof *v);
        v[n++] = x;
        p = end;
        while (*p == ' ' || *p == ',') p++;
    }
    *out = v;
    return n;
}

static int is_type(const char *line, const char *type) {
    const char *p = after_key(line, "type");
    size_t k = strlen(type);
    return p && *p == '"' && strncmp(p + 1, type, k) == 0 && p[1 + k] == '"';
}

/* The path's point at arc length s (uniform samples; past the end, the final tangent). */
static void point_at(double s, double *px, double *py) {
    double length = path_s[path_n - 1];
    if (s > length) {
        double tx = path_x[path_n - 1] - path_x[path_n - 2];
        double ty = path_y[path_n - 1] - path_y[path_n - 2];
        double norm = hypot(tx, ty), over = s - length;
        *px = path_x[path_n - 1] + over * tx / norm;
        *py = path_y[path_n - 1] + over * ty / norm;
        return;
    }
    double ds = path_s[1] - path_s[0];
    double u = s / ds;
    if (u < 0) u = 0;
    if (u > path_n - 1) u = path_n - 1;
    long i = (long)u;
    if (i > path_n - 2) i = path_n - 2;
    double w = u - i;
    *px = path_x[i] + w * (path_x[i + 1] - path_x[i]);
    *py = path_y[i] + w * (path_y[i + 1] - path_y[i]);
}

static void segment(const char *line) {
    free(path_s);
    free(path_x);
    free(path_y);
    path_n = array(line, "s_m", &path_s);
    if (array(line, "x_m", &path_x) != path_n || array(line, "y_m", &path_y) != path_n ||
        path_n < 2 || !number(line, "wheelbase_m", &wheelbase_m) ||
        !number(line, "max_steer_rad", &max_steer_rad)) {
        fprintf(stderr, "pp_controller: a segment without its path or vehicle\n");
        exit(3);
    }
    double ld;
    ld_m = number(line, "ld", &ld) ? fabs(ld) : 0.5;
    printf("{\"type\":\"ready\"}\n");
}

static void step(const char *line) {
    double x, y, yaw, s, speed;
    if (!number(line, "x_m", &x) || !number(line, "y_m", &y) || !number(line, "yaw_rad", &yaw)
        || !number(line, "s_m", &s) || !number(line, "speed_ref_mps", &speed)) {
        fprintf(stderr, "pp_controller: a step without its state\n");
        exit(3);
    }
    double px, py;
    point_at(s + ld_m, &px, &py);
    double dx = px - x, dy = py - y;
    double e = -sin(yaw) * dx + cos(yaw) * dy;
    double delta = atan(2.0 * wheelbase_m * e / (ld_m * ld_m));
    if (delta > max_steer_rad) delta = max_steer_rad;
    if (delta < -max_steer_rad) delta = -max_steer_rad;
    printf("{\"steer_rad\":%.17g,\"speed_mps\":%.17g,\"status\":\"ok\"}\n", delta, speed);
}

int main(void) {
    char *line = NULL;
    size_t cap = 0;
    while (getline(&line, &cap, stdin) > 0) {
        if (is_type(line, "hello")) {
            double version;
            if (!number(line, "protocol", &version) || version != PROTOCOL)
                fprintf(stderr, "pp_controller: the suite speaks another protocol\n");
            printf("{\"type\":\"hello\",\"protocol\":%d,\"name\":\"pure-pursuit-c\","
                   "\"roles\":[\"controller\"]}\n", PROTOCOL);
        } else if (is_type(line, "segment")) {
            segment(line);
        } else if (is_type(line, "step")) {
            step(line);
        } else {
            fprintf(stderr, "pp_controller: unknown message\n");
            return 2;
        }
        fflush(stdout);
    }
    free(line);
    return 0;
}
