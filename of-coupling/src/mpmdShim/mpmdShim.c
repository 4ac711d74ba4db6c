/*
 * libfoamdemMpmd.so: lets OpenFOAM v1912 run as one application of an MPMD job
 *   mpirun -np N demPimpleFoam -parallel : -np 1 foamdem run
 *
 * v1912's Pstream takes MPI_COMM_WORLD as its world, so with a second application in the job
 * it would count the DEM ranks as its own and hang. This library interposes the MPI calls
 * libPstream makes (PMPI profiling interface): inside MPI_Init/MPI_Init_thread it splits the
 * world by MPI_APPNUM and builds an intercommunicator to the other application; afterwards
 * every MPI_COMM_WORLD argument is replaced by this application's own communicator.
 * MPI_Abort is not interposed: an abort on either side still kills the whole job.
 *
 * With one application in the world it only performs the split, sees that the split is the
 * whole world, frees it and stays inactive: results are bit-identical to a plain run.
 *
 * World handshake (the DEM side runs the same collectives in the same order, see PROTOCOL.md):
 *   1. MPI_Comm_split(world, color = appnum, key = world rank)
 *   2. if the split is smaller than the world: MPI_Allgather of appnum over the world
 *   3. MPI_Intercomm_create(local, 0, world, lowest world rank of the other app, tag 7411)
 *
 * The coupling function object finds the intercommunicator with dlsym(RTLD_DEFAULT,
 * "foamdem_mpmd_intercomm").
 *
 * MPI_Init and these collectives block (spinning) until every process of the job has joined;
 * when the other application never starts MPI they would block forever. A watchdog thread
 * ends the process after the start limit unless they completed; exiting without MPI_Finalize
 * makes mpirun end the whole job. The limit is the one the DEM side and the function object
 * use for the start-up: FOAMDEM_LINK_TIMEOUT, else `linkStartTimeout` of the case's
 * constant/couplingProperties (the case: `-case DIR` on the command line, else the working
 * folder), else 300 s. (The shim used to read only the variable, so a case's own limit was
 * ignored here and a partner that never started held OpenFOAM for 300 s.)
 */
#define _POSIX_C_SOURCE 200809L
#include <mpi.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define FOAMDEM_MPMD_TAG 7411

static int active = 0;
static MPI_Comm app_comm = MPI_COMM_NULL;
static MPI_Comm inter_comm = MPI_COMM_NULL;
static int my_appnum = -1;

static void die(const char *msg)
{
    fprintf(stderr, "foamdem MPMD shim: %s\n", msg);
    fflush(stderr);
    PMPI_Abort(MPI_COMM_WORLD, 3);
}

static void setup(void)
{
    int *appnum_attr = NULL, flag = 0;
    PMPI_Comm_get_attr(MPI_COMM_WORLD, MPI_APPNUM, &appnum_attr, &flag);
    if (!flag || appnum_attr == NULL) return; /* not started by mpirun: a singleton */
    my_appnum = *appnum_attr;

    int wrank, wsize;
    PMPI_Comm_rank(MPI_COMM_WORLD, &wrank);
    PMPI_Comm_size(MPI_COMM_WORLD, &wsize);

    MPI_Comm local;
    PMPI_Comm_split(MPI_COMM_WORLD, my_appnum, wrank, &local);
    int lsize;
    PMPI_Comm_size(local, &lsize);
    if (lsize == wsize) { /* one application: stay out of the way */
        PMPI_Comm_free(&local);
        return;
    }

    int *apps = malloc(sizeof(int) * (size_t)wsize);
    if (!apps) die("out of memory");
    PMPI_Allgather(&my_appnum, 1, MPI_INT, apps, 1, MPI_INT, MPI_COMM_WORLD);
    int remote_leader = -1;
    for (int r = 0; r < wsize; ++r) {
        if (apps[r] != my_appnum) {
            if (remote_leader < 0) remote_leader = r;
            else if (apps[r] != apps[remote_leader])
                die("more than two applications in the MPI job; foamdem couples exactly two "
                    "(mpirun -np N demPimpleFoam -parallel : -np M foamdem run)");
        }
    }
    free(apps);
    PMPI_Intercomm_create(local, 0, MPI_COMM_WORLD, remote_leader, FOAMDEM_MPMD_TAG, &inter_comm);
    app_comm = local;
    active = 1;
}

/* Getters for the coupling function object (found with dlsym). */
int foamdem_mpmd_active(void) { return active; }
int foamdem_mpmd_appnum(void) { return my_appnum; }
MPI_Comm foamdem_mpmd_intercomm(void) { return inter_comm; }
MPI_Comm foamdem_mpmd_appcomm(void) { return active ? app_comm : MPI_COMM_WORLD; }

