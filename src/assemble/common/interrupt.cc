#include "assemble/common/interrupt.h"

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <unistd.h>

namespace assemble {
namespace {

std::atomic<bool> g_interrupted{false};

extern "C" void HandleSigint(int) {
  if (g_interrupted.exchange(true)) _exit(130);
  const char message[] = "\ninterrupted: finishing the current step (Ctrl-C again to quit now)\n";
  const ssize_t ignored = write(STDERR_FILENO, message, sizeof(message) - 1);
  (void)ignored;
}

}  // namespace

void InstallInterruptHandler() { std::signal(SIGINT, HandleSigint); }
bool InterruptRequested() { return g_interrupted.load(std::memory_order_relaxed); }
void SetInterruptRequested(bool value) { g_interrupted = value; }

}  // namespace assemble
