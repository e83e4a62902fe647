/* Fault injection for the tests: a full disk.
 *
 * Loaded with LD_PRELOAD, it lets a process write VTS_FAULT_BUDGET bytes in total to files whose
 * path contains VTS_FAULT_DIR, and fails every later write to such files with ENOSPC, as a disk
 * that another process filled would.  Reads, renames and deletions work as usual.  The writes
 * that HDF5 (pwrite), Python (write) and shutil (sendfile, copy_file_range) use are covered.
 * With VTS_FAULT_REPORT set to a file name, the number of bytes written to the fault directory
 * is written there at exit (to size the budgets of later runs).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

static long long budget = -2; /* -2: not read yet, -1: no limit */
static long long written = 0;
static const char *dir = NULL;

__attribute__((destructor)) static void report(void) {
    const char *r = getenv("VTS_FAULT_REPORT");
    if (!r) return;
    FILE *fh = fopen(r, "w");
    if (fh) { fprintf(fh, "%lld\n", written); fclose(fh); }
}

static void setup(void) {
    if (budget != -2) return;
    const char *b = getenv("VTS_FAULT_BUDGET");
    dir = getenv("VTS_FAULT_DIR");
    budget = (b && dir) ? atoll(b) : -1;
    if (budget < 0 && dir && getenv("VTS_FAULT_REPORT")) budget = -3; /* count only */
}

/* 1 when fd is a file under the fault directory. */
static int in_dir(int fd) {
    char link[64], path[4096];
    snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
    ssize_t len = readlink(link, path, sizeof path - 1);
    if (len <= 0) return 0;
    path[len] = 0;
    return strstr(path, dir) != NULL;
}

/* 1 when fd is a file under the fault directory and the budget does not cover n more bytes. */
static int refuse(int fd, size_t n) {
    setup();
    if (budget == -1 || budget == -2) return 0;
    if (!in_dir(fd)) return 0;
    if (budget == -3) { written += (long long)n; return 0; }
    if ((long long)n > budget) { budget = 0; errno = ENOSPC; return 1; }
    budget -= (long long)n;
    written += (long long)n;
    return 0;
}

#define REAL(name, ret, ...) \
    static ret (*real_##name)(__VA_ARGS__) = NULL; \
    if (!real_##name) real_##name = (ret (*)(__VA_ARGS__))dlsym(RTLD_NEXT, #name);

ssize_t write(int fd, const void *buf, size_t n) {
    REAL(write, ssize_t, int, const void *, size_t)
    if (refuse(fd, n)) return -1;
    return real_write(fd, buf, n);
}

ssize_t pwrite(int fd, const void *buf, size_t n, off_t off) {
    REAL(pwrite, ssize_t, int, const void *, size_t, off_t)
    if (refuse(fd, n)) return -1;
    return real_pwrite(fd, buf, n, off);
}

ssize_t pwrite64(int fd, const void *buf, size_t n, off_t off) {
    REAL(pwrite64, ssize_t, int, const void *, size_t, off_t)
    if (refuse(fd, n)) return -1;
    return real_pwrite64(fd, buf, n, off);
}

static size_t iov_bytes(const struct iovec *iov, int cnt) {
    size_t n = 0;
    for (int i = 0; i < cnt; i++) n += iov[i].iov_len;
    return n;
}

ssize_t writev(int fd, const struct iovec *iov, int cnt) {
    REAL(writev, ssize_t, int, const struct iovec *, int)
    if (refuse(fd, iov_bytes(iov, cnt))) return -1;
    return real_writev(fd, iov, cnt);
}

ssize_t pwritev(int fd, const struct iovec *iov, int cnt, off_t off) {
    REAL(pwritev, ssize_t, int, const struct iovec *, int, off_t)
    if (refuse(fd, iov_bytes(iov, cnt))) return -1;
    return real_pwritev(fd, iov, cnt, off);
}

/* Python's shutil asks sendfile for a large block and loops over what it gets: cut the request
 * to the budget left (the disk fills in the middle of the copy) and count what was copied. */
static ssize_t copied(int out, size_t n, ssize_t (*call)(size_t, void *), void *ctx) {
    setup();
    int mine = budget != -1 && budget != -2 && in_dir(out);
    if (mine && budget >= 0) {
        if (budget == 0) { errno = ENOSPC; return -1; }
        if ((long long)n > budget) n = (size_t)budget;
    }
    ssize_t got = call(n, ctx);
    if (mine && got > 0) {
        written += got;
        if (budget >= 0) budget -= got;
    }
    return got;
}

struct sf { int out, in; off_t *off; };

static ssize_t do_sendfile(size_t n, void *ctx) {
    REAL(sendfile, ssize_t, int, int, off_t *, size_t)
    struct sf *a = ctx;
    return real_sendfile(a->out, a->in, a->off, n);
}

static ssize_t do_sendfile64(size_t n, void *ctx) {
    REAL(sendfile64, ssize_t, int, int, off_t *, size_t)
    struct sf *a = ctx;
    return real_sendfile64(a->out, a->in, a->off, n);
}

ssize_t sendfile(int out, int in, off_t *off, size_t n) {
    struct sf a = {out, in, off};
    return copied(out, n, do_sendfile, &a);
}

ssize_t sendfile64(int out, int in, off_t *off, size_t n) {
    struct sf a = {out, in, off};
    return copied(out, n, do_sendfile64, &a);
}

ssize_t copy_file_range(int in, off_t *off_in, int out, off_t *off_out, size_t n, unsigned int flags) {
    REAL(copy_file_range, ssize_t, int, off_t *, int, off_t *, size_t, unsigned int)
    if (refuse(out, n)) return -1;
    return real_copy_file_range(in, off_in, out, off_out, n, flags);
}