/* Collective over the intercommunicator: the DEM side disconnects at the same point. */
int foamdem_mpmd_disconnect(void)
{
    if (inter_comm == MPI_COMM_NULL) return MPI_SUCCESS;
    return PMPI_Comm_disconnect(&inter_comm);
}

static volatile int init_done = 0;
static double watch_limit = 300;
static char watch_source[1200] = "the default 300 s";

static double mono_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void *watchdog(void *arg)
{
    (void)arg;
    const double t0 = mono_now();
    const struct timespec nap = {0, 50000000};
    while (!init_done) {
        if (mono_now() - t0 > watch_limit) {
            fprintf(stderr,
                    "\nfoamdem MPMD shim (OpenFOAM side, pid %d): MPI_Init and the MPMD "
                    "handshake have not completed after %.1f s (limit %.1f s, from %s): the other "
                    "application of this mpirun (the DEM, foamdem) never started MPI or never "
                    "joined the handshake; ending the job\n",
                    (int)getpid(), mono_now() - t0, watch_limit, watch_source);
            fflush(stderr);
            _exit(3);
        }
        nanosleep(&nap, NULL);
    }
    return NULL;
}

/* The case folder: the argument after -case in /proc/self/cmdline (MPI_Init may be given no
 * argv: the function object of a serial run calls it with none), else ".". */
static void case_dir(char *out, size_t n)
{
    snprintf(out, n, ".");
    FILE *f = fopen("/proc/self/cmdline", "rb");
    if (!f) return;
    char buf[8192];
    size_t len = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[len] = '\0';
    for (size_t i = 0; i < len; i += strlen(buf + i) + 1) {
        if (strcmp(buf + i, "-case") == 0) {
            size_t j = i + strlen(buf + i) + 1;
            if (j < len) snprintf(out, n, "%s", buf + j);
            return;
        }
    }
}

/* `key value;` in an OpenFOAM dictionary's text, outside // comments: the value, or -1 when
 * the entry is absent; -2 when it is present but not a positive number. */
static double dict_seconds(const char *path, const char *key)
{
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[1024];
    double v = -1;
    const size_t kl = strlen(key);
    while (fgets(line, sizeof line, f)) {
        char *c = strstr(line, "//");
        if (c) *c = '\0';
        char *p = line;
        while (*p == ' ' || *p == '\t') ++p;
        if (strncmp(p, key, kl) != 0 || (p[kl] != ' ' && p[kl] != '\t')) continue;
        char *end = NULL;
        double x = strtod(p + kl, &end);
        v = (end != p + kl && x > 0) ? x : -2;
    }
    fclose(f);
    return v;
}

static void start_watchdog(void)
{
    const char *env = getenv("FOAMDEM_LINK_TIMEOUT");
    if (env && atof(env) > 0) {
        watch_limit = atof(env);
        snprintf(watch_source, sizeof watch_source, "FOAMDEM_LINK_TIMEOUT");
    } else {
        char dir[1024], path[1100];
        case_dir(dir, sizeof dir);
        snprintf(path, sizeof path, "%s/constant/couplingProperties", dir);
        const double v = dict_seconds(path, "linkStartTimeout");
        if (v > 0) {
            watch_limit = v;
            snprintf(watch_source, sizeof watch_source, "%s linkStartTimeout", path);
        }
        /* v == -2 (not a positive number): the function object refuses it with its message
           once MPI is up; until then the default holds */
    }
    pthread_t th;
    if (pthread_create(&th, NULL, watchdog, NULL) == 0) pthread_detach(th);
}

static inline MPI_Comm W(MPI_Comm c) { return (active && c == MPI_COMM_WORLD) ? app_comm : c; }

int MPI_Init(int *argc, char ***argv)
{
    start_watchdog();
    int rc = PMPI_Init(argc, argv);
    if (rc == MPI_SUCCESS) setup();
    init_done = 1;
    return rc;
}

int MPI_Init_thread(int *argc, char ***argv, int required, int *provided)
{
    start_watchdog();
    int rc = PMPI_Init_thread(argc, argv, required, provided);
    if (rc == MPI_SUCCESS) setup();
    init_done = 1;
    return rc;
}

int MPI_Finalize(void)
{
    foamdem_mpmd_disconnect();
    if (active) {
        active = 0;
        PMPI_Comm_free(&app_comm);
    }
    return PMPI_Finalize();
}

