/* util signals: record SIGTERM/SIGINT/SIGUSR1 for a graceful stop. See usignal.h. */
#define _POSIX_C_SOURCE 200809L
#include "util/usignal.h"

#include <errno.h>
#include <signal.h>
#include <stdint.h>
#include <string.h>
#include <unistd.h>

static volatile sig_atomic_t util_sig_first = 0;     /* first signal number seen, 0 = none */
static volatile sig_atomic_t util_sig_count = 0;     /* signals seen */
static volatile sig_atomic_t util_sig_terminate = 0; /* a SIGTERM/SIGINT is pending */
static int util_sig_stopped = 0;                     /* util_signal_mark_stopped */
static int util_sig_installed = 0;

static const int util_sigs[] = {SIGTERM, SIGINT, SIGUSR1};
static void util_signal_handler(int signum);

/* Our disposition: util_signal_handler, SA_RESTART, the three signals blocked while it runs. */
static void util_signal_action(struct sigaction *sa) {
  memset(sa, 0, sizeof *sa);
  sa->sa_handler = util_signal_handler;
  sa->sa_flags = SA_RESTART;
  sigemptyset(&sa->sa_mask);
  for (int i = 0; i < 3; i++) sigaddset(&sa->sa_mask, util_sigs[i]);
}

/* The handler: only async-signal-safe operations (sig_atomic_t stores, sigaction, write, _exit). It first
 * re-arms itself: METIS (GKlib's gk_siguntrap) restores the handler it found with signal(), i.e. System V
 * semantics (SA_RESETHAND | SA_NODEFER), so without this the first SIGTERM would reset the disposition
 * and the second one kill the process (status 143) instead of exiting with status 4 (docs/running.md
 * "Signals"). */
static void util_signal_handler(int signum) {
  int saved = errno;
  struct sigaction sa;
  util_signal_action(&sa);
  (void)sigaction(signum, &sa, NULL);
  errno = saved;
  int terminate = signum == SIGTERM || signum == SIGINT;
  if (terminate && util_sig_terminate) {
    static const char msg[] = "lamina: second termination signal: exiting immediately (no checkpoint)\n";
    ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)w;
    _exit(UTIL_EXIT_SIGNAL_HARD);
  }
  if (!util_sig_first) util_sig_first = signum;
  if (terminate) util_sig_terminate = 1;
  util_sig_count = util_sig_count + 1;
}

int util_signal_install(void) {
  if (util_sig_installed) return UTIL_OK;
  struct sigaction sa;
  util_signal_action(&sa);
  for (int i = 0; i < 3; i++)
    if (sigaction(util_sigs[i], &sa, NULL))
      return UTIL_ERROR(UTIL_ERR_INTERNAL, "cannot install the %s handler: %s", util_signal_name(util_sigs[i]),
                        strerror(errno));
  util_sig_installed = 1;
  return UTIL_OK;
}

/* Install our disposition again where a library replaced it (METIS restores it with System V signal()
 * semantics, without SA_RESTART). Called at every util_signal_agree, i.e. between time steps. */
static void util_signal_repair(void) {
  if (!util_sig_installed) return;
  struct sigaction want, now;
  util_signal_action(&want);
  for (int i = 0; i < 3; i++)
    if (!sigaction(util_sigs[i], NULL, &now) && (now.sa_handler != util_signal_handler ||
                                                  (now.sa_flags & (SA_RESTART | SA_RESETHAND | SA_NODEFER)) != SA_RESTART))
      (void)sigaction(util_sigs[i], &want, NULL);
}

int util_signal_pending_local(void) { return (int)util_sig_first; }
int util_signal_count_local(void) { return (int)util_sig_count; }

int util_signal_agree(int *signum) {
  util_signal_repair();
  int64_t s = util_sig_first;
  int st = util_allreduce_max_int64(&s, 1);
  *signum = st ? 0 : (int)s;
  return st ? util_error_trace(st, __func__, __FILE__, __LINE__) : UTIL_OK;
}

const char *util_signal_name(int signum) {
  switch (signum) {
  case SIGTERM: return "SIGTERM";
  case SIGINT: return "SIGINT";
  case SIGUSR1: return "SIGUSR1";
  case SIGUSR2: return "SIGUSR2";
  case SIGHUP: return "SIGHUP";
  case SIGQUIT: return "SIGQUIT";
  case SIGKILL: return "SIGKILL";
  default: return "signal";
  }
}

void util_signal_mark_stopped(int signum) { util_sig_stopped = signum; }
int util_signal_stopped(void) { return util_sig_stopped; }

void util_signal_reset(void) {
  util_sig_first = 0;
  util_sig_count = 0;
  util_sig_terminate = 0;
  util_sig_stopped = 0;
}
