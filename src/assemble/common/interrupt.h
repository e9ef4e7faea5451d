#pragma once

namespace assemble {

/// Ctrl-C handling for long runs: after InstallInterruptHandler(), the first SIGINT only sets a
/// flag that long loops poll with InterruptRequested() to stop cleanly and keep what is done; a
/// second SIGINT ends the process at once.
void InstallInterruptHandler();
bool InterruptRequested();
/// For tests: set or clear the flag by hand.
void SetInterruptRequested(bool value);

}  // namespace assemble