/* The calls libPstream makes with a communicator, plus common collectives for safety. */
int MPI_Comm_size(MPI_Comm c, int *s) { return PMPI_Comm_size(W(c), s); }
int MPI_Comm_rank(MPI_Comm c, int *r) { return PMPI_Comm_rank(W(c), r); }
int MPI_Comm_group(MPI_Comm c, MPI_Group *g) { return PMPI_Comm_group(W(c), g); }
int MPI_Comm_create(MPI_Comm c, MPI_Group g, MPI_Comm *n) { return PMPI_Comm_create(W(c), g, n); }
int MPI_Comm_dup(MPI_Comm c, MPI_Comm *n) { return PMPI_Comm_dup(W(c), n); }
int MPI_Comm_split(MPI_Comm c, int col, int key, MPI_Comm *n) { return PMPI_Comm_split(W(c), col, key, n); }
int MPI_Send(const void *b, int n, MPI_Datatype t, int d, int tag, MPI_Comm c)
{ return PMPI_Send(b, n, t, d, tag, W(c)); }
int MPI_Ssend(const void *b, int n, MPI_Datatype t, int d, int tag, MPI_Comm c)
{ return PMPI_Ssend(b, n, t, d, tag, W(c)); }
int MPI_Bsend(const void *b, int n, MPI_Datatype t, int d, int tag, MPI_Comm c)
{ return PMPI_Bsend(b, n, t, d, tag, W(c)); }
int MPI_Isend(const void *b, int n, MPI_Datatype t, int d, int tag, MPI_Comm c, MPI_Request *q)
{ return PMPI_Isend(b, n, t, d, tag, W(c), q); }
int MPI_Recv(void *b, int n, MPI_Datatype t, int s, int tag, MPI_Comm c, MPI_Status *st)
{ return PMPI_Recv(b, n, t, s, tag, W(c), st); }
int MPI_Irecv(void *b, int n, MPI_Datatype t, int s, int tag, MPI_Comm c, MPI_Request *q)
{ return PMPI_Irecv(b, n, t, s, tag, W(c), q); }
int MPI_Probe(int s, int tag, MPI_Comm c, MPI_Status *st) { return PMPI_Probe(s, tag, W(c), st); }
int MPI_Iprobe(int s, int tag, MPI_Comm c, int *f, MPI_Status *st)
{ return PMPI_Iprobe(s, tag, W(c), f, st); }
int MPI_Barrier(MPI_Comm c) { return PMPI_Barrier(W(c)); }
int MPI_Bcast(void *b, int n, MPI_Datatype t, int root, MPI_Comm c) { return PMPI_Bcast(b, n, t, root, W(c)); }
int MPI_Reduce(const void *s, void *r, int n, MPI_Datatype t, MPI_Op o, int root, MPI_Comm c)
{ return PMPI_Reduce(s, r, n, t, o, root, W(c)); }
int MPI_Allreduce(const void *s, void *r, int n, MPI_Datatype t, MPI_Op o, MPI_Comm c)
{ return PMPI_Allreduce(s, r, n, t, o, W(c)); }
int MPI_Allgather(const void *s, int sn, MPI_Datatype st, void *r, int rn, MPI_Datatype rt, MPI_Comm c)
{ return PMPI_Allgather(s, sn, st, r, rn, rt, W(c)); }
int MPI_Alltoall(const void *s, int sn, MPI_Datatype st, void *r, int rn, MPI_Datatype rt, MPI_Comm c)
{ return PMPI_Alltoall(s, sn, st, r, rn, rt, W(c)); }
int MPI_Alltoallv(const void *s, const int *sc, const int *sd, MPI_Datatype st, void *r,
                  const int *rc, const int *rd, MPI_Datatype rt, MPI_Comm c)
{ return PMPI_Alltoallv(s, sc, sd, st, r, rc, rd, rt, W(c)); }
int MPI_Gather(const void *s, int sn, MPI_Datatype st, void *r, int rn, MPI_Datatype rt, int root, MPI_Comm c)
{ return PMPI_Gather(s, sn, st, r, rn, rt, root, W(c)); }
int MPI_Gatherv(const void *s, int sn, MPI_Datatype st, void *r, const int *rc, const int *rd,
                MPI_Datatype rt, int root, MPI_Comm c)
{ return PMPI_Gatherv(s, sn, st, r, rc, rd, rt, root, W(c)); }
int MPI_Scatter(const void *s, int sn, MPI_Datatype st, void *r, int rn, MPI_Datatype rt, int root, MPI_Comm c)
{ return PMPI_Scatter(s, sn, st, r, rn, rt, root, W(c)); }
int MPI_Scatterv(const void *s, const int *sc, const int *sd, MPI_Datatype st, void *r, int rn,
                 MPI_Datatype rt, int root, MPI_Comm c)
{ return PMPI_Scatterv(s, sc, sd, st, r, rn, rt, root, W(c)); }
