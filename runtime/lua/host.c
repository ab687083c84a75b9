/* Runs a recipe: a Lua 5.4 state with the embedded standard library, the run's
 * settings in the registry, outputs written to a staging folder beside the
 * output folder and committed as one set when the whole recipe succeeded.
 *
 * Stops: SIGINT, SIGTERM, SIGHUP and --timeout set one process-wide flag
 * (strata_request_stop), which C code polls in its loops. For Lua code the
 * handler arms a hook on the thread running now: strata's coroutine.resume
 * and coroutine.wrap keep track of it, so an endless loop in a coroutine
 * stops too. Once armed, the hook fires at every instruction and raises
 * again, so a pcall cannot swallow the stop. (A permanent count hook would
 * do the same at a price: Lua 5.4 then traps every instruction.)
 *
 * Memory: Lua allocates through a counting allocator; the Lua heap and what
 * the whole process holds are checked against --memory-cap.
 *
 * Outputs: the new folder is complete before it replaces the old one in a
 * single rename (renameat2 RENAME_EXCHANGE), so a kill at any moment leaves
 * either the old run's outputs or the new run's, never a mix. That
 * transaction is runtime/io/staging.c; the host only begins it, points S.out
 * at its staging folder, and commits or aborts it. */
#define _GNU_SOURCE
#include "lua/host.h"
#include "lua/lstrata.h"
#include "bridge/vdb.h"
#include "io/io.h"
#include "io/json.h"
#include "io/staging.h"
#include <lualib.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

extern const struct strata_embedded_module { const char *name, *chunkname, *source; size_t len; } strata_embedded_modules[];
void strata_lua_set_ctx(lua_State *L, strata_context *ctx);

static volatile sig_atomic_t stop_signal;   /* the signal that asked to stop, 0 if none */
static volatile sig_atomic_t timed_out;     /* SIGALRM: the --timeout passed */
static pthread_t main_thread;

/* From a signal handler: make the running Lua thread stop at its next
 * instruction (as lua.c does for its one thread). Only when the signal is
 * taken on the process's main thread, the one running Lua: a worker thread
 * must not touch the Lua state while it runs; there the flag alone is set, and
 * the next poll (a C loop, a strata call, a coroutine switch) arms the hook. */
static void hook_main_now(void);
static void arm_hook(lua_State *L);
static double timeout_seconds;

/* The progress display (below): 1 while an operation it shows runs in C.
 * Lua allocating again means the operation returned to the recipe. */
static atomic_int progress_active;
static void progress_lua_ran(void);

/* ---- Lua's heap, counted against the memory cap ---- */
typedef struct lua_heap {
    size_t used;        /* bytes Lua holds now */
    uint64_t cap;       /* the memory cap (0: none) */
    size_t since_check; /* bytes allocated since the process was last measured */
    size_t refused;     /* the size of the last allocation refused, for the message */
    char where[320];    /* the recipe's line when it was refused */
} lua_heap;

/* The Lua thread running now: the main thread, or the coroutine it (or a
 * coroutine) resumed. strata's coroutine.resume and coroutine.wrap keep it,
 * so a stop arms the hook on the thread that is actually looping. */
static lua_State *volatile running_state;

/* Notes the recipe line of a refused allocation: Lua raises memory errors
 * without a message handler, so this is the only chance to know it. Reading
 * the call stack does not allocate. */
static void note_refusal(lua_heap *h, size_t grow) {
    h->refused = grow;
    h->where[0] = 0;
    lua_Debug d;
    for (int level = 0; running_state && lua_getstack(running_state, level, &d); level++) {
        lua_getinfo(running_state, "Sl", &d);
        if (d.currentline > 0 && d.source[0] == '@' && strncmp(d.source, "@lua/strata/", 12) != 0) {
            snprintf(h->where, sizeof h->where, "%s:%d", d.source + 1, d.currentline);
            break;
        }
    }
    strata_request_stop(STRATA_STOP_MEMORY);
    arm_hook(running_state);
}

#define HEAP_CHECK_EVERY ((size_t)1 << 20)  /* measure the process every 1 MiB Lua allocates */
#define HEAP_MARGIN ((size_t)4 << 20)       /* stop this far below the cap, so the stop itself fits */

/* Lua requires that shrinking never fails. Growing is measured against the
 * cap: past cap - margin the run is asked to stop (the count hook then raises
 * the error at the recipe's line, within a thousand instructions, also inside
 * a pcall); an allocation that would pass the cap itself is refused (NULL: a
 * Lua memory error). The test failure switch applies through strata_realloc. */
static void *lua_alloc(void *ud, void *ptr, size_t osize, size_t nsize) {
    lua_heap *h = ud;
    size_t old = ptr ? osize : 0;
    if (nsize == 0) {
        strata_free(ptr);
        h->used -= old;
        return NULL;
    }
    if (nsize <= old) {
        void *p = realloc(ptr, nsize);
        if (!p) return ptr; /* keep the larger block: shrinking must not fail */
        h->used -= old - nsize;
        return p;
    }
    size_t grow = nsize - old;
    if (atomic_load_explicit(&progress_active, memory_order_relaxed)) progress_lua_ran();
    if (h->cap) {
        h->since_check += grow;
        if (h->used + grow > h->cap) {
            note_refusal(h, grow);
            return NULL;
        }
        if (h->since_check >= HEAP_CHECK_EVERY) {
            h->since_check = 0;
            double rss = (double)strata_memory_in_use();
            if (rss + (double)grow > (double)h->cap) {
                note_refusal(h, grow);
                return NULL;
            }
            if (rss + (double)grow + (double)HEAP_MARGIN > (double)h->cap) {
                strata_request_stop(STRATA_STOP_MEMORY);
                arm_hook(running_state);
            }
        }
    }
    void *p = strata_realloc(ptr, nsize);
    if (!p) return NULL;
    h->used += grow;
    return p;
}

/* Why the run stopped, into buf (no Lua allocation: also used after a memory error). */
static const char *stop_text(lua_State *L, int why, char *buf, size_t n) {
    char cap[32], used[32], rss[32];
    void *ud;
    lua_getallocf(L, &ud);
    const lua_heap *h = ud;
    switch (why) {
    case STRATA_STOP_TIMEOUT:
        snprintf(buf, n, "stopped: the --timeout of %g s passed; no outputs were written", timeout_seconds);
        break;
    case STRATA_STOP_MEMORY:
        if (h->refused)
            snprintf(buf, n, "stopped: Lua asked for %s more (at %s) while the run held %s; the memory cap is %s "
                             "(--memory-cap); no outputs were written",
                     strata_format_bytes((double)h->refused, used), h->where[0] ? h->where : "?",
                     strata_format_bytes((double)strata_memory_in_use(), rss), strata_format_bytes((double)h->cap, cap));
        else
            snprintf(buf, n, "stopped: the recipe's Lua data (%s) and the rest of the run (%s in all) reached the "
                             "memory cap of %s (--memory-cap); no outputs were written",
                     strata_format_bytes((double)h->used, used),
                     strata_format_bytes((double)strata_memory_in_use(), rss), strata_format_bytes((double)h->cap, cap));
        break;
    default:
        snprintf(buf, n, "interrupted by a signal; no outputs were written");
    }
    return buf;
}

/* The count hook, on every Lua thread: raises the stop at the recipe's line,
 * and re-arms at every instruction of this thread so pcall cannot hide it. */
static void watch_hook(lua_State *L, lua_Debug *ar) {
    int why = strata_stop_requested();
    if (!why) return;
    lua_sethook(L, watch_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
    /* raise only in Lua code: a call or return of a C function (the host's
     * own frames, the message handler) lets the next Lua instruction do it */
    if (lua_getinfo(L, "S", ar) && ar->what[0] == 'C') return;
    /* the innermost frame of the recipe, from level 0: in a hook, level 0 is
     * the function that was running */
    lua_Debug d;
    int found = 0;
    for (int level = 0; !found && lua_getstack(L, level, &d); level++) {
        lua_getinfo(L, "Sl", &d);
        if (d.currentline > 0 && d.source[0] == '@' && strncmp(d.source, "@lua/strata/", 12) != 0) {
            lua_pushfstring(L, "%s:%d: ", d.source + 1, d.currentline);
            found = 1;
        }
    }
    if (!found) lua_pushliteral(L, "");
    char buf[600];
    lua_pushstring(L, stop_text(L, why, buf, sizeof buf));
    lua_concat(L, 2);
    lua_error(L);
}

static void arm_hook(lua_State *L) {
    if (L) lua_sethook(L, watch_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
}

static void hook_main_now(void) {
    if (pthread_equal(pthread_self(), main_thread)) arm_hook(running_state);
}
static int forward_to_main(int sig);

/* ---- coroutines. Lua 5.4's hooks are per thread, and a count hook traps
 * every instruction (luaG_traceexec runs before each one: measured 2.6 times
 * slower on a Lua loop), so instead of a permanent count hook on every
 * coroutine, resume and wrap record which thread runs, and a stop arms the
 * hook on that thread at once; after a resume returns, the resumer is armed
 * too if a stop came meanwhile. The same semantics as lcorolib's. ---- */
static int resume_thread(lua_State *L, lua_State *co, int narg) {
    if (!lua_checkstack(co, narg)) {
        lua_pushliteral(L, "too many arguments to resume");
        return -1;
    }
    lua_xmove(L, co, narg);
    lua_State *prev = running_state;
    running_state = co;
    if (strata_stop_requested()) arm_hook(co);
    int nres = 0;
    int status = lua_resume(co, L, narg, &nres);
    running_state = prev;
    if (strata_stop_requested()) arm_hook(L);
    if (status == LUA_OK || status == LUA_YIELD) {
        if (!lua_checkstack(L, nres + 1)) {
            lua_pop(co, nres);
            lua_pushliteral(L, "too many results to resume");
            return -1;
        }
        lua_xmove(co, L, nres);
        return nres;
    }
    lua_xmove(co, L, 1); /* the error */
    return -1;
}

static int co_resume(lua_State *L) {
    lua_State *co = lua_tothread(L, 1);
    luaL_argexpected(L, co, 1, "coroutine");
    int r = resume_thread(L, co, lua_gettop(L) - 1);
    if (r < 0) {
        lua_pushboolean(L, 0);
        lua_insert(L, -2);
        return 2;
    }
    lua_pushboolean(L, 1);
    lua_insert(L, -(r + 1));
    return r + 1;
}

static int co_wrapped(lua_State *L) {
    lua_State *co = lua_tothread(L, lua_upvalueindex(1));
    int r = resume_thread(L, co, lua_gettop(L));
    if (r < 0) {
        int stat = lua_status(co);
        if (stat != LUA_OK && stat != LUA_YIELD) { /* an error in the coroutine: close its variables */
            stat = lua_resetthread(co);
            lua_xmove(co, L, 1);
        }
        if (stat != LUA_ERRMEM && lua_type(L, -1) == LUA_TSTRING) {
            luaL_where(L, 1);
            lua_insert(L, -2);
            lua_concat(L, 2);
        }
        return lua_error(L);
    }
    return r;
}

static int co_wrap(lua_State *L) {
    luaL_checktype(L, 1, LUA_TFUNCTION);
    lua_State *co = lua_newthread(L);
    lua_pushvalue(L, 1);
    lua_xmove(L, co, 1);
    lua_pushcclosure(L, co_wrapped, 1);
    return 1;
}

static void install_coroutines(lua_State *L) {
    if (lua_getglobal(L, "coroutine") == LUA_TTABLE) {
        lua_pushcfunction(L, co_resume);
        lua_setfield(L, -2, "resume");
        lua_pushcfunction(L, co_wrap);
        lua_setfield(L, -2, "wrap");
    }
    lua_pop(L, 1);
}

/* SIGINT, SIGTERM and SIGHUP stop the run cleanly (no outputs are committed);
 * a second signal ends the process at once (the next run removes what it left). */
/* A process-directed signal may be taken by any thread (TBB's, Embree's):
 * one taken elsewhere is passed on to the main thread, which runs Lua, so
 * the hook is armed there (pthread_kill is async-signal-safe). */
static int forward_to_main(int sig) {
    if (!running_state || pthread_equal(pthread_self(), main_thread)) return 0;
    pthread_kill(main_thread, sig);
    return 1;
}

static void on_stop_signal(int sig) {
    if (forward_to_main(sig)) return;
    signal(sig, SIG_DFL);
    if (!stop_signal) stop_signal = sig;
    strata_request_stop(STRATA_STOP_SIGNAL); /* long C loops poll this */
    hook_main_now();
}

/* --timeout: the first alarm asks the run to stop like a signal; if it has
 * not stopped 10 s later (a C call that cannot be interrupted, such as a
 * pathological pattern in Lua's string library), the process exits at once. */
static void on_alarm(int sig) {
    if (forward_to_main(sig)) return;
    if (!timed_out) {
        timed_out = 1;
        strata_request_stop(STRATA_STOP_TIMEOUT);
        hook_main_now();
        struct itimerval grace = {{0, 0}, {10, 0}};
        setitimer(ITIMER_REAL, &grace, NULL);
    } else {
        static const char msg[] = "strata: the run did not stop within 10 s of its --timeout; exiting at once "
                                  "(no outputs were committed)\n";
        ssize_t w = write(2, msg, sizeof msg - 1);
        (void)w;
        _exit(124);
    }
}

static int load_embedded(lua_State *L) {
    const struct strata_embedded_module *m = lua_touserdata(L, lua_upvalueindex(1));
    if (luaL_loadbufferx(L, m->source, m->len, m->chunkname, "t") != LUA_OK) return lua_error(L);
    lua_pushstring(L, m->name);
    lua_call(L, 1, 1);
    return 1;
}

void strata_lua_preload(lua_State *L) {
    luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_PRELOAD_TABLE);
    lua_pushcfunction(L, luaopen_strata_core);
    lua_setfield(L, -2, "strata.core");
    for (const struct strata_embedded_module *m = strata_embedded_modules; m->name; m++) {
        lua_pushlightuserdata(L, (void *)m);
        lua_pushcclosure(L, load_embedded, 1);
        lua_setfield(L, -2, m->name);
    }
    lua_pop(L, 1);
}

/* Message handler: the cause, then a traceback (Lua's lua.c msghandler). */
static const char PARAMS_SENTINEL = 'p';

/* 1 when the recipe failed on a bad command line (-p, --params): the library
 * set registry["strata.run"].usage_error. Read in the message handler, inside
 * the protected call (the lookup may allocate), and kept for the exit status. */
static int usage_failed;

static int usage_error(lua_State *L) {
    int r = 0;
    if (lua_getfield(L, LUA_REGISTRYINDEX, "strata.run") == LUA_TTABLE) {
        lua_getfield(L, -1, "usage_error");
        r = lua_toboolean(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    return r;
}

static int msghandler(lua_State *L) {
    /* `strata params`: S.params raised the sentinel once it listed them */
    lua_rawgetp(L, LUA_REGISTRYINDEX, &PARAMS_SENTINEL);
    if (!lua_isnil(L, -1) && lua_rawequal(L, 1, -1)) return 1;
    lua_pop(L, 1);
    usage_failed = usage_error(L);
    if (usage_failed && lua_type(L, 1) == LUA_TSTRING) return 1; /* a command-line mistake: no traceback */
    const char *msg = lua_tostring(L, 1);
    if (!msg) msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    luaL_traceback(L, L, msg, 1);
    return 1;
}

/* ---- the progress display. Operations report through strata_progress(ctx,
 * what, fraction) (runtime/core/context.c); this shows them on stderr.
 *
 * On a terminal: one bar line for the operation running now, redrawn by a
 * ticker thread ten times a second (name, bar, percentage, elapsed), shown
 * once an operation has run for PROGRESS_SHOW_AFTER (so quick ones do not
 * flicker), erased when it reports 1, when another begins and when the
 * recipe's Lua code runs again (its next allocation: many operations report
 * only their start). Every other write to the terminal goes through stderr
 * and stdout, which are replaced for the run by streams that erase the bar
 * first (fopencookie): S.log, warnings, notes, print() and the errors all
 * pass there, so the bar never mixes into a line. A line left unfinished
 * (no newline yet) holds the bar back until it ends.
 *
 * Not on a terminal: plain lines, only for operations that run longer than
 * PROGRESS_PLAIN_AFTER: a line when one passes 25, 50 or 75 % and one with
 * its time when it ends, so a log file gets at most four lines an operation.
 * Nothing with --quiet. ---- */
#define PROGRESS_SHOW_AFTER 0.3   /* s: a terminal bar for operations longer than this */
#define PROGRESS_PLAIN_AFTER 2.0  /* s: plain lines for operations longer than this */
#define PROGRESS_TICK_NS 100000000L /* the bar's redraw period: 10 per second */

enum { PROGRESS_OFF, PROGRESS_TERMINAL, PROGRESS_PLAIN };

static struct progress_display {
    int mode;
    pthread_mutex_t lock;
    pthread_cond_t wake;
    pthread_t ticker;
    int ticker_running, quit;
    char what[80];   /* the operation reported last ("" none) */
    double start;    /* when it began */
    double fraction; /* its last report, in [0, 1] */
    int known;       /* it reported a fraction above 0: a percentage can be shown */
    int quarters;    /* plain lines: quarters already printed */
    int shown;       /* terminal: the bar is on the screen now */
    int midline;     /* terminal: other output left a line unfinished */
    FILE *saved_err, *saved_out, *err, *out;
} prog = {.lock = PTHREAD_MUTEX_INITIALIZER, .wake = PTHREAD_COND_INITIALIZER};

static void write_fd(int fd, const char *buf, size_t n) {
    while (n) {
        ssize_t w = write(fd, buf, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return;
        buf += w;
        n -= (size_t)w;
    }
}

/* Under prog.lock. */
static void progress_erase(void) {
    if (!prog.shown) return;
    write_fd(2, "\r\033[K", 4);
    prog.shown = 0;
}

/* Under prog.lock: the bar of the current operation, cut to the terminal's width. */
static void progress_draw(double now) {
    struct winsize ws;
    int cols = ioctl(2, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 ? ws.ws_col : 80;
    char bar[32], tail[48], line[256];
    int bw = cols >= 70 ? 24 : cols >= 50 ? 12 : 0;
    double t = now - prog.start;
    if (prog.known) {
        int filled = (int)(prog.fraction * bw + 0.5);
        for (int i = 0; i < bw; i++) bar[i] = i < filled ? '#' : '-';
        snprintf(tail, sizeof tail, " %3d%%  %.1f s", (int)(prog.fraction * 100.0), t);
    } else { /* only its start reported: a block moving back and forth */
        int span = bw > 3 ? bw - 3 : 1, step = (int)(t * 10.0) % (2 * span);
        int at = step < span ? step : 2 * span - step;
        for (int i = 0; i < bw; i++) bar[i] = i >= at && i < at + 3 ? '=' : ' ';
        snprintf(tail, sizeof tail, "  %.1f s", t);
    }
    bar[bw] = 0;
    int n = bw ? snprintf(line, sizeof line, "\r%s [%s]%s", prog.what, bar, tail)
               : snprintf(line, sizeof line, "\r%s%s", prog.what, tail);
    if (n < 0) return;
    if (n > cols) n = cols; /* never wrap: \r must bring the cursor back to this line's start */
    if (n >= (int)sizeof line) n = (int)sizeof line - 1;
    write_fd(2, line, (size_t)n);
    write_fd(2, "\033[K", 3);
    prog.shown = 1;
}

/* Under prog.lock: the current operation is over (reported 1, replaced, or
 * Lua ran again). */
static void progress_end(double now) {
    if (!prog.what[0]) return;
    double t = now - prog.start;
    if (prog.mode == PROGRESS_TERMINAL) progress_erase();
    else if (t >= PROGRESS_PLAIN_AFTER && !strata_stop_requested())
        fprintf(stderr, "strata: %s: %.1f s\n", prog.what, t);
    prog.what[0] = 0;
    atomic_store(&progress_active, 0);
}

static int on_progress(void *user, const char *what, double fraction) {
    (void)user;
    if (!what) what = "working";
    if (!(fraction >= 0)) fraction = 0; /* NaN too */
    if (fraction > 1) fraction = 1;
    pthread_mutex_lock(&prog.lock);
    double now = strata_now();
    /* the same operation going on, or a new one (a call of the same one after
     * the recipe ran again is new: the name was cleared then) */
    int same = prog.what[0] && !strncmp(prog.what, what, sizeof prog.what - 1);
    if (!same) {
        progress_end(now);
        snprintf(prog.what, sizeof prog.what, "%s", what);
        prog.start = now;
        prog.known = 0;
        prog.quarters = 0;
    }
    prog.fraction = fraction;
    if (fraction > 0) prog.known = 1;
    atomic_store(&progress_active, 1);
    if (fraction >= 1) {
        progress_end(now);
    } else if (prog.mode == PROGRESS_PLAIN && now - prog.start >= PROGRESS_PLAIN_AFTER) {
        int q = (int)(fraction * 4.0);
        if (q > prog.quarters) {
            prog.quarters = q;
            fprintf(stderr, "strata: %s: %d%% after %.1f s\n", prog.what, q * 25, now - prog.start);
        }
    }
    pthread_mutex_unlock(&prog.lock);
    return 0;
}

/* From lua_alloc, on the thread running Lua: the operation has returned. */
static void progress_lua_ran(void) {
    pthread_mutex_lock(&prog.lock);
    progress_end(strata_now());
    pthread_mutex_unlock(&prog.lock);
}

static void *progress_ticker(void *arg) {
    (void)arg;
    pthread_mutex_lock(&prog.lock);
    while (!prog.quit) {
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_nsec += PROGRESS_TICK_NS;
        if (until.tv_nsec >= 1000000000L) { until.tv_sec++; until.tv_nsec -= 1000000000L; }
        pthread_cond_timedwait(&prog.wake, &prog.lock, &until);
        double now = strata_now();
        if (!prog.quit && prog.what[0] && !prog.midline && now - prog.start >= PROGRESS_SHOW_AFTER) progress_draw(now);
    }
    pthread_mutex_unlock(&prog.lock);
    return NULL;
}

/* The streams that stand in for stderr and stdout on a terminal: the bar is
 * erased before anything else is written. */
static ssize_t term_write(void *cookie, const char *buf, size_t n) {
    pthread_mutex_lock(&prog.lock);
    progress_erase();
    write_fd((int)(intptr_t)cookie, buf, n);
    if (n) prog.midline = buf[n - 1] != '\n';
    pthread_mutex_unlock(&prog.lock);
    return (ssize_t)n;
}

static FILE *term_stream(int fd, int buffering) {
    cookie_io_functions_t io = {NULL, term_write, NULL, NULL};
    FILE *f = fopencookie((void *)(intptr_t)fd, "w", io);
    if (f) setvbuf(f, NULL, buffering, buffering == _IONBF ? 0 : BUFSIZ);
    return f;
}

/* Before the Lua state exists (its io library keeps the stream pointers). */
static void progress_start(strata_context *ctx, int quiet) {
    prog.mode = quiet ? PROGRESS_OFF : isatty(2) ? PROGRESS_TERMINAL : PROGRESS_PLAIN;
    prog.what[0] = 0;
    prog.shown = prog.midline = prog.quit = prog.ticker_running = 0;
    prog.err = prog.out = NULL;
    atomic_store(&progress_active, 0);
    if (prog.mode == PROGRESS_OFF) return;
    if (prog.mode == PROGRESS_TERMINAL) {
        fflush(stderr);
        fflush(stdout);
        prog.err = term_stream(2, _IONBF);
        if (!prog.err) { prog.mode = PROGRESS_PLAIN; goto plain; }
        prog.saved_err = stderr;
        stderr = prog.err; /* glibc's stdio globals are plain variables, made to be set */
        if (isatty(1) && (prog.out = term_stream(1, _IOLBF))) {
            prog.saved_out = stdout;
            stdout = prog.out;
        }
        /* the ticker takes no signals: the stops go to the threads that run */
        sigset_t all, old;
        sigfillset(&all);
        pthread_sigmask(SIG_SETMASK, &all, &old);
        prog.ticker_running = pthread_create(&prog.ticker, NULL, progress_ticker, NULL) == 0;
        pthread_sigmask(SIG_SETMASK, &old, NULL);
    }
plain:
    strata_context_set_progress(ctx, on_progress, NULL);
}

/* After the Lua state is closed: the bar erased, the streams put back. */
static void progress_stop(strata_context *ctx) {
    strata_context_set_progress(ctx, NULL, NULL);
    if (prog.ticker_running) {
        pthread_mutex_lock(&prog.lock);
        prog.quit = 1;
        pthread_cond_signal(&prog.wake);
        pthread_mutex_unlock(&prog.lock);
        pthread_join(prog.ticker, NULL);
        prog.ticker_running = 0;
    }
    pthread_mutex_lock(&prog.lock);
    progress_end(strata_now());
    progress_erase();
    pthread_mutex_unlock(&prog.lock);
    if (prog.out) {
        fflush(prog.out);
        stdout = prog.saved_out;
        fclose(prog.out);
        prog.out = NULL;
    }
    if (prog.err) {
        fflush(prog.err);
        stderr = prog.saved_err;
        fclose(prog.err);
        prog.err = NULL;
    }
    prog.mode = PROGRESS_OFF;
}

/* Prints a message with the staging folder replaced by the output folder, so
 * errors name the place the user will look. */
static void print_message(const char *prefix, const char *msg, const char *staging, const char *out) {
    size_t sl = strlen(staging);
    fputs(prefix, stderr);
    for (const char *p = msg; *p;) {
        const char *hit = sl ? strstr(p, staging) : NULL;
        if (!hit) { fputs(p, stderr); break; }
        fwrite(p, 1, (size_t)(hit - p), stderr);
        fputs(out, stderr);
        p = hit + sl;
    }
    fputc('\n', stderr);
}

typedef struct warn_paths { const char *staging, *out; } warn_paths;

static void on_warn_paths(void *user, const char *msg) {
    warn_paths *w = user;
    print_message("strata: warning: ", msg, w->staging, w->out);
}

static void on_note_paths(void *user, const char *msg) {
    warn_paths *w = user;
    print_message("strata: note: ", msg, w->staging, w->out);
}


static char *recipe_name(const char *recipe) {
    const char *b = strrchr(recipe, '/');
    b = b ? b + 1 : recipe;
    size_t n = strlen(b);
    if (n > 4 && strcmp(b + n - 4, ".lua") == 0) n -= 4;
    char *r = malloc(n + 1);
    memcpy(r, b, n);
    r[n] = 0;
    return r;
}

/* ---- --params files. Every source (-p, a file) adds entries to the
 * overrides table that S.params reads (lua/strata/init.lua): key "a.b.2" ->
 * {value = text or typed value, origin = "FILE:LINE" / "FILE" / "-p a.b=x",
 * typed = true when the value has its own type (a .lua or .json file)}. The
 * sources are read in command-line order, so a later one replaces an earlier
 * one's entry: the last wins. ---- */

/* Pops a key and a value (key below) into the overrides table at index ov.
 * seen (0: none) is the table of keys this file set already: one file giving
 * a key twice is a mistake the order within the file would hide. Returns -1
 * on such a duplicate, with the key left on the stack for the message. */
static int add_override(lua_State *L, int ov, int seen, const char *origin, int typed) {
    if (seen) {
        lua_pushvalue(L, -2);
        if (lua_rawget(L, seen) != LUA_TNIL) { lua_pop(L, 2); return -1; }
        lua_pop(L, 1);
        lua_pushvalue(L, -2);
        lua_pushboolean(L, 1);
        lua_rawset(L, seen);
    }
    lua_createtable(L, 0, 3);
    lua_insert(L, -2);
    lua_setfield(L, -2, "value");
    lua_pushstring(L, origin);
    lua_setfield(L, -2, "origin");
    if (typed) { lua_pushboolean(L, 1); lua_setfield(L, -2, "typed"); }
    lua_rawset(L, ov);
    return 0;
}

/* Reads key.path=value lines (# comments, blank lines) into the overrides table
 * at the top of the stack, with the file and line kept for messages. */
static int read_params_file(lua_State *L, const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) { fprintf(stderr, "strata: %s: cannot open params file: %s\n", path, strerror(errno)); return -1; }
    int ov = lua_gettop(L);
    char line[4096];
    int n = 0;
    while (fgets(line, sizeof line, f)) {
        n++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        size_t len = strlen(p);
        while (len && (p[len - 1] == '\n' || p[len - 1] == '\r' || p[len - 1] == ' ')) p[--len] = 0;
        if (!*p || *p == '#') continue;
        char *eq = strchr(p, '=');
        if (!eq) { fprintf(stderr, "strata: %s:%d: expected key.path=value\n", path, n); fclose(f); return -1; }
        *eq = 0;
        char *k = p, *v = eq + 1;
        size_t kl = strlen(k);
        while (kl && (k[kl - 1] == ' ' || k[kl - 1] == '\t')) k[--kl] = 0;
        while (*v == ' ' || *v == '\t') v++;
        char origin[PATH_MAX + 16];
        snprintf(origin, sizeof origin, "%s:%d", path, n);
        lua_pushstring(L, k);
        lua_pushstring(L, v);
        add_override(L, ov, 0, origin, 0);
    }
    fclose(f);
    return 0;
}

static int ends_with(const char *s, const char *tail) {
    size_t n = strlen(s), t = strlen(tail);
    return n >= t && strcmp(s + n - t, tail) == 0;
}

/* A .lua params file runs with an empty _ENV and no string metatable, so it
 * can build a table and nothing else: no library, no file, no os. An
 * instruction budget ends an endless loop (the stop signals are not set up
 * yet while the file runs); the return hook keeps the line of the main
 * chunk's return, for a message about what it returned. */
#define PARAMS_LUA_HOOK_EVERY 100000 /* instructions between two budget checks */
#define PARAMS_LUA_BUDGET 1000       /* checks: 1e8 instructions, a fraction of a second */
static int params_hook_count, params_return_line;

static void params_hook(lua_State *L, lua_Debug *ar) {
    if (ar->event == LUA_HOOKCOUNT) {
        if (++params_hook_count > PARAMS_LUA_BUDGET) {
            /* in a hook, the running function is ar itself (level 0) */
            lua_getinfo(L, "Sl", ar);
            luaL_error(L, "%s:%d: the file runs too long for a table of parameters (an endless loop?)", ar->short_src,
                       ar->currentline);
        }
        return;
    }
    if (ar->event == LUA_HOOKRET && lua_getinfo(L, "Sl", ar) && strcmp(ar->what, "main") == 0)
        params_return_line = ar->currentline;
}

static const char *lua_kind(lua_State *L, int idx) {
    int t = lua_type(L, idx);
    return t == LUA_TNIL ? "nil" : lua_typename(L, t);
}

/* Adds the leaves of the table at index t under prefix ("" at the top):
 * string keys as they are, list items as their number (list.2). */
static int flatten_lua(lua_State *L, int t, const char *prefix, const char *path, int ov, int seen, int depth) {
    if (depth > 32) {
        fprintf(stderr, "strata: %s: '%.60s...' nests tables more than 32 deep (a table inside itself?)\n", path, prefix);
        return -1;
    }
    if (!lua_checkstack(L, 8)) { /* each level holds a key, a value and two names */
        fprintf(stderr, "strata: %s: tables nested too deep\n", path);
        return -1;
    }
    lua_pushnil(L);
    while (lua_next(L, t)) {
        /* the key's text, without converting the key in place (lua_next needs it) */
        const char *k;
        if (lua_type(L, -2) == LUA_TSTRING && lua_rawlen(L, -2) > 0) k = lua_pushfstring(L, "%s%s", prefix, lua_tostring(L, -2));
        else if (lua_isinteger(L, -2) && lua_tointeger(L, -2) >= 1)
            k = lua_pushfstring(L, "%s%I", prefix, (LUAI_UACINT)lua_tointeger(L, -2));
        else {
            fprintf(stderr, "strata: %s: a %s key in %s%.*s%s: parameter names are strings, list items whole numbers from 1\n",
                    path, lua_kind(L, -2), *prefix ? "'" : "the table", *prefix ? (int)strlen(prefix) - 1 : 0, prefix,
                    *prefix ? "'" : "");
            return -1;
        }
        int vt = lua_type(L, -2);
        if (vt == LUA_TTABLE) {
            lua_pushfstring(L, "%s.", k);
            int r = flatten_lua(L, lua_gettop(L) - 2, lua_tostring(L, -1), path, ov, seen, depth + 1);
            if (r) return r;
            lua_pop(L, 3); /* the prefix, the key, the value */
            continue;
        }
        if (vt == LUA_TNUMBER && !lua_isinteger(L, -2)) {
            double d = lua_tonumber(L, -2);
            if (d != d || d == HUGE_VAL || d == -HUGE_VAL) {
                fprintf(stderr, "strata: %s: '%s' is %s: a parameter is a finite number\n", path, k, d != d ? "NaN" : "infinite");
                return -1;
            }
        }
        if (vt != LUA_TNUMBER && vt != LUA_TBOOLEAN && vt != LUA_TSTRING) {
            fprintf(stderr, "strata: %s: '%s' is a %s: a parameter is a number, a boolean or a string\n", path, k, lua_kind(L, -2));
            return -1;
        }
        lua_pushvalue(L, -2);
        if (add_override(L, ov, seen, path, 1)) {
            fprintf(stderr, "strata: %s: '%s' is given twice\n", path, lua_tostring(L, -1));
            return -1;
        }
        lua_pop(L, 1); /* the value; the key stays for lua_next */
    }
    return 0;
}

static int read_params_lua(lua_State *L, const char *path) {
    int ov = lua_gettop(L);
    /* text only: a params file is never bytecode */
    if (luaL_loadfilex(L, path, "t") != LUA_OK) {
        fprintf(stderr, "strata: %s\n", lua_tostring(L, -1));
        lua_settop(L, ov);
        return -1;
    }
    lua_newtable(L); /* _ENV: no globals at all */
    lua_setupvalue(L, -2, 1);
    /* ("").rep and the other string methods: out of reach while it runs */
    lua_pushliteral(L, "");
    if (!lua_getmetatable(L, -1)) lua_pushnil(L);
    lua_remove(L, -2);
    lua_insert(L, ov + 1); /* below the chunk: the metatable to put back (or nil) */
    lua_pushliteral(L, "");
    lua_pushnil(L);
    lua_setmetatable(L, -2);
    lua_pop(L, 1);
    params_hook_count = 0;
    params_return_line = 0;
    lua_sethook(L, params_hook, LUA_MASKCOUNT | LUA_MASKRET, PARAMS_LUA_HOOK_EVERY);
    int rc = lua_pcall(L, 0, 1, 0);
    lua_sethook(L, NULL, 0, 0);
    lua_pushliteral(L, "");
    lua_pushvalue(L, ov + 1);
    lua_setmetatable(L, -2);
    lua_pop(L, 1);
    if (rc != LUA_OK) {
        fprintf(stderr, "strata: %s\n", lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "error in the parameters file");
        lua_settop(L, ov);
        return -1;
    }
    if (!lua_istable(L, -1)) {
        char line[32] = "";
        if (params_return_line > 0) snprintf(line, sizeof line, ":%d", params_return_line);
        fprintf(stderr, "strata: %s%s: the file must return a table of parameters (return { seed = 3 }), got %s%s\n",
                path, line, lua_isnil(L, -1) ? "" : "a ", lua_isnil(L, -1) ? "nothing (nil)" : lua_kind(L, -1));
        lua_settop(L, ov);
        return -1;
    }
    lua_newtable(L); /* the keys this file set */
    int r = flatten_lua(L, lua_gettop(L) - 1, "", path, ov, lua_gettop(L), 0);
    lua_settop(L, ov);
    return r;
}

/* Line and column (both from 1, the column in characters) of byte `at` of text. */
static void line_col(const char *text, size_t len, size_t at, int *line, int *col) {
    *line = 1;
    *col = 1;
    for (size_t i = 0; i < at && i < len; i++) {
        if (text[i] == '\n') { (*line)++; *col = 1; }
        else if (((unsigned char)text[i] & 0xC0) != 0x80) (*col)++; /* not a UTF-8 continuation byte */
    }
}

typedef struct json_src { const char *path, *text; size_t len; int ov, seen; } json_src;

static const char *json_kind(const strata_json *v) {
    switch (v->type) {
    case STRATA_JSON_NULL: return "null";
    case STRATA_JSON_BOOL: return "a boolean";
    case STRATA_JSON_NUMBER: return "a number";
    case STRATA_JSON_STRING: return "a string";
    case STRATA_JSON_ARRAY: return "an array";
    default: return "an object";
    }
}

/* Adds the leaves of v under the key at the top of the stack (popped). */
static int flatten_json(lua_State *L, const json_src *j, const strata_json *v) {
    int line, col;
    line_col(j->text, j->len, v->offset, &line, &col);
    const char *key = lua_tostring(L, -1);
    if (v->type == STRATA_JSON_OBJECT || v->type == STRATA_JSON_ARRAY) {
        for (size_t i = 0; i < v->length; i++) {
            if (v->type == STRATA_JSON_OBJECT) {
                if (!v->keys[i][0]) {
                    line_col(j->text, j->len, v->items[i].offset, &line, &col);
                    fprintf(stderr, "strata: %s:%d:%d: an empty name%s%s: parameter names are not empty\n", j->path, line, col,
                            *key ? " in " : "", key);
                    return -1;
                }
                lua_pushfstring(L, "%s%s%s", key, *key ? "." : "", v->keys[i]);
            } else {
                lua_pushfstring(L, "%s.%I", key, (LUAI_UACINT)(i + 1));
            }
            if (flatten_json(L, j, &v->items[i])) return -1;
        }
        lua_pop(L, 1);
        return 0;
    }
    if (v->type == STRATA_JSON_NULL) {
        fprintf(stderr, "strata: %s:%d:%d: '%s' is null: give a number, a boolean or a string (or leave it out for the default)\n",
                j->path, line, col, key);
        return -1;
    }
    if (v->type == STRATA_JSON_BOOL) lua_pushboolean(L, v->boolean);
    else if (v->type == STRATA_JSON_NUMBER) {
        /* a whole number stays one (seed 3 is shown as 3, not 3.0) */
        if (v->number == floor(v->number) && fabs(v->number) < 9007199254740992.0) lua_pushinteger(L, (lua_Integer)v->number);
        else lua_pushnumber(L, v->number);
    }
    else lua_pushlstring(L, v->string, v->length);
    char origin[PATH_MAX + 16];
    snprintf(origin, sizeof origin, "%s:%d", j->path, line);
    if (add_override(L, j->ov, j->seen, origin, 1)) {
        fprintf(stderr, "strata: %s:%d:%d: '%s' is given twice\n", j->path, line, col, lua_tostring(L, -1));
        return -1;
    }
    return 0;
}

#define PARAMS_JSON_MAX_BYTES ((size_t)64 << 20)

static int read_params_json(lua_State *L, strata_context *ctx, const char *path) {
    unsigned char *text = NULL;
    size_t len = 0;
    if (strata_read_file(ctx, path, PARAMS_JSON_MAX_BYTES, &text, &len) != STRATA_OK) {
        fprintf(stderr, "strata: %s (--params)\n", strata_last_error(ctx));
        return -1;
    }
    strata_json *root = NULL;
    if (strata_json_parse(ctx, path, (const char *)text, len, 0, &root) != STRATA_OK) {
        /* json.h's messages are "<what>: offset N: <message>": the offset as a line and column */
        const char *msg = strata_last_error(ctx);
        size_t pl = strlen(path);
        unsigned long long at;
        int used = 0;
        if (!strncmp(msg, path, pl) && sscanf(msg + pl, ": offset %llu: %n", &at, &used) == 1 && used > 0) {
            int line, col;
            line_col((const char *)text, len, (size_t)at, &line, &col);
            fprintf(stderr, "strata: %s:%d:%d: %s\n", path, line, col, msg + pl + used);
        } else {
            fprintf(stderr, "strata: %s\n", msg);
        }
        strata_free(text);
        return -1;
    }
    int r = 0;
    if (root->type != STRATA_JSON_OBJECT) {
        int line, col;
        line_col((const char *)text, len, root->offset, &line, &col);
        fprintf(stderr, "strata: %s:%d:%d: expected an object of parameters ({\"seed\": 3}), got %s\n", path, line, col,
                json_kind(root));
        r = -1;
    } else {
        json_src j = {path, (const char *)text, len, lua_gettop(L), 0};
        lua_newtable(L);
        j.seen = lua_gettop(L);
        lua_pushliteral(L, "");
        r = flatten_json(L, &j, root);
        lua_settop(L, j.ov);
    }
    strata_json_free(root);
    strata_free(text);
    return r;
}

/* A --params file by its name: FILE.lua, FILE.json, else key=value lines. */
static int read_params_source(lua_State *L, strata_context *ctx, const char *path) {
    FILE *f = fopen(path, "r"); /* one message for a missing file, whatever its kind */
    if (!f) { fprintf(stderr, "strata: %s: cannot open params file: %s\n", path, strerror(errno)); return -1; }
    fclose(f);
    if (ends_with(path, ".lua")) return read_params_lua(L, path);
    if (ends_with(path, ".json")) return read_params_json(L, ctx, path);
    return read_params_file(L, path);
}

/* The realpath of a path given on the command line, kept for the sandbox. */
static void add_read_root(char ***roots, int *n, const char *path) {
    char real[PATH_MAX];
    if (!path || !realpath(path, real)) return;
    *roots = realloc(*roots, (size_t)(*n + 1) * sizeof **roots);
    (*roots)[(*n)++] = strdup(real);
}

static int exit_status(void) {
    if (timed_out) return 124; /* as timeout(1) */
    if (stop_signal) return 128 + stop_signal;
    return 1;
}

typedef struct run_args {
    const strata_host_opts *o;
    strata_context *ctx;
    const char *name, *shown;
    const char *staging;   /* where S.out writes: the transaction's staging folder */
    const strata_sandbox *sb;
    int status; /* setup_state: non-zero when the command line was wrong */
    int rc;     /* run_recipe: the recipe's status */
} run_args;

/* The stage cache's folder for this run (absolute), or "" for none. */
static char cache_root[PATH_MAX];

/* --cache DIR (made absolute), or .strata-cache beside the output folder. */
static void choose_cache_root(const strata_host_opts *o, const char *out_real) {
    cache_root[0] = 0;
    if (o->no_cache || o->params_only) return;
    if (o->cache_dir && o->cache_dir[0]) {
        if (o->cache_dir[0] == '/') snprintf(cache_root, sizeof cache_root, "%s", o->cache_dir);
        else {
            char cwd[PATH_MAX];
            if (!getcwd(cwd, sizeof cwd)) return;
            snprintf(cache_root, sizeof cache_root, "%s/%s", cwd, o->cache_dir);
        }
        size_t n = strlen(cache_root);
        while (n > 1 && cache_root[n - 1] == '/') cache_root[--n] = 0;
        /* resolved (".." and symlinks), so the cache's own path checks
         * compare like with like: the folder is made first for realpath */
        char real[PATH_MAX];
        strata_cache_make_dirs(cache_root);
        if (realpath(cache_root, real)) snprintf(cache_root, sizeof cache_root, "%s", real);
        return;
    }
    if (!out_real || !out_real[0]) return;
    const char *slash = strrchr(out_real, '/');
    if (!slash) return;
    snprintf(cache_root, sizeof cache_root, "%.*s/.strata-cache", (int)(slash - out_real), out_real);
}

/* The Lua state's setup, in a protected call. */
static int setup_state(lua_State *L) {
    run_args *a = lua_touserdata(L, 1);
    const strata_host_opts *o = a->o;
    luaL_openlibs(L);
    strata_lua_text_only(L);
    install_coroutines(L);
    strata_lua_set_ctx(L, a->ctx);
    strata_lua_preload(L);
    strata_lua_set_sandbox(L, a->sb);
    /* a recipe's parts are found beside it, not in the working folder:
     * require "parts.rocks" is <recipe folder>/parts/rocks.lua (the sandbox's
     * require does the same on its own) */
    if (a->sb && a->sb->recipe_dir) {
        if (lua_getglobal(L, "package") == LUA_TTABLE) {
            lua_getfield(L, -1, "path");
            lua_pushfstring(L, "%s/?.lua;%s/?/init.lua;%s", a->sb->recipe_dir, a->sb->recipe_dir,
                            lua_isstring(L, -1) ? lua_tostring(L, -1) : "");
            lua_setfield(L, -3, "path");
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    if (o->sandbox) {
        strata_lua_push_sandbox_env(L);
        lua_pop(L, 1);
    }
    /* run settings for lua/strata: registry["strata.run"] */
    lua_createtable(L, 0, 10);
    lua_pushstring(L, o->recipe); lua_setfield(L, -2, "recipe");
    lua_pushstring(L, a->name); lua_setfield(L, -2, "name");
    lua_pushstring(L, a->shown); lua_setfield(L, -2, "out");
    lua_pushstring(L, a->staging); lua_setfield(L, -2, "staging");
    lua_pushboolean(L, o->preview); lua_setfield(L, -2, "preview");
    lua_pushboolean(L, o->quiet); lua_setfield(L, -2, "quiet");
    lua_pushboolean(L, o->sandbox); lua_setfield(L, -2, "sandboxed");
    lua_pushinteger(L, strata_context_threads(a->ctx)); lua_setfield(L, -2, "threads");
    if (cache_root[0]) { /* the stage cache (lua/strata/cache.lua, runtime/lua/l_cache.c) */
        lua_pushstring(L, cache_root);
        lua_pushvalue(L, -1);
        lua_setfield(L, LUA_REGISTRYINDEX, "strata.cache_root");
        lua_setfield(L, -2, "cache");
        double gib = o->cache_size_gib > 0 ? o->cache_size_gib : 4.0;
        lua_pushinteger(L, (lua_Integer)(gib * 1024 * 1024 * 1024)); lua_setfield(L, -2, "cache_cap");
    }
    if (o->params_only) {
        lua_pushboolean(L, 1); lua_setfield(L, -2, "params_only");
        lua_newtable(L);
        lua_pushvalue(L, -1);
        lua_rawsetp(L, LUA_REGISTRYINDEX, &PARAMS_SENTINEL);
        lua_setfield(L, -2, "params_sentinel");
    }
    lua_newtable(L);
    if (o->params_file && read_params_source(L, a->ctx, o->params_file)) a->status = 2;
    for (int i = 0; a->status == 0 && i < o->nparams; i++) {
        if (o->params_is_file && o->params_is_file[i]) { /* in command-line order: a later source wins */
            if (read_params_source(L, a->ctx, o->params[i])) a->status = 2;
            continue;
        }
        const char *kv = o->params[i], *eq = strchr(kv, '=');
        if (!eq || eq == kv) {
            fprintf(stderr, "strata: -p %s: expected key.path=value\n", kv);
            a->status = 2;
            break;
        }
        lua_pushlstring(L, kv, (size_t)(eq - kv));
        lua_createtable(L, 0, 2);
        lua_pushstring(L, eq + 1);
        lua_setfield(L, -2, "value");
        lua_pushfstring(L, "-p %s", kv);
        lua_setfield(L, -2, "origin");
        lua_settable(L, -3);
    }
    lua_setfield(L, -2, "overrides");
    lua_setfield(L, LUA_REGISTRYINDEX, "strata.run");
    if (o->on_file) { /* the files `strata watch` watches (l_sandbox.c's track) */
        lua_newtable(L);
        lua_setfield(L, LUA_REGISTRYINDEX, "strata.reads_all");
    }
    return 0;
}

/* Runs the recipe, then the library's finish (unused -p keys, previews), each
 * with the traceback handler; returns the error message when one failed. */
static int run_recipe(lua_State *L) {
    run_args *a = lua_touserdata(L, 1);
    lua_pushcfunction(L, msghandler);
    int base = lua_gettop(L);
    /* text chunks only: a recipe is never precompiled bytecode */
    int rc = luaL_loadfilex(L, a->o->recipe, "t");
    if (rc == LUA_OK && a->o->sandbox) {
        strata_lua_push_sandbox_env(L);
        if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
    }
    if (rc == LUA_OK) {
        lua_pushstring(L, a->o->recipe);
        rc = lua_pcall(L, 1, 0, base);
    }
    if (a->o->params_only) {
        lua_rawgetp(L, LUA_REGISTRYINDEX, &PARAMS_SENTINEL);
        int listed = rc != LUA_OK && lua_rawequal(L, -1, -2);
        lua_pop(L, 1);
        if (listed) { a->rc = LUA_OK; return 0; }
        if (rc == LUA_OK) {
            printf("%s declares no parameters (S.params)\n", a->o->recipe);
            a->rc = LUA_OK;
            return 0;
        }
        a->rc = rc;
        return 1;
    }
    if (rc == LUA_OK) {
        lua_getglobal(L, "require");
        lua_pushliteral(L, "strata");
        rc = lua_pcall(L, 1, 1, base);
        if (rc == LUA_OK) {
            lua_getfield(L, -1, "_finish");
            rc = lua_pcall(L, 0, 0, base);
        }
    }
    a->rc = rc;
    return rc == LUA_OK ? 0 : 1;
}

int strata_host_run(const strata_host_opts *o) {
    usage_failed = 0;
    strata_context *ctx = strata_context_new();
    if (!ctx) { fprintf(stderr, "strata: out of memory\n"); return 1; }
    strata_context_set_threads(ctx, o->threads);
    if (o->memory_cap_bytes > 0) strata_context_set_memory_cap(ctx, o->memory_cap_bytes);
    uint64_t cap = strata_context_memory_cap(ctx);
    uint64_t start_rss = strata_memory_in_use();
    if (o->memory_cap_bytes > 0 && start_rss >= cap) {
        char a[32], b[32];
        fprintf(stderr, "strata: --memory-cap: %s is below what strata holds before running anything (%s)\n",
                strata_format_bytes((double)cap, a), strata_format_bytes((double)start_rss, b));
        strata_context_release(ctx);
        return 2;
    }

    char *name = recipe_name(o->recipe);
    char given[PATH_MAX];
    if (o->out_dir) snprintf(given, sizeof given, "%s", o->out_dir);
    else snprintf(given, sizeof given, "out/%s", name);
    struct stat st;
    if (stat(o->recipe, &st) != 0 || !S_ISREG(st.st_mode)) {
        fprintf(stderr, "strata: %s: recipe not found (run from the repository root, or give a path)\n", o->recipe);
        free(name);
        strata_context_release(ctx);
        return 2;
    }
    /* the recipe's real folder: --out must not hold it, and the sandbox reads under it */
    char recipe_dir[PATH_MAX] = "";
    {
        char rr[PATH_MAX];
        if (realpath(o->recipe, rr)) {
            char *slash = strrchr(rr, '/');
            if (slash == rr) snprintf(recipe_dir, sizeof recipe_dir, "/");
            else if (slash) snprintf(recipe_dir, sizeof recipe_dir, "%.*s", (int)(slash - rr), rr);
        }
    }
    /* the output transaction (runtime/io/staging.c): --out checked, leftovers
     * of killed runs cleared, the staging folder made */
    strata_staging *tx = NULL;
    strata_status ts = strata_staging_begin(ctx, given, recipe_dir[0] ? recipe_dir : NULL, &tx);
    if (ts != STRATA_OK) {
        fprintf(stderr, "strata: %s\n", strata_last_error(ctx));
        free(name);
        strata_context_release(ctx);
        return ts == STRATA_ERR_INVALID ? 2 : 1; /* a refused --out is a wrong command line */
    }
    const char *staging = strata_staging_dir(tx);
    choose_cache_root(o, strata_staging_out(tx));
    /* messages name the folder as the user gave it */
    const char *shown = o->out_dir ? o->out_dir : given;
    warn_paths wp = {staging, shown}; /* valid while tx is: until the commit or abort below */
    strata_context_set_warn(ctx, on_warn_paths, &wp);
    if (!o->quiet) strata_context_set_note(ctx, on_note_paths, &wp);

    static lua_heap heap;
    memset(&heap, 0, sizeof heap);
    heap.cap = cap;
    stop_signal = 0;
    timed_out = 0;
    strata_clear_stop();

    /* the sandbox's view of the file system */
    char **roots = NULL;
    int nroots = 0;
    for (int i = 0; i < o->nallow_read; i++) add_read_root(&roots, &nroots, o->allow_read[i]);
    add_read_root(&roots, &nroots, o->params_file);
    for (int i = 0; i < o->nparams; i++) { /* a -p value that names an existing file may be read */
        if (o->params_is_file && o->params_is_file[i]) { add_read_root(&roots, &nroots, o->params[i]); continue; }
        const char *eq = strchr(o->params[i], '=');
        struct stat ps;
        if (eq && eq[1] && stat(eq + 1, &ps) == 0 && S_ISREG(ps.st_mode)) add_read_root(&roots, &nroots, eq + 1);
    }
    strata_sandbox sb = {o->sandbox, recipe_dir[0] ? recipe_dir : NULL, strata_staging_out(tx), staging,
                         (const char *const *)roots, nroots};
    run_args args = {o, ctx, name, shown, staging, &sb, 0, 0};

    int status = 0;
    progress_start(ctx, o->quiet || o->params_only);
    lua_State *L = lua_newstate(lua_alloc, &heap);
    if (!L) { fprintf(stderr, "strata: cannot create a Lua state (out of memory)\n"); status = 1; }
    if (L) {
        /* setting up allocates: protected, so running out of memory here is an
         * error message, never Lua's panic (abort) */
        lua_pushcfunction(L, setup_state);
        lua_pushlightuserdata(L, &args);
        if (lua_pcall(L, 1, 0, 0) != LUA_OK) {
            fprintf(stderr, "strata: cannot set up the Lua state: %s\n", lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "error");
            status = 1;
        } else if (args.status) {
            status = args.status;
        }
    }

    if (status == 0) {
        signal(SIGINT, on_stop_signal);
        signal(SIGTERM, on_stop_signal);
        signal(SIGHUP, on_stop_signal);
        /* `strata run ... | head`: a closed pipe makes writes fail (EPIPE)
         * instead of killing the run halfway, staging folder and all */
        signal(SIGPIPE, SIG_IGN);
        if (o->timeout_seconds > 0) {
            timeout_seconds = o->timeout_seconds;
            signal(SIGALRM, on_alarm);
            double whole = (double)(long)o->timeout_seconds;
            struct itimerval t = {{0, 0}, {(long)whole, (long)((o->timeout_seconds - whole) * 1e6)}};
            if (t.it_value.tv_sec == 0 && t.it_value.tv_usec == 0) t.it_value.tv_usec = 1;
            setitimer(ITIMER_REAL, &t, NULL);
        }
        main_thread = pthread_self();
        running_state = L;
        if (strata_stop_requested()) on_stop_signal(SIGINT); /* a signal before the handlers: stop now */
        lua_pushcfunction(L, run_recipe);
        lua_pushlightuserdata(L, &args);
        int rc = lua_pcall(L, 1, 1, 0); /* run_recipe returns the recipe's error, or nothing */
        if (rc == LUA_OK) rc = args.rc;
        int why = strata_stop_requested();
        /* no Lua allocation from here on: the state may be out of memory */
        char buf[900];
        const char *msg = NULL;
        if (rc == LUA_OK && why) { /* a pcall swallowed the stop: still no outputs */
            char t[600];
            snprintf(buf, sizeof buf, "%s: %s", o->recipe, stop_text(L, why, t, sizeof t));
            msg = buf;
            rc = LUA_ERRRUN;
        } else if (rc == LUA_ERRMEM) {
            char a[32], b[32], c[32];
            if (heap.refused)
                snprintf(buf, sizeof buf, "%s: Lua could not allocate %s more (it holds %s) under the memory cap of %s "
                                          "(--memory-cap); no outputs were written", heap.where[0] ? heap.where : o->recipe,
                         strata_format_bytes((double)heap.refused, c), strata_format_bytes((double)heap.used, a),
                         strata_format_bytes((double)heap.cap, b));
            else
                snprintf(buf, sizeof buf, "%s: out of memory; no outputs were written", o->recipe);
            msg = buf;
        } else if (rc != LUA_OK) {
            msg = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "error (the error object is not a string)";
        }
        running_state = NULL;
        lua_sethook(L, NULL, 0, 0);
        if (rc != LUA_OK) {
            print_message("strata: ", msg, staging, shown);
            status = why || stop_signal || timed_out ? exit_status() : usage_failed ? 2 : 1;
        }
    }
    if (L && o->on_file && lua_getfield(L, LUA_REGISTRYINDEX, "strata.reads_all") == LUA_TTABLE) {
        /* no allocation: the strings are the table's own */
        for (lua_Integer i = 1, n = (lua_Integer)lua_rawlen(L, -1); i <= n; i++) {
            if (lua_rawgeti(L, -1, i) == LUA_TSTRING) o->on_file(o->on_file_user, lua_tostring(L, -1));
            lua_pop(L, 1);
        }
    }
    if (L) lua_close(L); /* finalizers run: every object is released before files move */
    progress_stop(ctx);
    for (int i = 0; i < nroots; i++) free(roots[i]);
    free(roots);
    int committed = 0;
    if (status == 0 && o->params_only) {
        strata_staging_abort(tx); /* `strata params` writes nothing */
    } else if (status == 0) {
        strata_status c = strata_staging_commit(ctx, tx); /* ends tx, whatever the result */
        if (c == STRATA_OK) {
            committed = 1;
            if (!o->quiet) fprintf(stderr, "strata: outputs in %s\n", shown);
        } else if (c == STRATA_ERR_INTERRUPTED) {
            fprintf(stderr, "strata: %s; no outputs were written\n",
                    timed_out ? "stopped: the --timeout passed" : "interrupted by a signal");
            status = exit_status();
        } else {
            fprintf(stderr, "strata: %s\n", strata_last_error(ctx));
            fprintf(stderr, "strata: could not commit the outputs into %s; the previous outputs are as they were\n", shown);
            status = 1;
        }
    } else {
        strata_staging_abort(tx);
    }
    /* wp named the staging folder, which ended with tx */
    strata_context_set_warn(ctx, NULL, NULL);
    strata_context_set_note(ctx, NULL, NULL);
    /* a stop that lands after the switch cannot undo it: say so */
    struct itimerval off = {{0, 0}, {0, 0}};
    if (o->timeout_seconds > 0) setitimer(ITIMER_REAL, &off, NULL);
    if (committed && strata_stop_requested()) {
        fprintf(stderr, "strata: %s after the outputs were committed: the outputs in %s are complete\n",
                timed_out ? "the --timeout passed" : "a signal arrived", shown);
        status = exit_status();
    }
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGPIPE, SIG_DFL);
    signal(SIGHUP, SIG_DFL);
    signal(SIGALRM, SIG_DFL);
    free(name);
    strata_context_release(ctx);
    return status;
}
